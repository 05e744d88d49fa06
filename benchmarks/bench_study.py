"""A 16-point study (4 pocket volumes x 4 throttle areas, strategies b and d, 48x16)
on a LocalCluster of 1 and of 2 workers: wall times, their ratio, and Dask's
overhead per point against an evaluation's own time.  The rows of the two runs are
checked equal (to 1e-9) as well.

    python benchmarks/bench_study.py [--grid 48x16] [--json]

Overhead per point: (wall time x workers - the points' own seconds) / points, the
cluster's start included, and without it (the start timed apart).
"""
import argparse
import json
import logging
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import numpy as np  # noqa: E402

from hgb_model.studies import load_study, read_results, run_study  # noqa: E402

STUDY = '''grid: {grid}
parameters:
  orifices.pocket_volume: {{values: [1.0e-9, 2.0e-9, 3.0e-9, 5.0e-9]}}
  orifices.throttle_area: {{values: [5.0e-8, 5.7e-8, 6.2e-8, 7.0e-8]}}
strategies: [b, d]
speeds: 2000:40000:250
'''


def cluster_start(workers: int) -> float:
    from distributed import Client, LocalCluster
    t = time.perf_counter()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)
    client = Client(cluster)
    client.run(lambda: 0)
    seconds = time.perf_counter() - t
    client.close()
    cluster.close()
    return seconds


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--grid', default='48x16')
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / 'study.yaml'
        f.write_text(STUDY.format(grid=a.grid))
        study = load_study(f)
        rows = {}
        for workers in (1, 2):
            start = cluster_start(workers)
            t = time.perf_counter()
            s = run_study(study, Path(tmp) / f'w{workers}', workers=workers)
            wall = time.perf_counter() - t
            rows[workers] = read_results(s['results'])
            own = sum(r['seconds'] for r in rows[workers])
            per_point = own / len(rows[workers])
            overhead = (wall * workers - own) / len(rows[workers])
            overhead_run = ((wall - start) * workers - own) / len(rows[workers])
            out[workers] = {'wall_s': wall, 'points': s['points'], 'evaluation_s': per_point,
                            'cluster_start_s': start, 'overhead_per_point_s': overhead,
                            'overhead_fraction': overhead / per_point,
                            'overhead_fraction_without_start': overhead_run / per_point}
            if not a.json:
                print(f'{workers} worker(s): {wall:.1f} s for {s["points"]} points, an evaluation {per_point:.2f} s; '
                      f'Dask overhead per point {overhead:.3f} s ({overhead / per_point:.1%} of an evaluation; '
                      f'{overhead_run / per_point:.1%} without the cluster\'s {start:.1f} s start)', flush=True)
    same = all(a_[k] == b_[k] or (isinstance(a_[k], float) and np.isclose(a_[k], b_[k], rtol=1e-9, atol=0))
               or (isinstance(a_[k], float) and np.isnan(a_[k]) and np.isnan(b_[k]))
               for a_, b_ in zip(rows[1], rows[2]) for k in a_ if k != 'seconds')
    out['ratio_2_to_1'] = out[2]['wall_s'] / out[1]['wall_s']
    out['rows_equal'] = bool(same)
    if a.json:
        print(json.dumps(out, indent=2))
    else:
        print(f'time ratio 2 workers / 1 worker: {out["ratio_2_to_1"]:.2f} (target <= 0.6); rows equal: {same}')
    return 0 if same else 1


if __name__ == '__main__':
    sys.exit(main())
