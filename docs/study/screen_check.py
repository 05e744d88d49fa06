"""What the conclusions study's shortcuts lose (docs/fidelity.md), on Dask.

    python docs/study/screen_check.py [RESULTS.parquet] [--every K] [--grid 48x16] [--json]

* The refit's screen: every K-th screened point of the study's results (default
  docs/study/conclusions.parquet, K = 10) refitted without the screen; how many turn
  out consistent with Tables 3-4 (the screen's misses), and the chi-square each reached.
* The study's grid: every point within twice the consistent limit, its refitted
  values kept, its chi-square again on the finer ``--grid``; how many change side."""
import argparse
import json
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _chi_square_on(study, row, grid: str) -> float:
    """A row's chi-square on another grid, its refitted values kept."""
    from hgb_model.film import Bearing, parse_grid
    from hgb_model.studies import base_inputs, chi_square, predict, read_points, row_files
    b, r = row_files(study, row)
    points = read_points()
    source = base_inputs(None, None)[2]
    pred = predict(points, {}, Bearing.from_dict(b), r, source, parse_grid(grid), None, 'vertical',
                   measured_mode=row.get('measured_mode', 'nearest'))
    return chi_square(points, [q[0] for q in pred], [q[1] for q in pred])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('results', nargs='?', default=str(HERE / 'conclusions.parquet'))
    ap.add_argument('--every', type=int, default=10, metavar='K')
    ap.add_argument('--workers', type=int, default=2)
    ap.add_argument('--grid', default='48x16', metavar='NTHETAxNZ')
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    from distributed import Client, LocalCluster
    from hgb_model.studies import ONE_THREAD, evaluate, limit, load_study, read_points, read_results
    study = load_study(HERE / 'conclusions.yaml')
    rows = read_results(a.results)
    screened = [r for r in rows if r['status'] == 'ok' and r['screened'] is True][::a.every]
    t0 = time.perf_counter()
    with LocalCluster(n_workers=a.workers, threads_per_worker=1, env=dict(ONE_THREAD), dashboard_address=None) as c, \
            Client(c) as client:
        shared = client.scatter(study, broadcast=True)
        full = client.gather([client.submit(evaluate, shared, r['point'], False) for r in screened])
        lim = limit(read_points(), len(study.refit))
        near = [r for r in rows if r['status'] == 'ok' and r['chi_square'] <= 2 * lim]
        fine = client.gather([client.submit(_chi_square_on, study, r, a.grid) for r in near])
    out = {'screened': sum(r['screened'] is True for r in rows), 'checked': len(full),
           'consistent_after_full_refit': [f['point'] for f in full if f['consistent'] is True],
           'rows': [{'point': r['point'], 'measured_mode': r['measured_mode'], 'chi_square_screened': r['chi_square'],
                     'chi_square_full': f['chi_square'], 'status': f['status']} for r, f in zip(screened, full)],
           'grid': a.grid, 'near': len(near), 'limit': lim,
           'changed_side': [{'point': r['point'], 'chi_square': r['chi_square'], 'chi_square_fine': f}
                            for r, f in zip(near, fine) if (r['chi_square'] <= lim) != (f <= lim)],
           'chi_square_ratio': [f / r['chi_square'] for r, f in zip(near, fine)],
           'seconds': time.perf_counter() - t0}
    if a.json:
        print(json.dumps(out, indent=1, default=float))
    else:
        print(f'{out["checked"]} of {out["screened"]} screened points refitted to the end in {out["seconds"]:.0f} s: '
              f'{len(out["consistent_after_full_refit"])} consistent ({out["consistent_after_full_refit"]})')
        ratio = out['chi_square_ratio']
        print(f'{out["near"]} points within twice the limit ({out["limit"]:.1f}), chi-square on {a.grid}: '
              f'{len(out["changed_side"])} change side; ratio to the study\'s {min(ratio):.2f}-{max(ratio):.2f} '
              f'(median {sorted(ratio)[len(ratio) // 2]:.2f})')
        for c in out['changed_side']:
            print(f'  point {c["point"]}: {c["chi_square"]:.1f} -> {c["chi_square_fine"]:.1f}')
        for r in out['rows']:
            print(f'  point {r["point"]:4d} {r["measured_mode"]:8s} chi^2 {r["chi_square_screened"]:10.1f} -> '
                  f'{r["chi_square_full"]:10.1f}  {r["status"]}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
