"""hgb-twin: a record of the digital twin (the rig's rotor-bearing model driving
simulated probes), faster than real time, without ROS.

OUT ending .csv: columns t,x,y,angle,speed_rpm (s, m, m, rad, rpm), readable by
hgb-identify; .npz: the same arrays plus fs; any other path: a directory with a
rosbag2 MCAP bag of the graph's topics (probe blocks, joint state).

The modes reported are the twin's truth at the start (as hgb-model modes gives
them for the same files), each with its visibility: its own peak in the probe
spectrum over the noise and the other modes there (below about 1 no record shows
it); for a ramp, the speed where it crosses the stability
threshold, and the first touchdown of the journal.  Bad input: one line, exit 2.

The modal points are kept between runs (docs/twin.md: a store under the hash of the
code, files and settings they come from; ``--no-cache`` computes them anew).
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

from hgb_core.cli_common import (
    Parser,
    UsageError,
    end_progress,
    finite_type,
    guarded,
    json_text,
    mass_at_angle_type,
    progress_line,
    writable_dir,
    writable_file,
)
from hgb_core.errors import ModelError
from hgb_core.provenance import provenance
from hgb_model.files import file_record
from hgb_model.film import BearingError, feed_pressures

from .model import TwinConfig, TwinModel
from .ramp import threshold_along
from .session import IMPULSE_NS, SPEED_STEP, TwinSession
from .store import default_folder

BLOCK = 200
#: Over a ramp the modal model is updated every GEN_RPM rpm of it (its eigenvalues move
#: by ~0.1 1/s over that near the rig's thresholds)
GEN_RPM = 5.0
#: The fastest ramp (rpm/s): sensor_node's twin.ramp_rpm_per_s range.
MAX_RAMP_RPM_PER_S = 1e4
#: The shortest record written (s): an identification needs many periods of the modes.
MIN_DURATION_S = 0.1
MAX_SAMPLES = 200_000_000


def ramp(text: str) -> tuple[float, float, float]:
    try:
        a, b, r = (float(v) for v in text.split(':'))
    except ValueError:
        raise argparse.ArgumentTypeError(f'malformed ramp {text!r} (FROM:TO:RPM_PER_S)') from None
    if not (np.isfinite([a, b, r]).all() and a >= 0 and b >= 0 and r > 0 and a != b):
        raise argparse.ArgumentTypeError(f'ramp {text!r}: need FROM, TO >= 0, FROM != TO, RPM_PER_S > 0')
    if max(a, b) > 80000:
        raise argparse.ArgumentTypeError(f'ramp {text!r}: speeds above 80000 rpm')
    if r > MAX_RAMP_RPM_PER_S:
        raise argparse.ArgumentTypeError(f'ramp {text!r}: faster than the twin\'s {MAX_RAMP_RPM_PER_S:g} rpm/s '
                                         '(sensor_node\'s twin.ramp_rpm_per_s range)')
    return a, b, r


def build_parser() -> Parser:
    ap = Parser(prog='hgb-twin', description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--rotor', metavar='FILE', help='rotor file (default: the rig)')
    ap.add_argument('--bearing', metavar='FILE', help='bearing file (default: the rig)')
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument('--speed', type=finite_type('--speed', 0.0, 80000.0), metavar='RPM')
    g.add_argument('--ramp', type=ramp, metavar='FROM:TO:RPM_PER_S')
    s = ap.add_mutually_exclusive_group()
    s.add_argument('--strategy', default='none', metavar='S', help='injection strategy (default none)')
    s.add_argument('--pressures', metavar='P1,P2,P3,P4', help='per-orifice feed pressures (Pa, absolute)')
    ap.add_argument('--duration', type=finite_type('--duration', 1e-3, 36000.0), metavar='S',
                    help='seconds (default 30; a ramp: its own length)')
    ap.add_argument('--fs', type=finite_type('--fs', 1000.0, 100000.0), default=10000.0, metavar='HZ')
    ap.add_argument('--unbalance', type=finite_type('--unbalance', 0.0, 1e4), default=TwinConfig.unbalance_gmm,
                    metavar='GMM', help='unbalance at the disc (g mm; default %(default)s)')
    ap.add_argument('--unbalance-angle', type=finite_type('--unbalance-angle', -360.0, 360.0), default=0.0,
                    metavar='DEG', help='its angle from the encoder\'s zero, in the direction of rotation (deg; '
                    'default 0): a balancing run\'s trial mass is a second run at the vector sum')
    ap.add_argument('--unbalance-at', type=mass_at_angle_type('--unbalance-at', 'NODE', '3@90,18'), action='append',
                    default=[], metavar='GMM@DEG,NODE',
                    help='an unbalance in another plane: g mm at DEG on the rotor\'s node NODE (repeatable; a '
                    'second disc\'s node for two-plane balancing)')
    ap.add_argument('--forcing', type=finite_type('--forcing', 0.0, 1e3), default=TwinConfig.forcing,
                    metavar='N_PER_SQRT_HZ', help='ambient force at the disc, each axis (default %(default)s)')
    ap.add_argument('--impacts', type=finite_type('--impacts', 0.0, 3600.0), default=0.0, metavar='PERIOD_S',
                    help='a force impulse on the disc every PERIOD_S s (0: none)')
    ap.add_argument('--impulse', type=finite_type('--impulse', 0.0, 10.0), default=IMPULSE_NS, metavar='N_S',
                    help='the impulse of each impact (N s; default %(default)s, an impact hammer)')
    ap.add_argument('--noise', type=finite_type('--noise', 0.0, 1e-3), default=TwinConfig.noise_m, metavar='M',
                    help='probe noise, each channel (m rms; default %(default)s)')
    ap.add_argument('--runout', type=finite_type('--runout', 0.0, 1e-3), default=0.0, metavar='M',
                    help='1x runout at the probes (m pk; default 0): what a slow roll measures')
    ap.add_argument('--runout-angle', type=finite_type('--runout-angle', -360.0, 360.0), default=0.0, metavar='DEG',
                    help='its angle from the encoder\'s zero, in the direction of rotation (default 0)')
    ap.add_argument('--seed', type=int, default=1, metavar='N')
    ap.add_argument('--out', required=True, metavar='FILE', help='.csv, .npz or a bag directory')
    ap.add_argument('--no-cache', action='store_true',
                    help='compute every modal point anew (default: points are kept between runs in '
                         '$HGB_CACHE_DIR/twin or ~/.cache/hgb/twin, each under the hash of the code, files and '
                         'settings it comes from; docs/twin.md)')
    ap.add_argument('--json', action='store_true')
    return ap


def main(argv=None) -> int:
    return guarded('hgb-twin', lambda: _main(argv), (ValueError,))


def run() -> None:
    """The console script: :func:`main`, then out of the process without the
    interpreter's teardown (0.2-0.4 s with numba's compiled kernel loaded, more than the
    kernel's own work in a run-up) once its output is flushed; the record is closed
    by then (written whole before ``main`` returns)."""
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def _main(argv) -> int:
    a = build_parser().parse_args(argv)
    t0 = time.perf_counter()
    if a.ramp:
        start, stop, rate = a.ramp
        duration = a.duration or abs(stop - start) / rate
    else:
        start, stop, rate = a.speed, a.speed, 0.0
        duration = a.duration or 30.0
    if duration < MIN_DURATION_S:
        raise UsageError(f'a record of {duration:.3g} s is shorter than {MIN_DURATION_S:g} s '
                         '(lengthen --duration, or slow the ramp)')
    n = int(round(duration * a.fs))
    if n > MAX_SAMPLES:
        raise UsageError(f'{n} samples is more than the limit of {MAX_SAMPLES} (shorten --duration or lower --fs)')
    out = Path(a.out)
    if not out.parent.exists():
        raise UsageError(f'--out {a.out}: folder {out.parent} does not exist')
    if out.suffix in ('.csv', '.npz'):
        writable_file(a.out, '--out')
    else:
        writable_dir(str(out.parent), '--out')
    planes = [n for _, _, n in a.unbalance_at]
    try:                                                  # the inputs above checked first: nothing computed
        model = TwinModel(a.rotor, a.bearing, planes=planes)
    except ModelError as exc:
        raise UsageError(f'--unbalance-at: {exc}') from None
    folder = None if a.no_cache else default_folder()
    if folder is not None:
        model.use_store(folder)
    b = model.bm.bearing
    if a.pressures is not None:
        from hgb_model.film import numbers
        pressures = feed_pressures(b, pressures=numbers(a.pressures, len(b.orifices), '--pressures'))
    else:
        pressures = feed_pressures(b, a.strategy)
    progress = None if a.json else _progress
    threshold = None
    if rate > 0:
        lo, hi = sorted((start, stop))
        step = SPEED_STEP
        grid = np.arange(np.floor(lo / step) * step, hi + step, step)
        if not a.json:
            print(f'modal points over {grid[0]:.0f}-{grid[-1]:.0f} rpm ...', file=sys.stderr)
        pts = model.along(grid, pressures, progress)
        threshold = threshold_along(pts if stop >= start else pts[::-1])
    config = TwinConfig(fs=a.fs, unbalance_gmm=a.unbalance, unbalance_angle_deg=a.unbalance_angle, forcing=a.forcing,
                        noise_m=a.noise, seed=a.seed, runout_m=a.runout, runout_angle_deg=a.runout_angle,
                        plane_unbalances=tuple((m, d) for m, d, _ in a.unbalance_at))
    session = TwinSession(model, config, start, pressures, rate, stop, a.impacts, a.impulse)
    truth = session.current.modes
    with np.errstate(divide='ignore', invalid='ignore'):
        seen = session.current.visibility(a.forcing, a.noise, a.fs)
    cols = {k: np.empty(n) for k in ('x', 'y', 'angle', 'speed_rpm')}
    done = 0
    # generated in blocks over which the modal model holds: 0.2 s at a held speed,
    # GEN_RPM of a ramp (at least a bag's block; impacts land on their own samples)
    block = int(np.clip(a.fs * GEN_RPM / rate, BLOCK, 0.2 * a.fs)) if rate > 0 else int(0.2 * a.fs)
    while done < n:
        m = min(block, n - done)
        x, y, angle, speeds, _ = session.step(m)
        cols['x'][done:done + m], cols['y'][done:done + m] = x, y
        cols['angle'][done:done + m] = np.nan if angle is None else angle
        cols['speed_rpm'][done:done + m] = speeds
        done += m
        if progress and (done // block) % max(100000 // block, 1) == 0:
            progress(done, n)
    t = np.arange(n) / a.fs
    write(out, t, cols, a.fs)
    rig = session.rig
    result = {'fs': a.fs, 'samples': n, 'duration_s': n / a.fs, 'seconds': time.perf_counter() - t0,
              'modes': [{'frequency_hz': m.frequency_hz, 'damping_factor': m.damping_factor, 'whirl': m.whirl,
                         'visibility': float(v) if np.isfinite(v) else None} for m, v in zip(truth, seen)],
              'threshold_speed_rpm': threshold,
              'contact_time_s': None if rig.first_contact_index is None else rig.first_contact_index / a.fs,
              'contact_samples': rig.contact_samples, 'saturated_samples': rig.saturated_samples,
              'max_orbit_m': rig.max_orbit, 'clearance_m': model.clearance, 'out': str(out),
              'stored_points': None if model.store is None else {'folder': str(model.store.folder),
                                                                 'read': model.store.hits,
                                                                 'computed': model.store.misses},
              'inputs': provenance('hgb-twin', 'hgb_model', speed_rpm=a.speed, ramp=a.ramp, strategy=a.strategy,
                                   pressures=a.pressures, duration_s=a.duration, fs=a.fs, seed=a.seed,
                                   unbalance_gmm=a.unbalance, unbalance_angle_deg=a.unbalance_angle,
                                   unbalance_at=[{'gmm': m, 'angle_deg': d, 'node': n} for m, d, n in a.unbalance_at],
                                   runout_m=a.runout, runout_angle_deg=a.runout_angle,
                                   bearing=file_record(a.bearing, 'rig_bearing.yaml', BearingError),
                                   rotor=file_record(a.rotor, 'rig_rotor.yaml', BearingError))}
    if a.json:
        print(json_text(result, indent=2))
    else:
        print(format_result(result))
    return 0


def _progress(i, n):
    progress_line(f'  {i}/{n}')
    if i >= n:
        end_progress()


def write(out: Path, t, cols, fs: float) -> None:
    if out.suffix == '.csv':
        data = np.column_stack([t, cols['x'], cols['y'], cols['angle'], cols['speed_rpm']])
        np.savetxt(out, data, delimiter=',', header='t,x,y,angle,speed_rpm', comments='', fmt='%.9e')
    elif out.suffix == '.npz':
        np.savez(out, t=t, fs=fs, **cols)
    else:
        write_bag(out, cols, fs)


def write_bag(path: Path, cols, fs: float) -> None:
    """A rosbag2 MCAP bag of the graph's topics, written as the recorder writes them
    (:class:`hgb_core.bags.BagFiles`): probe blocks through the codec, joint state."""
    from hgb_core import interfaces as itf
    from hgb_core.bags import BagFiles
    from hgb_core.probe_codec import ProbeBlock, encode_probe, rosbags_types
    if path.exists():
        raise UsageError(f'--out {path} exists (a bag is written into a new directory)')
    bag = BagFiles(path)
    store = bag.store
    types = rosbags_types(store)
    T = store.types
    probe, joint = 'sensor_msgs/msg/PointCloud2', 'sensor_msgs/msg/JointState'
    bag.add_topic(itf.PROBE.name, probe)
    bag.add_topic(itf.JOINT_STATE.name, joint)
    try:
        n = cols['x'].size
        angle = cols['angle']
        for s in range(0, n, BLOCK):
            e = min(s + BLOCK, n)
            if e - s < 2:
                break
            stamp = int(round(s * 1e9 / fs))
            a = None if np.isnan(angle[s]) else angle[s:e]
            b = ProbeBlock(stamp, fs, s, cols['x'][s:e], cols['y'][s:e], a)
            bag.write(itf.PROBE.name, stamp, store.serialize_cdr(encode_probe(b, types), probe))
            sec, ns = divmod(stamp, 1_000_000_000)
            js = T[joint](
                header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=sec, nanosec=ns),
                                                frame_id=itf.FRAME_BEARING),
                name=[itf.ROTOR_JOINT], position=np.array([0.0 if a is None else a[0]]),
                velocity=np.array([cols['speed_rpm'][s] * 2 * np.pi / 60]), effort=np.array([], float))
            bag.write(itf.JOINT_STATE.name, stamp, store.serialize_cdr(js, joint))
    finally:
        bag.close()


def format_result(r: dict) -> str:
    lines = [f'twin record: {r["duration_s"]:.1f} s at {r["fs"]:.0f} Hz -> {r["out"]} ({r["seconds"]:.2f} s, '
             f'{r["duration_s"] / max(r["seconds"], 1e-9):.0f}x real time)',
             '  truth at the start:']
    for m in r['modes']:
        v = m['visibility']
        lines.append(f'    {m["frequency_hz"]:8.2f} Hz  damping {m["damping_factor"]:.4f}  {m["whirl"]:8s}  '
                     f'peak/floor {"-" if v is None else f"{v:.3g}"}')
    if r['threshold_speed_rpm'] is not None:
        lines.append(f'  the ramp crosses the stability threshold at {r["threshold_speed_rpm"]:.0f} rpm')
    if r['contact_time_s'] is not None:
        lines.append(f'  touchdown at {r["contact_time_s"]:.3f} s ({r["contact_samples"]} samples in contact, '
                     f'largest orbit {r["max_orbit_m"] * 1e6:.1f} µm for a {r["clearance_m"] * 1e6:.1f} µm clearance)')
    if r['saturated_samples']:
        lines.append(f'  probes saturated in {r["saturated_samples"]} samples')
    return '\n'.join(lines)


if __name__ == '__main__':
    run()
