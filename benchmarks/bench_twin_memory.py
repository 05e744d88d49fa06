"""Resident memory of the twin's model as it visits new operating points, as sensor_node's
twin does at each strategy switch (the feed pressures pass through new sets on their way):
``--points`` random sets of four orifice pressures (20 kPa steps, ambient to 800 kPa) at
4000 rpm, each computed in a fresh process's :class:`hgb_model.twin.TwinModel`, the RSS
every 10 points; once as shipped (the film's LUs released after each point,
:mod:`hgb_model.film_work`) and once keeping them (the release made a no-op), in the same
run.  The slope is the growth per new point past the first 40 (the bearing model's 32
Reynolds problems by then all held).

    python benchmarks/bench_twin_memory.py [--points 80] [--json]
"""
import argparse
import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

CHILD = '''
import json, os, sys
import numpy as np
from procstat import rss_mb
from hgb_model import film_work
from hgb_model.twin import TwinModel
if sys.argv[2] == 'kept':
    film_work.release_film_work = lambda bm: 0
def rss():
    return rss_mb(os.getpid())
m = TwinModel()
rng = np.random.default_rng(0)
out = [(0, rss())]
for k in range(int(sys.argv[1])):
    m.point(4000.0, tuple(float(v) for v in rng.choice(np.arange(101325.0, 800e3, 20e3), 4)))
    if k % 10 == 9:
        out.append((k + 1, rss()))
        print(f'  {sys.argv[2]}: {k + 1} points, {out[-1][1]:.0f} MB', file=sys.stderr, flush=True)
print(json.dumps(out))
'''


def run(points: int, variant: str) -> dict:
    r = subprocess.run([sys.executable, '-c', CHILD, str(points), variant], stdout=subprocess.PIPE, text=True,
                       check=True, cwd=HERE)                    # -c: procstat from the working folder
    rows = json.loads(r.stdout.strip().splitlines()[-1])
    late = [(n, mb) for n, mb in rows if n >= 40]
    slope = (late[-1][1] - late[0][1]) / (late[-1][0] - late[0][0]) if len(late) > 1 else float('nan')
    return {'rss_mb': rows, 'start_mb': rows[0][1], 'end_mb': rows[-1][1], 'mb_per_point_past_40': slope}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--points', type=int, default=80, help='new operating points (default 80)')
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    res = {v: run(a.points, v) for v in ('released', 'kept')}
    if a.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f'the twin\'s model over {a.points} new operating points (RSS, MB):')
    for v, r in res.items():
        print(f'  {v:9s} {r["start_mb"]:5.0f} -> {r["end_mb"]:5.0f} MB, {r["mb_per_point_past_40"]:.2f} MB per point '
              'past 40')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
