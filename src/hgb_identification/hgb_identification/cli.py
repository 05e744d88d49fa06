"""hgb-identify: natural frequencies, damping factors and whirl of the rotor's modes
from a probe record.

INPUT is a CSV with header t,x,y (s, m), an .npz with arrays t, x, y, or a
rosbag2 bag (directory or .mcap) holding the probe topic of docs/interfaces.md.
A record with gaps is split at them (never bridged); the longest part is
identified and the gaps are reported.  ``--step N`` identifies one step of a
campaign bag (its dwell), ``--window T0:T1`` one time window; a record that spans
several operating points (campaign steps, speeds, setpoints) is identified only
with a warning naming them, as is a window that is not one stationary operating
point (a speed ramp; a growing or unsteady response reports no damped mode).
``--no-rotor`` (``--speed 0``): no rotor turning, no synchronous harmonics looked
for.  Exit codes: 0 modes found, 1 none found or all refused (the warnings say
why, and name the strongest peaks outside the band), 2 bad input.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from hgb_core import interfaces as itf
from hgb_core.cli_common import EXIT_FAILED, EXIT_OK, Parser, UsageError, finite_type, guarded, interval_type, json_text
from hgb_core.provenance import path_record, provenance

from .identify import METHODS, identify
from .records import is_bag, load
from .selection import bag_context, step_span, window_arg

#: ``--band LO:HI`` (Hz).
band = interval_type('band', 'Hz', lo_open=True)


def build_parser() -> Parser:
    ap = Parser(prog='hgb-identify', description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('input', metavar='INPUT')
    ap.add_argument('--fs', type=finite_type('--fs', 1e-300), help='sample rate (Hz); default: from the data')
    ap.add_argument('--speed', type=finite_type('--speed', 0.0), metavar='RPM',
                    help='running speed, when the record has no encoder angle (0: no rotor turning, as --no-rotor)')
    ap.add_argument('--no-rotor', action='store_true',
                    help='no rotor turning in the record (a structure, a rotor at rest): no synchronous harmonics '
                         'are looked for or removed (the same as --speed 0)')
    ap.add_argument('--method', default='auto', choices=METHODS,
                    help='ssi, decay (impacts) or auto: ssi, with the decays as a cross-check where impacts are '
                         'found (default)')
    ap.add_argument('--band', type=band, default=(20.0, 400.0), metavar='LO:HI', help='Hz (default 20:400)')
    ap.add_argument('--topic', default=itf.PROBE.name, help='probe topic in a bag (default %(default)s)')
    sel = ap.add_mutually_exclusive_group()
    sel.add_argument('--step', type=int, metavar='N', help='a campaign bag\'s step N (its dwell)')
    sel.add_argument('--window', type=window_arg, metavar='T0:T1', help='s from the record\'s first sample')
    ap.add_argument('--json', action='store_true', help='print one JSON object')
    ap.add_argument('--plot', metavar='DIR', help='stabilisation diagram over the spectrum, fitted decays (PNG)')
    return ap


def main(argv=None) -> int:
    return guarded('hgb-identify', lambda: _main(argv))


def _main(argv) -> int:
    a = build_parser().parse_args(argv)
    if a.no_rotor:
        if a.speed not in (None, 0.0):
            raise UsageError(f'--no-rotor with --speed {a.speed:g}: a rotor turning or not (give one)')
        a.speed = 0.0
    t0 = time.perf_counter()
    p = Path(a.input)
    ctx = bag_context(p) if is_bag(p) and p.exists() else None
    if a.step is not None and ctx is None:
        raise UsageError('--step needs a campaign bag (a CSV or .npz has no steps: use --window)')
    span, relative = (step_span(ctx, a.step), False) if a.step is not None else (a.window, True)
    records, gaps, damage = load(a.input, a.fs, a.topic, span, relative)
    rec = max(records, key=lambda r: r.x.size)
    load_s = time.perf_counter() - t0
    spans = [] if ctx is None else ctx.operating_points(rec.t0, rec.t0 + rec.x.size / rec.fs)
    warnings_ = []
    if len(spans) > 1 or (spans and not ctx.events and a.step is None):
        warnings_.append('the record spans several operating points: ' + ', '.join(spans) +
                         '; identify one with --step N or --window T0:T1')
    res = identify(rec.x, rec.y, rec.fs, a.speed, rec.angle, a.method, a.band)
    warnings_ += res.warnings
    out = res.to_dict()
    out['record'] = {'samples': int(rec.x.size), 'sample_rate_hz': rec.fs, 'start_s': rec.t0,
                     'duration_s': rec.x.size / rec.fs, 'parts': len(records), 'load_seconds': load_s}
    out['gaps'] = [{'after_s': g.after_s, 'missing_samples': g.missing_samples} for g in gaps]
    out['operating_points'] = spans
    out['warnings'] = warnings_
    if a.step is not None or a.window is not None:
        out['record']['selected'] = {'step': a.step} if a.step is not None else {'window_s': list(a.window)}
    if damage is not None:
        out['bag'] = damage
    out['inputs'] = provenance('hgb-identify', 'hgb_identification', input=path_record(a.input), speed_rpm=a.speed,
                               method=a.method, band_hz=list(a.band), topic=a.topic, step=a.step,
                               window_s=None if a.window is None else list(a.window))
    if a.plot:
        from .plots import decay_plot, stabilisation_diagram
        try:
            out['plots'] = [stabilisation_diagram(res, a.plot, a.band)]
            if res.method == 'decay':
                out['plots'].append(decay_plot(res, a.plot))
        except OSError as exc:
            raise UsageError(f'cannot write plots to {a.plot}: {exc.strerror or exc}') from None
    for w in warnings_:
        print(f'hgb-identify: WARN: {w}', file=sys.stderr)
    if a.json:
        print(json_text(out, indent=2))
    else:
        print(format_result(out))
    return EXIT_OK if res.modes else EXIT_FAILED           # nothing found (or all refused): a failed identification


def format_result(o: dict) -> str:
    r = o['record']
    lines = [f'{o["method"]} identification of {r["duration_s"]:.2f} s at {r["sample_rate_hz"]:.0f} Hz '
             f'(decimated to {o["sample_rate_used_hz"]:.0f} Hz)']
    if o['gaps']:
        lines.append(f'  {len(o["gaps"])} gap(s) in the record: ' + ', '.join(
            f'{g["missing_samples"]} samples after {g["after_s"]:.4f} s' for g in o['gaps'])
            + f'; identified the longest of {r["parts"]} parts')
    if o['running_speed_hz']:
        lines.append(f'  running speed {o["running_speed_hz"] * 60:.1f} rpm; harmonics removed and excluded at '
                     + ', '.join(f'{f:.2f}' for f in o['excluded_harmonics_hz']) + ' Hz')
    lines.append(f'  {"f_n (Hz)":>10s} {"+-":>6s} {"f_d (Hz)":>9s} {"damping":>8s} {"+-":>7s}  whirl')
    for m in o['modes']:
        lines.append(f'  {m["frequency_hz"]:10.3f} {m["frequency_std_hz"]:6.3f} {m["damped_frequency_hz"]:9.3f} '
                     f'{m["damping_factor"]:8.4f} {m["damping_std"]:7.4f}  {m["whirl"]}')
    if not o['modes']:
        lines.append('  no mode found in the band' if not o.get('refused_modes') else
                     '  no mode reported: the window is not one stationary operating point (see the warnings); '
                     'its damped poles, refused: ' + ', '.join(f'{m["frequency_hz"]:.2f} Hz' for m in o['refused_modes']))
    if o.get('decay_modes'):
        lines.append(f'  free decays of {o["impacts"]} impacts (cross-check): ' + ', '.join(
            f'{m["frequency_hz"]:.2f} Hz {m["damping_factor"]:.4f} {m["whirl"]}' for m in o['decay_modes']))
    if o.get('log_decrement_damping'):
        lines.append(f'  log-decrement cross-check (dominant mode): damping {np.nanmean(o["log_decrement_damping"]):.4f}')
    lines.append(f'  {o["seconds"]:.3f} s' + (f'; plots: {", ".join(o["plots"])}' if o.get('plots') else ''))
    return '\n'.join(lines)


if __name__ == '__main__':
    raise SystemExit(main())
