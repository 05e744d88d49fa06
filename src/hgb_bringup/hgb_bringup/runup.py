"""hgb-runup: a recorded run-up or coast-down as a rotordynamics lab reads it: the 1X and
2X vectors per probe against speed by order tracking on the encoder angle (amplitude in
um pk, phase in degrees of lag from the keyphasor: the angle the shaft turns from the
encoder's zero to the probe's positive peak), their noise, slow-roll compensation, the
critical speeds with their half-power amplification factor and API 684's separation
margins, the shaft centreline, and the full-spectrum cascade of x + i y.

INPUT: a rosbag2 bag (directory or .mcap; ``--step N`` one campaign step,
``--window T0:T1`` s from its first sample), or a CSV/.npz with t, x, y, angle (as
hgb-twin writes).  The speed is the angle's rate.  ``--compare-model STRATEGY`` lays the
model's 1X response at the probes beside the measured one, its unbalance (amount and
angle) fitted to the compensated vectors by least squares.  Writes DIR/runup_vectors.csv
and, with ``--plot``, DIR/runup_bode.png, runup_polar.png, runup_centreline.png and
runup_cascade.png.  Exit codes: 0 done, 2 bad input.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from hgb_core.cli_common import EXIT_OK, Parser, UsageError, finite_type, guarded, interval_type, json_text
from hgb_core.provenance import path_record, provenance
from hgb_identification import order
from hgb_identification.records import is_bag, load
from hgb_identification.selection import bag_context, step_span, window_arg

#: The number of model speeds laid over the measured curve.
MODEL_SPEEDS = 80


def rpm_range(what: str):
    return interval_type(what, 'rpm')


def orders_arg(text: str) -> tuple[int, ...]:
    try:
        ks = tuple(sorted({int(v) for v in text.split(',')}))
    except ValueError:
        raise argparse.ArgumentTypeError(f'malformed --orders {text!r} (e.g. 1,2)') from None
    if not ks or ks[0] < 1 or ks[-1] > 8:
        raise argparse.ArgumentTypeError(f'--orders {text!r}: orders 1..8')
    return ks


def positive_rpm(what: str):
    """``type=`` for a speed (rpm, at least 1)."""
    return finite_type(what, 1.0, 1e6)


def build_parser() -> Parser:
    ap = Parser(prog='hgb-runup', description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('input', metavar='BAG', help='a bag (directory or .mcap), or a CSV/.npz with t,x,y,angle')
    sel = ap.add_mutually_exclusive_group()
    sel.add_argument('--step', type=int, metavar='N', help='a campaign bag\'s step N (its dwell or ramp)')
    sel.add_argument('--window', type=window_arg, metavar='T0:T1', help='s from the record\'s first sample')
    ap.add_argument('--out', required=True, metavar='DIR', help='where the vectors (CSV) and plots go')
    sr = ap.add_mutually_exclusive_group()
    sr.add_argument('--slow-roll', type=positive_rpm('--slow-roll'), metavar='RPM', help='slow-roll speed: its vectors are '
                    'subtracted (runout compensation)')
    sr.add_argument('--slow-roll-band', type=rpm_range('--slow-roll-band'), metavar='LO:HI',
                    help='slow-roll band: the mean of its vectors is subtracted')
    ap.add_argument('--orders', type=orders_arg, default=(1, 2), metavar='1,2', help='orders tracked (default 1,2)')
    ap.add_argument('--revolutions', type=int, default=order.REVOLUTIONS, metavar='N',
                    help=f'revolutions per window (default {order.REVOLUTIONS}; windows overlap by half)')
    ap.add_argument('--operating', type=rpm_range('--operating'), metavar='MIN:MAX',
                    help='operating speed range (rpm): shaded, and the critical speeds\' separation margins')
    ap.add_argument('--compare-model', metavar='STRATEGY', help='the model\'s 1X at the probes for this '
                    'pressurisation strategy (a-e), its unbalance fitted')
    ap.add_argument('--topic', default=None, help='probe topic in a bag (default the interfaces\')')
    ap.add_argument('--json', action='store_true', help='print one JSON object')
    ap.add_argument('--plot', action='store_true', help='write the PNG figures into DIR')
    return ap


def main(argv=None) -> int:
    return guarded('hgb-runup', lambda: _main(argv))


def _main(argv) -> int:
    a = build_parser().parse_args(argv)
    if a.revolutions < 2:
        raise UsageError(f'--revolutions {a.revolutions}: at least 2')
    if 1 not in a.orders and (a.compare_model or a.operating):
        raise UsageError('--compare-model and --operating judge the 1X: include order 1 in --orders')
    t0 = time.perf_counter()
    records, gaps = read_record(a.input, a.step, a.window, a.topic)
    rec = max(records, key=lambda r: r.x.size)
    raw = order.track(rec.x, rec.y, rec.angle, rec.fs, a.orders, a.revolutions)
    out = analyse(raw, a)
    if len(records) > 1:
        out['warnings'].append(f'the record has {len(gaps)} gap(s): its longest part ({rec.x.size / rec.fs:.1f} s) '
                               'is analysed')
    f, A, speeds = order.full_spectrum(rec.x, rec.y, rec.angle, rec.fs)
    peaks = order.non_synchronous_peaks(f, A, speeds, a.orders)
    out['record'] = {'samples': int(rec.x.size), 'sample_rate_hz': rec.fs, 'duration_s': rec.x.size / rec.fs,
                     'parts': len(records), 'gaps': len(gaps)}
    out['cascade'] = {'windows': int(speeds.size), 'resolution_hz': float(f[1] - f[0]),
                      'non_synchronous_peaks': [{'frequency_hz': q, 'speed_rpm': s} for q, s in peaks]}
    folder = Path(a.out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        out['files'] = [write_vectors(folder / 'runup_vectors.csv', raw, out['_comp'])]
        if a.plot:
            out['files'] += plots(raw, out, f, A, speeds, peaks, a, folder)
    except OSError as exc:
        raise UsageError(f'cannot write to {a.out}: {exc.strerror or exc}') from None
    del out['_comp'], out['_model']
    out['seconds'] = round(time.perf_counter() - t0, 3)
    out['inputs'] = provenance('hgb-runup', 'hgb_bringup', input=path_record(a.input), step=a.step,
                               window_s=None if a.window is None else list(a.window), orders=list(a.orders),
                               revolutions=a.revolutions, slow_roll_rpm=a.slow_roll,
                               slow_roll_band_rpm=None if a.slow_roll_band is None else list(a.slow_roll_band),
                               operating_rpm=None if a.operating is None else list(a.operating),
                               compare_model=a.compare_model)
    for w in out['warnings']:
        print(f'hgb-runup: WARN: {w}', file=sys.stderr)
    print(json_text(out, indent=2) if a.json else format_result(out))
    return EXIT_OK


def read_record(path: str, step: int | None = None, window=None, topic: str | None = None):
    """The records (split at gaps) and gaps of a file, one campaign step or window of it."""
    p = Path(path)
    ctx = bag_context(p) if is_bag(p) and p.exists() else None
    if step is not None and ctx is None:
        raise UsageError('--step needs a campaign bag (a CSV or .npz has no steps: use --window)')
    span, relative = (step_span(ctx, step), False) if step is not None else (window, True)
    kw = {} if topic is None else {'topic': topic}
    records, gaps, _ = load(path, None, span=span, relative=relative, **kw)
    return records, gaps


def track_file(path: str, revolutions: int = order.REVOLUTIONS) -> order.OrderTrack:
    """The 1X track of a whole record (its longest gap-free part)."""
    records, _ = read_record(path)
    rec = max(records, key=lambda r: r.x.size)
    return order.track(rec.x, rec.y, rec.angle, rec.fs, (1,), revolutions)


def analyse(raw: order.OrderTrack, a) -> dict:
    """The vectors (raw, compensated), critical speeds, centreline and model fit as a dict."""
    warnings_ = []
    sp = raw.speed_rpm
    if np.ptp(sp) < 0.05 * max(sp.max(), 1.0):
        warnings_.append(f'the record spans {sp.min():.0f}-{sp.max():.0f} rpm only: a dwell, not a run-up')
    d = np.diff(sp)
    if d.size and 0.1 < np.mean(d > 0) < 0.9 and np.ptp(sp) > 200:
        warnings_.append('the speed both rises and falls in the record: the curves mix run-up and coast-down')
    comp, slow = None, None
    if a.slow_roll is not None or a.slow_roll_band is not None:
        v, s, used = order.slow_roll_vector(raw, a.slow_roll, a.slow_roll_band)
        comp = raw.compensated(v, s)
        slow = {**used, 'vectors': {f'{k}X': {q: _vector(v[j, i], s[j, i]) for i, q in enumerate('xy')}
                                    for j, k in enumerate(raw.orders)}}
    judged = (comp or raw).sorted_by_speed()
    crit = order.critical_speeds(judged, 1, a.operating) if 1 in raw.orders else []
    model = fit_model(judged, a.compare_model) if a.compare_model else None
    out = {'speeds_rpm': [float(sp.min()), float(sp.max())], 'windows': int(sp.size),
           'revolutions_per_window': a.revolutions, 'convention': 'x = Re(X e^{i k phi}); lag = -arg X (deg) from '
           'the keyphasor, in the direction of rotation; amplitude m pk; sigma: each of Re X, Im X',
           'slow_roll': slow, 'critical_speeds': crit, 'operating_rpm': None if a.operating is None else
           list(a.operating),
           'centreline': {'speed_rpm': judged.speed_rpm.tolist(), 'x_m': judged.mean[:, 0].tolist(),
                          'y_m': judged.mean[:, 1].tolist()},
           'vectors': _vectors(raw, comp), 'warnings': warnings_, '_comp': comp, '_model': model}
    if model is not None:
        out['model'] = {k: v for k, v in model.items() if k not in ('speeds_rpm', 'X')}
    return out


def _vector(X, sigma) -> dict:
    """A vector (or, for arrays, a series of them) as amplitude, lag and noise for JSON."""
    lag = order.lag_deg(X)
    if np.ndim(X):
        return {'amplitude_m': np.abs(X).tolist(), 'lag_deg': lag.tolist(), 'sigma_m': np.asarray(sigma).tolist()}
    return {'amplitude_m': float(abs(X)), 'lag_deg': float(lag), 'sigma_m': float(sigma)}


def _vectors(raw, comp) -> dict:
    out = {'time_s': raw.time_s.tolist(), 'speed_rpm': raw.speed_rpm.tolist()}
    for j, k in enumerate(raw.orders):
        for i, q in enumerate('xy'):
            e = _vector(raw.X[:, j, i], raw.sigma[:, j, i])
            if comp is not None:
                e['compensated'] = _vector(comp.X[:, j, i], comp.sigma[:, j, i])
            out[f'{k}X_{q}'] = e
    return out


def write_vectors(path: Path, raw, comp) -> str:
    """The vectors per window (:meth:`OrderTrack.columns`; compensated ones tagged ``_comp``)."""
    from .export import write_csv
    return str(write_csv(path, {}, raw.columns() | ({} if comp is None else comp.columns('_comp')), '%.9g'))


def fit_model(tr: order.OrderTrack, strategy: str) -> dict:
    """The model's 1X at the probes (the disc's node) over the track's speeds for one
    strategy, scaled by the complex unbalance that fits the measured 1X best (least
    squares over both probes and every window)."""
    from hgb_core.strategy import StrategyError, resolve
    from hgb_model.rotor import rig_system
    try:
        resolve(strategy)
    except StrategyError as exc:
        raise UsageError(f'--compare-model {strategy!r}: {exc}') from None
    model, _ = rig_system(None, strategy=strategy, reduction=12)
    node = model.rotor.discs[0].node if model.rotor.discs else 1
    i = 4 * (node - 1)
    j = tr.orders.index(1)
    grid = np.linspace(tr.speed_rpm.min(), tr.speed_rpm.max(), MODEL_SPEEDS)
    Xg = np.array([model.unbalance_response(float(s), node, 1.0)[i:i + 2] for s in grid])     # per kg m
    Xm = order.interp_vectors(tr.speed_rpm, grid, Xg)
    meas = tr.X[:, j, :]
    U = complex(np.sum(np.conj(Xm) * meas) / np.sum(np.abs(Xm) ** 2))
    resid = meas - U * Xm
    return {'strategy': strategy, 'node': node, 'unbalance_g_mm': abs(U) * 1e6,
            'unbalance_angle_deg': float(np.mod(np.degrees(np.angle(U)), 360)),
            'rms_misfit_m': float(np.sqrt(np.mean(np.abs(resid) ** 2))),
            'rms_measured_m': float(np.sqrt(np.mean(np.abs(meas) ** 2))),
            'speeds_rpm': grid, 'X': U * Xg}


def plots(raw, out, f, A, speeds, peaks, a, folder) -> list[str]:
    from hgb_identification import order_plots as op

    from .graph import rig_clearance
    comp = out['_comp']
    title = Path(a.input).name + (f' step {a.step}' if a.step is not None else '')
    model = out['_model']
    files = [op.bode(raw.sorted_by_speed(), None if comp is None else comp.sorted_by_speed(), out['critical_speeds'],
                     a.operating, folder, title, None if model is None else (model['speeds_rpm'], model['X'])),
             op.polar((comp or raw).sorted_by_speed(), folder, title),
             op.centreline(raw.sorted_by_speed(), rig_clearance(), folder, title),
             op.cascade(f, A, speeds, peaks, folder, title)]
    return files


def format_result(o: dict) -> str:
    lo, hi = o['speeds_rpm']
    lines = [f'order tracking: {o["windows"]} windows of {o["revolutions_per_window"]} revolutions, {lo:.0f}-{hi:.0f} rpm, '
             f'{o["record"]["duration_s"]:.1f} s ({o["seconds"]:.2f} s)']
    if o['slow_roll']:
        s = o['slow_roll']
        where = f'{s["speed_rpm"]:.0f} rpm' if 'speed_rpm' in s else f'{s["band_rpm"][0]:g}-{s["band_rpm"][1]:g} rpm'
        v = s['vectors'].get('1X', next(iter(s['vectors'].values())))
        lines.append(f'  slow roll at {where}: 1X runout x {v["x"]["amplitude_m"] * 1e6:.2f} µm at '
                     f'{v["x"]["lag_deg"]:.0f} deg, y {v["y"]["amplitude_m"] * 1e6:.2f} µm at {v["y"]["lag_deg"]:.0f} deg'
                     ' (subtracted)')
    for c in o['critical_speeds']:
        af = c['amplification_factor']
        line = (f'  critical speed {c["speed_rpm"]:.0f} rpm: 1X {c["amplitude_m"] * 1e6:.2f} µm (orbit semi-major), '
                f'AF {"-" if af is None else f"{af:.1f}"}')
        if c.get('phase_change_deg'):
            line += f', phase change across the half-power band {c["phase_change_deg"][0]:.0f} deg (x)'
        if c['separation_margin'] is not None:
            line += (f'; separation margin {100 * c["separation_margin"]:.1f} %, API 684 asks '
                     f'{100 * (c["required_margin"] or 0):.1f} %: ' + ('met' if c['margin_met'] else 'NOT met'))
        lines.append(line)
    if not o['critical_speeds']:
        lines.append('  no critical speed in the range (no 1X peak that stands out as a resonance)')
    if o.get('model'):
        m = o['model']
        lines.append(f'  model ({m["strategy"]}): unbalance {m["unbalance_g_mm"]:.2f} g mm at {m["unbalance_angle_deg"]:.0f}'
                     f' deg fitted; rms misfit {m["rms_misfit_m"] * 1e6:.2f} of {m["rms_measured_m"] * 1e6:.2f} µm')
    cl = o['centreline']
    if cl['speed_rpm']:
        lines.append(f'  centreline: x {cl["x_m"][0] * 1e6:+.1f} -> {cl["x_m"][-1] * 1e6:+.1f} µm, '
                     f'y {cl["y_m"][0] * 1e6:+.1f} -> {cl["y_m"][-1] * 1e6:+.1f} µm over the speed range')
    n = len(o['cascade']['non_synchronous_peaks'])
    lines.append(f'  full spectrum: {o["cascade"]["windows"]} windows, {n} non-synchronous peaks marked')
    lines += [f'  wrote {f}' for f in o['files']]
    return '\n'.join(lines)
