"""Can the paper's three Table 5 conclusions hold with a model that reproduces the
measured Tables 3-4?  For each pin throttle area A_t and pocket volume V (the two
feed parameters that decide pneumatic hammer), the clearance and the ball bearing's
stiffness and damping are fitted to Tables 3-4 (hgb_model.studies.calibration.calibrate, as
`hgb-model calibrate` does, grid 48x16), then the stability thresholds a-e are found
(grid 36x12, 2000-40000 rpm) and the conclusions checked.  docs/fidelity.md quotes the table.

Run: python docs/identifiability.py [--areas 3e-8,4.5e-8,6.17e-8] [--volumes 3e-9,1e-8,3e-8] [--json]
(about a minute a point on one core)."""
import argparse
import json
import sys
import time

import numpy as np
from hgb_model.film import BearingError
from hgb_model.rotor import threshold_fast
from hgb_model.studies import base_inputs, build, calibrate, read_points

FITTED = ('clearance', 'ball_stiffness', 'ball_damping')
STRATEGIES = 'abcde'


def conclusions(thr: dict) -> dict:
    """The paper's conclusions from thresholds (None: stable over the range)."""
    t = {k: np.inf if v is None else v for k, v in thr.items()}
    return {'i': all(t[s] > t['a'] for s in 'bcde'), 'ii': t['b'] > t['d'] and t['c'] > t['e'],
            'iii': t['c'] > t['b'] and t['e'] > t['d']}


def study_point(area, volume, bearing, rotor, source, points):
    b = bearing.with_orifices(throttle_area=area, pocket_volume=volume)
    row = {'throttle_area': area, 'pocket_volume': volume}
    try:
        fit = calibrate(points, FITTED, grid=(48, 16), bearing=b, max_nfev=40)
    except BearingError:                                   # the bearing cannot carry the rotor at any step
        row.update({n: None for n in FITTED}, admissible=False,
                   why='no equilibrium on the vertical pair at 400 kPa: the film cannot carry the rotor')
        return row
    v = {n: p['fitted'] for n, p in fit['parameters'].items()}
    row.update(v, frequency_error=fit['mean_frequency_error'], damping_error=fit['mean_damping_error'])
    thr = {}
    for s in STRATEGIES:
        try:
            thr[s] = threshold_fast(build(v, b, rotor, source, (36, 12), None, s)[0], 2000, 40000, n_scan=13).speed_rpm
        except BearingError as exc:
            thr[s] = None
            row.setdefault('errors', {})[s] = str(exc)
    row.update(admissible=True, thresholds=thr, conclusions=conclusions(thr))
    return row


def fmt(row) -> str:
    head = f'A_t {row["throttle_area"]:.3g} m^2  V {row["pocket_volume"] * 1e9:5.1f} mm^3  '
    if not row['admissible']:
        return head + row['why']
    head += f'C {row["clearance"] * 1e6:5.2f} um  k {row["ball_stiffness"]:.3g}  c {row["ball_damping"]:6.0f}  '
    t = ' '.join(f'{s} {"stable" if v is None else f"{v:.0f}"}' for s, v in row['thresholds'].items())
    c = ' '.join(f'{k}:{"holds" if v else "fails"}' for k, v in row['conclusions'].items())
    return head + f'Tables 3-4 {row["frequency_error"]:.2%} {row["damping_error"]:.4f} | {t} | {c}'


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--areas', default='3e-8,4.5e-8,6.17e-8,8.5e-8,1.2e-7', help='throttle areas (m^2)')
    ap.add_argument('--volumes', default='3e-9,1e-8,3e-8', help='pocket volumes (m^3)')
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args(argv)
    try:
        areas = [float(x) for x in a.areas.split(',')]
        volumes = [float(x) for x in a.volumes.split(',')]
    except ValueError:
        print('--areas and --volumes take comma-separated numbers', file=sys.stderr)
        return 2
    bearing, rotor, source = base_inputs(None, None)
    points = read_points()
    rows, t0 = [], time.perf_counter()
    for i, (area, volume) in enumerate((x, y) for x in areas for y in volumes):
        rows.append(study_point(area, volume, bearing, rotor, source, points))
        print(f'[{i + 1}/{len(areas) * len(volumes)}, {time.perf_counter() - t0:.0f} s] {fmt(rows[-1])}',
              file=sys.stderr, flush=True)
    if a.json:
        print(json.dumps(rows, indent=2))
    else:
        print('\n'.join(fmt(r) for r in rows))
    return 0


if __name__ == '__main__':
    sys.exit(main())
