"""hgb-model optimize at 15000 rpm: time, model evaluations and the least damping factor
found, against the paper's strategies a-e, for the four orifices and for the two
mounted actuators (the vertical pair), from a new model each, one core.

    python benchmarks/bench_optimize.py [--json]
"""
import argparse
import json
import os
import sys

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

from hgb_model.studies import Objective, optimize  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    out = {}
    for orifices in ((1, 2, 3, 4), (2, 4)):
        res = optimize(Objective(), 'damping', speed=15000.0, orifices=orifices, max_evaluations=40)
        best = max((v, k) for k, v in res.strategies.items())
        out[','.join(map(str, orifices))] = {**res.to_dict(), 'best_paper_strategy': best[1],
                                             'best_paper_value': best[0]}
        if not a.json:
            print(f'orifices {orifices}: least damping factor {res.value:.4f} at feed (kPa abs) '
                  + ', '.join(f'{p / 1e3:.1f}' for p in res.pressures)
                  + f'; best of a-e: {best[1]} {best[0]:.4f}; {res.evaluations} evaluations, {res.seconds:.1f} s')
    if a.json:
        print(json.dumps(out, indent=2))


if __name__ == '__main__':
    sys.exit(main())
