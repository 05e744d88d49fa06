"""Identification speed and accuracy: hgb-identify against pyOMA2's SSI-cov on the
same records, on the recipe a user of each would choose, in one run.

The records: the digital twin's 30 s, 2-channel, 10 kHz ambient record at 6000 rpm,
strategy b (``hgb-twin --speed 6000 --strategy b --duration 30 --seed K``; 1x and 2x
harmonics, encoder angle, probe noise), one per seed.  The truth: the twin's own
modes that the record shows (visibility > 1: 118.0 Hz backward and 126.3 Hz forward).

- hgb: ``hgb-identify FILE --speed 6000 --json`` in process, its ``seconds`` field
  (the identification from the loaded record: detrend, decimation, order tracking,
  SSI-cov, stabilisation and clustering, jackknife uncertainties).
- pyOMA2 1.4 (its own venv, benchmarks/.venv-pyoma2, Python >= 3.12 from pyenv or
  PATH, made on first use): ``SingleSetup(data, fs).decimate_data(q=10)`` (10 kHz to
  1 kHz), ``SSI(method="cov", br=60, ordmax=40, step=2)``, no uncertainty bounds,
  timed in its process from ``SingleSetup`` to ``run_all()``.  Its poles are then
  picked (untimed) by ``mpe(sel_freq=truth, order_in='find_min')``: it is given the
  true frequencies, hgb finds its modes itself.

Both take the median of ``--runs`` runs per record, interleaved (hgb, pyOMA2, hgb,
...), pyOMA2 in a worker process started once.

    python benchmarks/bench_identification_pyoma2.py [--seeds 3] [--runs 5] [--json]
"""
import argparse
import contextlib
import io
import json
import os
import subprocess
import tempfile
from pathlib import Path

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import numpy as np  # noqa: E402
from commands import executable, timed  # noqa: E402  (benchmarks/commands.py)
from peers import peer_venv, python312  # noqa: E402  (benchmarks/peers.py)

from hgb_identification.cli import main as identify_main  # noqa: E402
from hgb_model.twin.cli import main as twin_main  # noqa: E402

HERE = Path(__file__).resolve().parent
VENV = HERE / '.venv-pyoma2'
SPEED_RPM, SECONDS = 6000.0, 30.0

PYOMA_WORKER = r'''
import io, contextlib, json, logging, sys, time, warnings
warnings.filterwarnings('ignore')
logging.disable(logging.CRITICAL)
import numpy as np
from pyoma2.algorithms import SSI
from pyoma2.setup import SingleSetup
for line in sys.stdin:
    job = json.loads(line)
    d = np.load(job['file'])
    data = np.column_stack([d['x'], d['y']])
    fs = float(d['fs'])
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        t = time.perf_counter()
        setup = SingleSetup(data, fs=fs)
        setup.decimate_data(q=10)
        ssi = SSI(name='SSIcov', method='cov', br=60, ordmax=40, step=2, calc_unc=False)
        setup.add_algorithms(ssi)
        setup.run_all()
        seconds = time.perf_counter() - t
        err = ''
        try:
            setup.mpe('SSIcov', sel_freq=job['sel_freq'], order_in='find_min')
        except Exception as exc:
            err = f'{type(exc).__name__}: {exc}'
    r = ssi.result
    fn = np.asarray(r.Fn, float).ravel().tolist() if r.Fn is not None else []
    xi = np.asarray(r.Xi, float).ravel().tolist() if r.Xi is not None else []
    picked = bool(fn)
    if not fn:
        # mpe found no stable pole near the true frequencies: the nearest poles of the
        # highest order, to still measure accuracy
        F, X = np.asarray(r.Fn_poles, float).T, np.asarray(r.Xi_poles, float).T    # rows: model orders
        row = np.nonzero(np.isfinite(F).any(axis=1))[0][-1]
        for f in job['sel_freq']:
            k = int(np.nanargmin(np.abs(F[row] - f)))
            fn.append(float(F[row, k]))
            xi.append(float(X[row, k]))
    print(json.dumps({'seconds': seconds, 'fn': fn, 'xi': xi, 'error': err, 'picked_by_mpe': picked}), flush=True)
'''


def ensure_pyoma() -> Path:
    return peer_venv(VENV, ['pyoma-2'], python312())


def run_json(main, argv) -> dict:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
        code = main(argv)
    if code != 0:
        raise SystemExit(f'{argv[0]}: exit {code}')
    return json.loads(buf.getvalue())


