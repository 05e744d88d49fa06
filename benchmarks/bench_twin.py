"""Speed of the digital twin: hgb-twin offline against real time at 10 kHz, and the
CPU share of sensor_node with the twin backend streaming 10 kHz.

Offline: a 60 s record at 4000 rpm, strategy b (one modal point), and a 35 s
run-up 10000 -> 13500 rpm through the strategy-a threshold (4 modal points 1250 rpm
apart and the cubic between them, the last 25 s in touchdown), timed from the
command's start (model set-up included; numba's compiled contact kernel loaded from
its cache, as on every run after the first); with the interpolation's error against
exact points between them.
As a user runs it: ``hgb-twin`` in a new process each time (the interpreter's start
and the imports included), median of ``--repeat``: its own ``seconds`` and the wall
time, for the 60 s steady record and a 40 s run-up 10000 -> 12000 rpm through the
strategy-a threshold (``--unbalance 0``), each with its modal points computed
(``--no-cache``, every run as a first run) and read back from the point store (every
run after the first with the same files).
Node: sensor_node from the colcon install tree, backend twin, 10 kHz in blocks of
200, its CPU time read from /proc over ``--seconds`` after the start-up.

    python benchmarks/bench_twin.py [--seconds 20] [--repeat 5] [--json]
"""
import argparse
import contextlib
import io
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from commands import executable, reference_seconds, timed  # noqa: E402  (benchmarks/commands.py)
from procstat import cpu_seconds  # noqa: E402  (benchmarks/procstat.py)

from hgb_bringup.graph import Monitor, ros_env, start_node, stop_node
from hgb_bringup.paths import repo_root
from hgb_core.domains import claim as claim_domain
from hgb_model.twin.cli import main as twin_main

#: real-time factors asked for: the kernel's (one core), and the command's end to end
#: and by its own ``seconds`` (2 cores)
TARGET = {'steady': 60, 'run_up': 20}
COMMAND_TARGET = {'steady': {'wall': 30, 'own': 60}, 'run_up': {'wall': 20, 'own': 20}}
COMMANDS = {'steady': ['--speed', '4000', '--strategy', 'b', '--duration', '60', '--fs', '10000', '--seed', '7'],
            'run_up': ['--ramp', '10000:12000:50', '--strategy', 'a', '--duration', '40', '--unbalance', '0',
                       '--seed', '7']}


def as_a_user(tmp: Path, repeat: int) -> dict:
    """hgb-twin as a subprocess: the medians of its own seconds and wall time, with the
    points computed (--no-cache) and read from a store the first run filled."""
    out = {}
    exe = executable('hgb-twin')
    env = {'HGB_CACHE_DIR': str(tmp / 'store')}
    for k, argv in COMMANDS.items():
        argv = [exe, *argv, '--out', str(tmp / f'{k}.npz'), '--json']
        cold = timed(argv + ['--no-cache'], repeat, env)
        timed(argv, 1, env)                                  # the first run fills the store
        warm = timed(argv, repeat, env)
        dur = cold['result']['duration_s']
        out[k] = {'record_s': dur, **{f'{label}_{m}_s': r[f'{m}_s'] for label, r in (('computed', cold), ('stored', warm))
                                      for m in ('own', 'wall')},
                  'runs': {'computed': {'own': cold['own_all'], 'wall': cold['wall_all']},
                           'stored': {'own': warm['own_all'], 'wall': warm['wall_all']}}}
        for label in ('computed', 'stored'):
            for m in ('own', 'wall'):
                out[k][f'{label}_{m}_x'] = dur / out[k][f'{label}_{m}_s']
    return out


def offline(argv):
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = twin_main(argv + ['--json', '--no-cache'])           # the kernel: its points computed
    assert code == 0
    r = json.loads(buf.getvalue())
    return {'record_s': r['duration_s'], 'wall_s': r['seconds'], 'times_real_time': r['duration_s'] / r['seconds'],
            'contact_s': r['contact_samples'] / r['fs']}


def interpolation_error(lo=10000.0, hi=13500.0) -> dict:
    """The run-up's modal model between its points against exact points there: the
    largest eigenvalue error (1/s) and 1x response error (relative, disc) at the
    midpoints of the grid and at 1/4 of its steps."""
    from hgb_model.film import feed_pressures
    from hgb_model.twin import SPEED_STEP, TwinModel, interpolate, windows
    m = TwinModel()
    p = feed_pressures(m.bm.bearing, 'none')
    grid = np.arange(np.floor(lo / SPEED_STEP) * SPEED_STEP, hi + SPEED_STEP, SPEED_STEP)
    knots = [m.point(float(s), p) for s in grid]
    between = [s for s in np.arange(grid[0], grid[-1], SPEED_STEP / 4) if s not in grid]
    dlam, dunb = 0.0, 0.0
    for s, w in windows(knots, between):
        q, e = interpolate(w, s), m.point(s, p)
        j = [int(np.argmin(np.abs(q.lam - v))) for v in e.lam]
        dlam = max(dlam, float(np.abs(q.lam[j] - e.lam).max()))
        dunb = max(dunb, float(np.abs(q.unb_disc - e.unb_disc).max() / np.abs(e.unb_disc).max()))
    return {'points': len(grid), 'step_rpm': SPEED_STEP, 'checked_speeds': len(between),
            'max_eigenvalue_error_per_s': dlam, 'max_unbalance_response_error': dunb}


