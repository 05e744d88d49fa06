"""Influence-coefficient balancing on the twin with random unbalances: hgb-balance's
correction fitted in a further twin run, and the 1X at the operating speed before and
after, on a Dask LocalCluster (each case's seed is its own: the same table for any
number of workers).

    python benchmarks/bench_balance.py [--seeds 20] [--workers 2] [--json]

Two kinds of case, each seed a random unbalance (amount uniform, angle uniform):

- **one plane**, the rig's rotor (strategy b): 1-4 g mm at the disc; a 3 g mm trial at a
  random angle; reference and trial runs are 10 s dwells at the operating speed
  (9000 rpm) and ``hgb-balance REF TRIAL --trial M@A,1 --speed 9000``;
- **two planes**, ``docs/runup/two_disc_rotor.yaml`` (the rig's rotor with a 1 kg disc
  at node 18, strategy b): 1-2.5 g mm at each disc; 2 g mm trials; run-ups
  5000-9300 rpm at 50 rpm/s ($BENCH_BALANCE_RAMP) and ``hgb-balance REF T1 T2 --trial ... --speeds 5500:9200``
  (the probes are at one disc: two planes need the band, where the two discs' influences
  differ in shape).

The verdict of each case: the 1X orbit (both probes' vector norm) of a 10 s dwell at
9000 rpm with the correction fitted against one without, the reduction ``1 - after /
before`` (target at least 0.9).  Printed: per kind the rate of cases that reach it with
its 95 % Wilson interval, the median and smallest reduction, the correction's error
relative to the unbalance (median, largest) and any twin run that touched down.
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

ROOT = Path(__file__).resolve().parents[1]
TWO_DISC = ROOT / 'docs' / 'runup' / 'two_disc_rotor.yaml'
OPERATING_RPM = 9000.0
SECOND_PLANE_NODE = 18
TARGET = 0.9
RAMP = os.environ.get('BENCH_BALANCE_RAMP', '5000:9300:50')
KINDS = {1: {'amount': (1.0, 4.0), 'trial': 3.0}, 2: {'amount': (1.0, 2.5), 'trial': 2.0}}


def _quiet(main, argv) -> tuple[int, str]:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
        rc = main(argv)
    return rc, buf.getvalue()


def twin_run(folder: Path, name: str, U: np.ndarray, seed: int, planes: int, dwell: bool) -> tuple[str, int]:
    """A twin record with the unbalance U (complex g mm per plane); its path and contact samples."""
    from hgb_model.twin.cli import main as twin_main
    out = folder / f'{name}.npz'
    argv = ['--strategy', 'b', '--unbalance', f'{abs(U[0]):.9f}', '--unbalance-angle',
            f'{np.degrees(np.angle(U[0])):.9f}', '--seed', str(seed), '--out', str(out), '--json']
    argv += ['--speed', str(OPERATING_RPM), '--duration', '10'] if dwell else ['--ramp', RAMP]
    if planes == 2:
        argv += ['--rotor', str(TWO_DISC), '--unbalance-at',
                 f'{abs(U[1]):.9f}@{np.degrees(np.angle(U[1])):.9f},{SECOND_PLANE_NODE}']
    rc, text = _quiet(twin_main, argv)
    if rc != 0:
        raise RuntimeError(f'hgb-twin {name}: exit {rc}')
    return str(out), json.loads(text)['contact_samples']


def case(planes: int, seed: int) -> dict:
    """One balancing (runs on a worker)."""
    from hgb_bringup.balance import main as balance_main
    from hgb_bringup.runup import track_file
    from hgb_identification import balance as bal
    k = KINDS[planes]
    rng = np.random.default_rng([planes, seed])
    U = rng.uniform(*k['amount'], planes) * np.exp(1j * np.radians(rng.uniform(0, 360, planes)))
    T = k['trial'] * np.exp(1j * np.radians(rng.uniform(0, 360, planes)))
    dwell = planes == 1
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        ref, c0 = twin_run(d, 'ref', U, 10 * seed + 1, planes, dwell)
        trials, argv, contacts = [], [], [c0]
        for p in range(planes):
            Ut = U.copy()
            Ut[p] += T[p]
            path, c = twin_run(d, f'trial{p + 1}', Ut, 10 * seed + 2 + p, planes, dwell)
            trials.append(path)
            contacts.append(c)
            argv += ['--trial', f'{abs(T[p]):.9f}@{np.degrees(np.angle(T[p])):.9f},{p + 1}']
        band = ['--speed', str(OPERATING_RPM)] if dwell else ['--speeds', '5500:9200']
        rc, text = _quiet(balance_main, [ref, *trials, *argv, *band, '--json'])
        if rc != 0:
            return {'planes': planes, 'seed': seed, 'error': f'hgb-balance exit {rc}'}
        o = json.loads(text)
        W = np.array([c['mass'] * np.exp(1j * np.radians(c['angle_deg'])) for c in o['correction']])
        before, c1 = twin_run(d, 'before', U, 10 * seed + 6, planes, True)
        after, c2 = twin_run(d, 'after', U + W, 10 * seed + 7, planes, True)
        v0, v1 = (bal.vectors_at(track_file(f), np.array([OPERATING_RPM]))[0] for f in (before, after))
    return {'planes': planes, 'seed': seed, 'unbalance': [[float(abs(u)), float(np.degrees(np.angle(u)) % 360)]
                                                          for u in U],
            'correction': [[float(abs(w)), float(np.degrees(np.angle(w)) % 360)] for w in W],
            'correction_error': (np.abs(U + W) / np.abs(U)).tolist(), 'condition': o.get('condition_number'),
            'before_m': float(np.linalg.norm(v0)), 'after_m': float(np.linalg.norm(v1)),
            'reduction': float(1 - np.linalg.norm(v1) / np.linalg.norm(v0)), 'contact_samples': contacts + [c1, c2],
            'seconds': time.perf_counter() - t0}


def main() -> int:
    a = parser(__doc__, 20).parse_args()
    from hgb_model.studies import wilson
    t0 = time.perf_counter()
    for planes in KINDS:              # the modal points once, into the twin's store, before the workers read it
        case(planes, 0)
    cases = [(p, s) for p in KINDS for s in range(1, a.seeds + 1)]
    rows = run_cases(case, cases, a.workers, not a.json)
    summary = {}
    for planes in KINDS:
        sel = [r for r in rows if r['planes'] == planes and 'reduction' in r]
        red = np.array([r['reduction'] for r in sel])
        err = np.array([max(r['correction_error']) for r in sel])
        ok = int(np.sum(red >= TARGET))
        summary[f'{planes}_plane'] = {
            'cases': len(sel), 'failed': sum(1 for r in rows if r['planes'] == planes and 'error' in r),
            'reaching_target': ok, 'rate': ok / max(len(sel), 1), 'rate_95': list(wilson(ok, len(sel))),
            'reduction_median': float(np.median(red)), 'reduction_min': float(red.min()),
            'correction_error_median': float(np.median(err)), 'correction_error_max': float(err.max()),
            'touched_down': sum(1 for r in sel if any(r['contact_samples']))}
    summary['wall_seconds'] = time.perf_counter() - t0
    summary['workers'] = a.workers
    if a.json:
        print(json.dumps({'summary': summary, 'cases': rows}, indent=2))
        return 0
    print(f'balancing on the twin, random unbalances; the 1X at {OPERATING_RPM:.0f} rpm (10 s dwells) after the '
          f'correction against before:')
    print(f'{"planes":>6s} {"cases":>5s} {">= 90 %":>8s} {"rate (95 % Wilson)":>22s} {"median":>7s} {"min":>7s} '
          f'{"corr. err median":>16s} {"max":>6s} {"touchdowns":>10s}')
    for planes in KINDS:
        s = summary[f'{planes}_plane']
        lo, hi = s['rate_95']
        print(f'{planes:6d} {s["cases"]:5d} {s["reaching_target"]:8d} {s["rate"]:8.0%} ({lo:.2f}-{hi:.2f}){"":6s} '
              f'{s["reduction_median"]:7.1%} {s["reduction_min"]:7.1%} {s["correction_error_median"]:16.1%} '
              f'{s["correction_error_max"]:6.1%} {s["touched_down"]:10d}')
    print(f'{summary["wall_seconds"]:.0f} s wall on {a.workers} workers')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