def errors(runs, truth):
    """Per mode of the truth: the nearest identified frequency's and damping factor's
    relative errors (a mode with nothing within 5 % is missed)."""
    out = []
    for f, z in truth:
        ef, ez, missed = [], [], 0
        for r in runs:
            fn = np.asarray(r['fn'], float)
            k = int(np.argmin(np.abs(fn - f))) if fn.size else None
            if k is None or abs(fn[k] / f - 1) > 0.05:
                missed += 1
                continue
            ef.append(abs(fn[k] / f - 1))
            ez.append(abs(r['xi'][k] / z - 1))
        out.append({'frequency_hz': f, 'damping_factor': z, 'missed': missed,
                    'max_abs_frequency_error': max(ef) if ef else None,
                    'max_abs_damping_error': max(ez) if ez else None})
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seeds', type=int, default=3, help='records (default 3)')
    ap.add_argument('--runs', type=int, default=5, help='interleaved runs per record (default 5)')
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp())
    py = ensure_pyoma()
    worker = subprocess.Popen([str(py), '-c', PYOMA_WORKER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                              text=True)
    ours, theirs, truth = [], [], None
    try:
        for seed in range(1, a.seeds + 1):
            rec = tmp / f'r{seed}.npz'
            tw = run_json(twin_main, ['--speed', str(SPEED_RPM), '--strategy', 'b', '--duration', str(SECONDS),
                                      '--seed', str(seed), '--out', str(rec), '--json'])
            truth = [(m['frequency_hz'], m['damping_factor']) for m in tw['modes'] if (m['visibility'] or 0) > 1]
            t_ours, t_theirs = [], []
            for _ in range(a.runs):
                r = run_json(identify_main, [str(rec), '--speed', str(SPEED_RPM), '--json'])
                t_ours.append(r['seconds'])
                worker.stdin.write(json.dumps({'file': str(rec), 'sel_freq': [f for f, _ in truth]}) + '\n')
                worker.stdin.flush()
                p = json.loads(worker.stdout.readline())
                t_theirs.append(p['seconds'])
            ours.append({'seconds': float(np.median(t_ours)), 'fn': [m['frequency_hz'] for m in r['modes']],
                         'xi': [m['damping_factor'] for m in r['modes']],
                         'has_uncertainties': all(np.isfinite(float(m['frequency_std_hz'] or 'nan')) and
                                                      np.isfinite(float(m['damping_std'] or 'nan'))
                                                      for m in r['modes'])})
            theirs.append({'seconds': float(np.median(t_theirs)), 'fn': p['fn'], 'xi': p['xi'], 'error': p['error'],
                           'picked_by_mpe': p['picked_by_mpe']})
        # hgb-identify as a user runs it on the last record: a new process each run
        user = timed([executable('hgb-identify'), str(rec), '--speed', str(SPEED_RPM), '--json'], a.runs)
    finally:
        worker.stdin.close()
        worker.wait(timeout=30)
    t_h = float(np.median([r['seconds'] for r in ours]))
    t_p = float(np.median([r['seconds'] for r in theirs]))
    result = {'record': f'hgb-twin, {SECONDS:.0f} s, 2 channels, 10 kHz, {SPEED_RPM:.0f} rpm, strategy b',
              'seeds': a.seeds, 'runs': a.runs, 'truth': [{'frequency_hz': f, 'damping_factor': z} for f, z in truth],
              'hgb': {'median_seconds': t_h, 'modes': errors(ours, truth),
                      'uncertainties_reported': all(r['has_uncertainties'] for r in ours)},
              'pyoma2': {'median_seconds': t_p, 'modes': errors(theirs, truth),
                         'mpe_errors': [r['error'] for r in theirs if r['error']],
                         'picked_by_mpe': sum(r['picked_by_mpe'] for r in theirs)},
              'time_ratio_hgb_over_pyoma2': t_h / t_p,
              'hgb_identify_as_a_user': {k: user[k] for k in ('own_s', 'wall_s', 'own_all', 'wall_all')}}
    if a.json:
        print(json.dumps(result, indent=2))
        return
    print(f'{result["record"]}: {a.seeds} records x {a.runs} interleaved runs (medians)')
    for name in ('hgb', 'pyoma2'):
        r = result[name]
        errs = ', '.join(f'{m["frequency_hz"]:.1f} Hz: df/f {m["max_abs_frequency_error"]:.4f} dz/z '
                         f'{m["max_abs_damping_error"]:.3f}' if m['max_abs_frequency_error'] is not None
                         else f'{m["frequency_hz"]:.1f} Hz: missed' for m in r['modes'])
        print(f'  {name:7s} {r["median_seconds"]:.4f} s   max errors {errs}')
    print(f'time ratio hgb / pyOMA2: {result["time_ratio_hgb_over_pyoma2"]:.3f} (target <= 0.5); hgb reports '
          f'uncertainties: {result["hgb"]["uncertainties_reported"]}; pyOMA2 is given the true frequencies '
          f'to pick its poles (its mpe picked them in {result["pyoma2"]["picked_by_mpe"]} of {a.seeds} records; '
          'else the nearest poles of its highest order)')
    u = result['hgb_identify_as_a_user']
    print(f'hgb-identify REC --speed {SPEED_RPM:.0f} --json as a user (median of {a.runs}): {u["own_s"]:.3f} s own, '
          f'{u["wall_s"]:.2f} s wall (in process: {t_h:.3f} s)')


if __name__ == '__main__':
    main()