def node_cpu(seconds: float) -> dict:
    root = repo_root()
    install = root / 'ros2_ws' / 'install'
    params = Path(tempfile.mkdtemp()) / 'bench.yaml'
    params.write_text('sensor_node:\n  ros__parameters:\n    backend: twin\n    sample_rate: 10000.0\n'
                      '    block_size: 200\n    sim.speed_rpm: 4000.0\n')
    domain = claim_domain().domain              # a free domain under a lock (hgb_core.domains), held by the nodes
    mon = Monitor(domain)
    proc = start_node(install, 'hgb_sensors', 'sensor_node', ros_env(install, domain), [params])
    try:
        mon.spin(6.0)                                   # start-up and the first modal point
        c0, b0, t0 = cpu_seconds(proc.pid), mon.probe_blocks, time.monotonic()
        mon.spin(seconds)
        c1, b1, t1 = cpu_seconds(proc.pid), mon.probe_blocks, time.monotonic()
    finally:
        stop_node(proc)
        mon.close()
    wall = t1 - t0
    return {'seconds': wall, 'cpu_share': (c1 - c0) / wall, 'probe_messages_per_s': (b1 - b0) / wall,
            'sample_rate_hz': mon.fs, 'lost_samples': mon.continuity.lost_samples}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seconds', type=float, default=20.0)
    ap.add_argument('--repeat', type=int, default=5, help='runs of each command (median)')
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp())
    reference = reference_seconds()
    cpus = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {min(cpus)})                 # the offline records on one core
    try:
        offline_runs = {'steady': offline(['--speed', '4000', '--strategy', 'b', '--duration', '60',
                                           '--out', str(tmp / 's.npz')]),
                        'run_up': offline(['--ramp', '10000:13500:100', '--forcing', '0.005',
                                           '--out', str(tmp / 'r.npz')])}
    finally:
        os.sched_setaffinity(0, cpus)
    commands = as_a_user(tmp, max(a.repeat, 1))
    out = {**offline_runs, 'commands': commands, 'interpolation': interpolation_error(), 'node': node_cpu(a.seconds),
           'reference_s': (reference, reference_seconds())}
    if a.json:
        print(json.dumps(out, indent=2))
        return
    for k in ('steady', 'run_up'):
        r = out[k]
        print(f'hgb-twin {k:7s}: {r["record_s"]:.0f} s of 10 kHz record in {r["wall_s"]:.2f} s = '
              f'{r["times_real_time"]:.1f}x real time (target >= {TARGET[k]}x; {r["contact_s"]:.1f} s in touchdown)')
    for k, c in out['commands'].items():
        t = COMMAND_TARGET[k]
        print(f'hgb-twin {k:7s} as a user ({c["record_s"]:.0f} s record, median of {a.repeat}): points computed: '
              f'{c["computed_own_s"]:.2f} s own = {c["computed_own_x"]:.1f}x, {c["computed_wall_s"]:.2f} s wall = '
              f'{c["computed_wall_x"]:.1f}x; points stored: {c["stored_own_s"]:.2f} s own = {c["stored_own_x"]:.1f}x, '
              f'{c["stored_wall_s"]:.2f} s wall = {c["stored_wall_x"]:.1f}x (targets {t["own"]}x own, '
              f'{t["wall"]}x wall)')
    e = out['interpolation']
    print(f'run-up modal model: {e["points"]} points {e["step_rpm"]:.0f} rpm apart; at {e["checked_speeds"]} speeds '
          f'between them the cubic is within {e["max_eigenvalue_error_per_s"]:.3f} 1/s of the exact eigenvalues '
          f'and {100 * e["max_unbalance_response_error"]:.2f} % of the exact 1x response')
    n = out['node']
    print(f'sensor_node (twin, 10 kHz): CPU share {n["cpu_share"]:.3f} of one core (target <= 0.30), '
          f'{n["probe_messages_per_s"]:.0f} blocks/s, {n["lost_samples"]} samples lost, {n["seconds"]:.0f} s')
    print(f'this machine\'s reference (benchmarks/commands.py REFERENCE, median of 5): {out["reference_s"][0]:.2f} s '
          f'before, {out["reference_s"][1]:.2f} s after')


if __name__ == '__main__':
    sys.exit(main())
