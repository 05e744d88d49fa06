"""The onset detector on the twin's run-ups: strategies a, c and e past their
thresholds, 10 seeds x three ambient forcing levels (0.0005, 0.005, 0.05 N/sqrt(Hz)),
and run-ups that end below the threshold (no onset may be found), on a Dask
LocalCluster (the records and their verdicts are the same for any number of
workers: each case's seed is its own).

    python benchmarks/bench_onset.py [--seeds 10] [--workers 2] [--json]

Per case: hgb-twin's record of the ramp at 100 rpm/s (the truth: the threshold on
the twin's own modal model, ``threshold_speed_rpm``), then
:func:`hgb_identification.onset.instability_onset`.  Printed: per strategy and
forcing the hits (onset within 3 % of the threshold), misses (none found or
farther), the median and largest error, the kinds; then the false onsets of the
sub-threshold run-ups.
"""
import contextlib
import io
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import numpy as np  # noqa: E402
from dask_cases import parser, run_cases  # noqa: E402  (benchmarks/dask_cases.py)

#: strategy -> (ramp past the threshold, ramp ending below it), FROM:TO:RPM_PER_S
RAMPS = {'a': ('9000:11000:100', '7500:9700:100'),
         'c': ('14500:16500:100', '12800:15000:100'),
         'e': ('31500:33500:100', '30000:32300:100')}
FORCINGS = (0.0005, 0.005, 0.05)
TOLERANCE = 0.03


def case(strategy: str, ramp: str, forcing: float, seed: int) -> dict:
    """One twin record and its onset (runs on a worker)."""
    from hgb_identification.onset import instability_onset
    from hgb_model.twin.cli import main as twin_main
    with tempfile.TemporaryDirectory() as tmp:
        rec = Path(tmp) / 'r.npz'
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            rc = twin_main(['--ramp', ramp, '--strategy', strategy, '--forcing', str(forcing), '--seed', str(seed),
                            '--out', str(rec), '--json'])
        if rc != 0:
            return {'strategy': strategy, 'ramp': ramp, 'forcing': forcing, 'seed': seed, 'error': f'hgb-twin {rc}'}
        twin = json.loads(buf.getvalue())
        d = np.load(rec)
        t0 = time.perf_counter()
        # the twin's touchdown as the acquisition reports it (sensor_node's contact_samples)
        touch = [] if twin['contact_time_s'] is None else [twin['contact_time_s']]
        o = instability_onset(d['x'], d['y'], float(d['fs']), d['speed_rpm'], d['angle'], touchdown_times_s=touch)
        seconds = time.perf_counter() - t0
    return {'strategy': strategy, 'ramp': ramp, 'forcing': forcing, 'seed': seed,
            'threshold_rpm': twin['threshold_speed_rpm'], 'contact_time_s': twin['contact_time_s'],
            'max_orbit_m': twin['max_orbit_m'], 'seconds': seconds, **o.to_dict()}


def table(rows: list[dict]) -> list[str]:
    lines = [f'{"strategy":>8s} {"forcing":>8s} {"runs":>4s} {"hits":>4s} {"miss":>4s} {"median err":>10s} '
             f'{"max err":>8s} {"median sigma":>12s}  kinds']
    for s in RAMPS:
        for f in FORCINGS:
            sel = [r for r in rows if r['strategy'] == s and r['forcing'] == f and r['ramp'] == RAMPS[s][0]]
            if not sel:
                continue
            err = [r['onset_speed_rpm'] / r['threshold_rpm'] - 1 for r in sel if r.get('onset_speed_rpm')]
            hits = sum(abs(e) <= TOLERANCE for e in err)
            kinds = {}
            for r in sel:
                kinds[r.get('onset_kind', 'error')] = kinds.get(r.get('onset_kind', 'error'), 0) + 1
            sig = [r['onset_sigma_rpm'] for r in sel if r.get('onset_sigma_rpm')]
            lines.append(f'{s:>8s} {f:8g} {len(sel):4d} {hits:4d} {len(sel) - hits:4d} '
                         f'{np.median(err) if err else float("nan"):+10.2%} '
                         f'{max(err, key=abs) if err else float("nan"):+8.2%} '
                         f'{np.median(sig) if sig else float("nan"):10.0f} rpm  '
                         + ', '.join(f'{k} {n}' for k, n in sorted(kinds.items())))
    return lines


def main() -> int:
    a = parser(__doc__, 10).parse_args()
    t0 = time.perf_counter()
    # the modal points first, once per ramp (kept in the twin's store for the workers)
    for s, ramps in RAMPS.items():
        for ramp in ramps:
            case(s, ramp, 0.0, 0)
    cases = [(s, RAMPS[s][0], f, seed) for s in RAMPS for f in FORCINGS for seed in range(1, a.seeds + 1)]
    cases += [(s, RAMPS[s][1], f, seed) for s in RAMPS for f in FORCINGS for seed in (1, 2)]
    rows = run_cases(case, cases, a.workers, not a.json)
    supra = [r for r in rows if r['ramp'] == RAMPS[r['strategy']][0]]
    sub = [r for r in rows if r['ramp'] == RAMPS[r['strategy']][1]]
    hits = sum(1 for r in supra if r.get('onset_speed_rpm') and abs(r['onset_speed_rpm'] / r['threshold_rpm'] - 1)
               <= TOLERANCE)
    false = [r for r in sub if r.get('onset_speed_rpm')]
    z = [abs(r['onset_speed_rpm'] - r['threshold_rpm']) / r['onset_sigma_rpm'] for r in supra
         if r.get('onset_speed_rpm') and r.get('onset_sigma_rpm')]
    summary = {'runs_past_threshold': len(supra), 'hits': hits, 'hit_rate': hits / max(len(supra), 1),
               'within_1_sigma': float(np.mean(np.array(z) <= 1)) if z else None,
               'within_2_sigma': float(np.mean(np.array(z) <= 2)) if z else None,
               'runs_below_threshold': len(sub), 'false_onsets': len(false),
               'detector_seconds_median': float(np.median([r['seconds'] for r in rows if 'seconds' in r])),
               'wall_seconds': time.perf_counter() - t0, 'workers': a.workers}
    if a.json:
        print(json.dumps({'summary': summary, 'cases': rows}, indent=2))
        return 0
    print(f'onset within {TOLERANCE:.0%} of the twin\'s threshold, run-ups at 100 rpm/s:')
    print('\n'.join(table(rows)))
    print(f'past the threshold: {hits}/{len(supra)} hits ({summary["hit_rate"]:.1%})')
    if z:
        print(f'error within 1 sigma in {summary["within_1_sigma"]:.0%} of the hits, within 2 sigma in '
              f'{summary["within_2_sigma"]:.0%}')
    print(f'ending below the threshold: {len(false)} false onsets of {len(sub)} '
          + ('(' + '; '.join(f'{r["strategy"]} {r["forcing"]:g} seed {r["seed"]}: {r["onset_speed_rpm"]:.0f} rpm'
                             for r in false) + ')' if false else ''))
    print(f'detector {summary["detector_seconds_median"]:.2f} s per record (median); '
          f'{summary["wall_seconds"]:.0f} s wall on {a.workers} workers')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
