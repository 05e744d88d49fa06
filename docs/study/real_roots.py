"""Real roots of the rotor on its film (docs/closed_loop.md, "real eigenvalues"): does
M s^2 + C s + K + Z(s) = 0 have a root at a real s >= 0 (a static divergence at s = 0,
a growth without oscillation above), which the threshold search, examining the
oscillating modes, would not see?

    python docs/study/real_roots.py [--points -1,1,3,4,6,7] [--strategies a,b,c,d,e]
                                    [--speeds 2000,10000,20000,40000] [--control 2e7] [--json]

The test is :func:`hgb_model.divergence.real_roots` on the reduced rotor (12
modes): the eigenvalues of A(s) = M s^2 + C s + K + Z(s) at s = 0 and 60 values from
1 to 3e4 1/s.  ``hgb-model stability --real-roots`` runs it on any files.
``--control K``: the shipped rotor with its ball bearing a negative spring of K N/m,
which must diverge.  Points are rows of the conclusions study (its files with the
row's values and refit, ``hgb_model.studies.row_files``); -1 is the shipped files.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import yaml

from hgb_model.film import Bearing, BearingModel
from hgb_model.rotor import rig_system
from hgb_model.divergence import real_roots
from hgb_model.studies import load_study, read_results, row_files

ROOT = Path(__file__).resolve().parents[2]
STUDY = ROOT / 'docs' / 'study' / 'conclusions.yaml'
TABLE = ROOT / 'docs' / 'study' / 'conclusions.parquet'
ROTOR = ROOT / 'src' / 'hgb_model' / 'hgb_model' / 'data' / 'rig_rotor.yaml'


def models(points, strategy: str, grid, control: float | None, tmp: Path):
    """(label, rotor model) per point: study rows, -1 the shipped files, and the control."""
    if control is not None:
        r = yaml.safe_load(ROTOR.read_text())
        for b in r['bearings']:
            if b.get('type') != 'gas':
                b['kxx'] = b['kyy'] = -float(control)
        yield f'control: ball bearing {-control:.3g} N/m', rig_system(None, strategy=strategy, reduction=12,
                                                                      rotor_data=r)[0]
    study = load_study(STUDY)
    rows = {r['point']: r for r in read_results(TABLE)}
    for p in points:
        if p < 0:
            yield 'shipped files', rig_system(None, strategy=strategy, reduction=12)[0]
            continue
        row = rows[p]
        b, r = row_files(study, row)
        fb = tmp / f'bearing_{p}.yaml'
        fb.write_text(yaml.safe_dump(b))
        bm = BearingModel(Bearing.from_file(fb), grid)
        yield (f'point {p} (dead volume {row["orifices.dead_volume"] * 1e6:.2f} cm3, pocket '
               f'{row["orifices.pocket_volume"] * 1e9:.1f} mm3)',
               rig_system(None, strategy=strategy, bearing_model=bm, reduction=12, rotor_data=r)[0])


def main(argv=None) -> int:
    import tempfile
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--points', default='-1,1,3,4,6,7', help='conclusions-study rows; -1: the shipped files')
    ap.add_argument('--strategies', default='a,b,c,d,e')
    ap.add_argument('--speeds', default='2000,10000,20000,40000', help='rpm')
    ap.add_argument('--grid', default='36x12', help="the film's grid (the study's)")
    ap.add_argument('--control', type=float, default=None, metavar='K', help='add the diverging control (N/m)')
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args(argv)
    points = [int(x) for x in a.points.split(',') if x.strip()]
    speeds = [float(x) for x in a.speeds.split(',')]
    grid = tuple(int(x) for x in a.grid.split('x'))
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for strategy in a.strategies.split(','):
            for label, model in models(points, strategy, grid, a.control, Path(tmp)):
                for v in speeds:
                    n, where = real_roots(model, v)
                    out.append({'case': label, 'strategy': strategy, 'speed_rpm': v, 'negative_real': n,
                                'largest_s': where})
                    if not a.json:
                        print(f'{label}, {strategy} at {v:.0f} rpm: ' +
                              (f'{n} real eigenvalue(s) of A(s) below 0, up to s = {where:.0f} 1/s: a divergence (a real root; spinning, '
                               'perhaps a slow pair)'
                               if n else 'no real root in s = 0-3e4 1/s'), flush=True)
    if a.json:
        print(json.dumps(out, indent=2))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
