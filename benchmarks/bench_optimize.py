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

from commands import executable, timed  # noqa: E402  (benchmarks/commands.py)

from hgb_model.studies import Objective, optimize  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--json', action='store_true')
    ap.add_argument('--repeat', type=int, default=5, help='runs of the command as a user runs it (median)')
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
        # as a user runs it: a new process each run, its own seconds and the wall time
        user = timed([executable('hgb-model'), 'optimize', '--speed', '15000', '--orifices', ','.join(map(str, orifices)),
                      '--json'], a.repeat)
        out[','.join(map(str, orifices))]['as_a_user'] = {k: user[k] for k in ('own_s', 'wall_s', 'own_all', 'wall_all')}
        if not a.json:
            print(f'  hgb-model optimize --speed 15000 --orifices {",".join(map(str, orifices))} --json: '
                  f'{user["own_s"]:.2f} s own, {user["wall_s"]:.2f} s wall (median of {a.repeat}; kernel {res.seconds:.2f} s)')
    if a.json:
        print(json.dumps(out, indent=2))


if __name__ == '__main__':
    sys.exit(main())
