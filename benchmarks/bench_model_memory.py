"""Resident memory of model_node's prediction over many distinct operating points: the
bearing's K, D and the rotor-bearing modes (hgb_model.rotor.Predictor, what model_node
calls) at ``--points`` operating points (speed and four measured feed pressures, each new),
the process's RSS printed every tenth of them.  With the model's caches bounded
(hgb_core.lru) the RSS is flat once they are full.

    python benchmarks/bench_model_memory.py [--points 2000] [--grid 24x8] [--json]
"""
import argparse
import json
import os
import resource
import sys
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import numpy as np  # noqa: E402

from hgb_model import film_work  # noqa: E402
from hgb_model.film import BearingModel  # noqa: E402
from hgb_model.rotor import Predictor  # noqa: E402


def rss_mb() -> float:
    for line in open('/proc/self/status'):
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024
    return float('nan')


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--points', type=int, default=2000)
    ap.add_argument('--grid', default='24x8', help='the film mesh (the node ships 72x24; the memory per point '
                                                   'scales with it, the bound does not)')
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    rng = np.random.default_rng(1)
    model = BearingModel.from_file(None, a.grid)
    predictor = Predictor(model)
    samples, t0 = [], time.perf_counter()
    for i in range(a.points):
        speed = float(rng.uniform(3000, 9000))
        feed = np.round(rng.uniform(300e3, 800e3, 4), 0)              # measured pressures: each point new
        predictor.bearing(speed, feed, (0.0, 100.0))
        predictor.modes(speed, feed, 4)
        film_work.release_film_work(model)                            # as model_node does after each point
        if (i + 1) % max(a.points // 10, 1) == 0:
            samples.append({'points': i + 1, 'rss_mb': rss_mb(), 'seconds': time.perf_counter() - t0})
            if not a.json:
                print(f'{i + 1:5d} points: RSS {samples[-1]["rss_mb"]:.1f} MB ({samples[-1]["seconds"]:.0f} s)',
                      flush=True)
    half = [s['rss_mb'] for s in samples[len(samples) // 2:]]
    out = {'grid': a.grid, 'points': a.points, 'samples': samples, 'peak_rss_mb': resource.getrusage(
        resource.RUSAGE_SELF).ru_maxrss / 1024, 'second_half_growth_mb': max(half) - min(half),
        'caches': {'bearing': len(model._cache), 'reynolds': len(model._reynolds), 'rotors': len(predictor._rotors)}}
    if a.json:
        print(json.dumps(out, indent=2))
    else:
        print(f'second half: RSS within {out["second_half_growth_mb"]:.1f} MB; caches hold {out["caches"]}')


if __name__ == '__main__':
    sys.exit(main())
