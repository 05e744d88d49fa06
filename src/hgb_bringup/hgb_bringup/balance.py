"""hgb-balance: influence-coefficient balancing from a reference run and trial runs (bags,
or CSV/.npz with t, x, y, angle): single-plane with one trial run, two-plane with two
(one trial per plane), least squares over both probes and one speed (``--speed``) or a
band (``--speeds``; the reference run's windows there).

``--trial MASS@ANGLE,PLANE``: the trial mass (in your unit: g, or g mm; the correction comes
in the same), its angle in degrees from the keyphasor mark in the direction of rotation,
and its plane (1 or 2); one per trial run, in the trial runs' order.  ``--verify RUN``: a
run with the correction fitted, its vectors against the predicted residual.  The 1X
vectors are those of ``hgb-runup`` (same windows, same phase convention: the mass angle
and the vectors' lag are measured from the same keyphasor mark).  Exit codes: 0 done,
2 bad input.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from hgb_core.cli_common import EXIT_OK, Parser, UsageError, guarded, json_text, mass_at_angle_type
from hgb_core.provenance import path_record, provenance
from hgb_identification import balance as bal

from .runup import positive_rpm, rpm_range, track_file

#: ``--trial MASS@ANGLE,PLANE``: a trial mass (> 0) at an angle in plane 1 or 2
TRIAL = mass_at_angle_type('--trial', 'PLANE (1 or 2)', '2@90,1', hi=1e9, where_ok=lambda p: p in (1, 2),
                           positive=True)


def build_parser() -> Parser:
    ap = Parser(prog='hgb-balance', description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('reference', metavar='REFERENCE_BAG')
    ap.add_argument('trials', metavar='TRIAL_BAG', nargs='+', help='one trial run per plane (1 or 2)')
    ap.add_argument('--trial', type=TRIAL, action='append', required=True, metavar='MASS@ANGLE,PLANE',
                    help='the trial of each trial run, in order')
    sel = ap.add_mutually_exclusive_group(required=True)
    sel.add_argument('--speed', type=positive_rpm('--speed'), metavar='RPM', help='balance at one speed')
    sel.add_argument('--speeds', type=rpm_range('--speeds'), metavar='LO:HI', help='least squares over a band')
    ap.add_argument('--verify', metavar='RUN', help='a run with the correction fitted: measured against predicted')
    ap.add_argument('--json', action='store_true', help='print one JSON object')
    return ap


def main(argv=None) -> int:
    return guarded('hgb-balance', lambda: _main(argv))


def _main(argv) -> int:
    a = build_parser().parse_args(argv)
    if len(a.trial) != len(a.trials):
        raise UsageError(f'{len(a.trials)} trial run(s) and {len(a.trial)} --trial: one --trial per trial run')
    planes = [p for _, _, p in a.trial]
    if len(a.trials) > 2 or sorted(planes) != list(range(1, len(planes) + 1)):
        raise UsageError('one trial run for plane 1, or two: one for plane 1 and one for plane 2 (planes '
                         f'given: {planes})')
    t0 = time.perf_counter()
    ref = track_file(a.reference)
    speeds = bal.band_speeds(ref, a.speeds, a.speed)
    V0 = bal.vectors_at(ref, speeds)
    order_ = np.argsort(planes)
    runs = [bal.vectors_at(track_file(a.trials[i]), speeds) for i in order_]
    masses = [a.trial[i][0] * np.exp(1j * np.radians(a.trial[i][1])) for i in order_]
    H = bal.influence(V0, runs, masses)
    W, resid, cond = bal.correction(V0, H)
    out = {'speeds_rpm': speeds.tolist(), 'planes': len(W),
           # per plane: the 1X per unit trial mass, rms over the speeds, and at each speed per probe
           'influence': [{'plane': p + 1, 'rms_m_per_unit': bal.rms(H[:, p]),
                          'per_speed': [{'x': bal.polar(H[2 * i, p]), 'y': bal.polar(H[2 * i + 1, p])}
                                        for i in range(speeds.size)]} for p in range(len(W))],
           'correction': [{'plane': p + 1, 'mass': bal.polar(W[p])[0], 'angle_deg': bal.polar(W[p])[1]}
                          for p in range(len(W))],
           'reference_rms_m': bal.rms(V0), 'predicted_residual_rms_m': bal.rms(resid),
           'condition_number': cond, 'warnings': []}
    if cond > 100:
        out['warnings'].append(f'the planes\' influences are nearly parallel (condition number {cond:.0f}): '
                               'the correction is ill-determined; use planes farther apart or more speeds')
    if a.verify:
        Vv = bal.vectors_at(track_file(a.verify), speeds)
        out['verify'] = {'measured_rms_m': bal.rms(Vv), 'predicted_rms_m': bal.rms(resid),
                         'reduction': 1 - bal.rms(Vv) / bal.rms(V0),
                         'measured_minus_predicted_rms_m': bal.rms(Vv - resid)}
    out['seconds'] = round(time.perf_counter() - t0, 3)
    out['inputs'] = provenance('hgb-balance', 'hgb_bringup', reference=path_record(a.reference),
                               trials=[path_record(t) for t in a.trials], trial=[list(t) for t in a.trial],
                               speed_rpm=a.speed, speeds_rpm=None if a.speeds is None else list(a.speeds),
                               verify=None if a.verify is None else path_record(a.verify))
    for w in out['warnings']:
        print(f'hgb-balance: WARN: {w}', file=sys.stderr)
    print(json_text(out, indent=2) if a.json else format_result(out))
    return EXIT_OK


def format_result(o: dict) -> str:
    sp = o['speeds_rpm']
    where = f'{sp[0]:.0f} rpm' if len(sp) == 1 else f'{len(sp)} speeds {sp[0]:.0f}-{sp[-1]:.0f} rpm'
    lines = [f'{o["planes"]}-plane balance at {where}: reference 1X {o["reference_rms_m"] * 1e6:.2f} µm rms']
    for c in o['correction']:
        lines.append(f'  correction plane {c["plane"]}: {c["mass"]:.3g} at {c["angle_deg"]:.1f} deg '
                     '(from the keyphasor, with rotation; the trial mass\'s unit)')
    lines.append(f'  predicted residual {o["predicted_residual_rms_m"] * 1e6:.2f} µm rms: the least squares\' misfit, '
                 f'the reference and trial runs\' noise in it (condition number {o["condition_number"]:.1f})')
    if 'verify' in o:
        v = o['verify']
        lines.append(f'  verify run: {v["measured_rms_m"] * 1e6:.2f} µm rms measured, {v["predicted_rms_m"] * 1e6:.2f} '
                     f'predicted ({100 * v["reduction"]:.0f} % below the reference)')
    return '\n'.join(lines)
