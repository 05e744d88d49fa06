"""Identification speed and accuracy: hgb_identification against pyOMA2's SSI-cov on
the same 30 s, 2-channel, 10 kHz records, in one run.

Ground truth: the gyroscopic 2-DOF rotor of the identification tests (modes at
100 Hz backward and 120 Hz forward, damping factor 0.03), white-noise excited,
10% sensor noise, no harmonics (pyOMA2 has no order tracking).  Both decimate to
1 kHz and run covariance-driven SSI with a comparable set-up (hgb: its defaults,
orders <= 30; pyOMA2: 60 block rows, orders <= 40),
with uncertainties; pyOMA2 is given the true frequencies for its pole selection
(``mpe(sel_freq=...)``) and the record already decimated (its decimation is not
timed), hgb selects its poles itself and its time includes the preprocessing.  pyOMA2 needs Python >= 3.12
and runs in its own venv (benchmarks/.venv-pyoma2, made on first use from a
python3.12 on PATH or in pyenv), never in the project's.

    python benchmarks/bench_identification_pyoma2.py [--seeds 5] [--json]
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / 'src' / 'hgb_identification' / 'test'))
from groundtruth import record, system  # noqa: E402

from hgb_identification.identify import identify  # noqa: E402

VENV = HERE / '.venv-pyoma2'
FS, SECONDS, ORDMAX = 10000.0, 30.0, 30
REPEATS = 5                               # each record is identified 5 times: the median time
BR_PYOMA, ORDMAX_PYOMA = 60, 40          # pyOMA2 needs ordmax <= channels x (br - 1)

PYOMA_SCRIPT = r'''
import io, contextlib, json, logging, sys, time, warnings
warnings.filterwarnings('ignore')
logging.disable(logging.CRITICAL)
import numpy as np
from pyoma2.algorithms import SSI
from pyoma2.setup import SingleSetup
spec = json.loads(sys.argv[1])
out = []
for path in spec['files']:
    d = np.load(path)
    data = np.column_stack([d['x'], d['y']])
    times = []
    for rep in range(spec['repeats']):
        t = time.perf_counter()
        err = ''
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            setup = SingleSetup(data, fs=spec['fs'])
            ssi = SSI(name='SSIcov', method='cov', br=spec['br'], ordmax=spec['ordmax'], calc_unc=True)
            setup.add_algorithms(ssi)
            setup.run_by_name('SSIcov')
            try:
                setup.mpe('SSIcov', sel_freq=spec['sel_freq'], order_in='find_min')
            except Exception as exc:
                err = f'{type(exc).__name__}: {exc}'
        times.append(time.perf_counter() - t)
    seconds = float(np.median(times))
    r = ssi.result
    fn, xi = np.asarray(r.Fn, float).ravel().tolist(), np.asarray(r.Xi, float).ravel().tolist()
    selected = bool(fn)
    if not fn:
        # mpe found no stable pole near the true frequencies: take the nearest poles of the
        # highest order, to still measure accuracy
        F, X = np.asarray(r.Fn_poles, float), np.asarray(r.Xi_poles, float)
        row = np.nonzero(np.isfinite(F).any(axis=1))[0][-1]
        for f in spec['sel_freq']:
            k = int(np.nanargmin(np.abs(F[row] - f)))
            fn.append(float(F[row, k]))
            xi.append(float(X[row, k]))
    out.append({'seconds': seconds, 'fn': fn, 'xi': xi, 'selected_by_mpe': selected, 'error': err})
print(json.dumps(out))
'''


def python312() -> str:
    cands = sorted(Path.home().glob('.pyenv/versions/3.1[2-9]*/bin/python3')) + \
        [Path(p) for p in (shutil.which('python3.12'), shutil.which('python3.13')) if p]
    for p in cands:
        # a pyenv shim exists even where that version is not selected: run it to be sure
        if subprocess.run([str(p), '-c', 'import sys; assert sys.version_info >= (3, 12)'],
                          capture_output=True).returncode == 0:
            return str(p)
    raise SystemExit('pyOMA2 needs Python >= 3.12: none found (python3.12 on PATH or in pyenv)')


def ensure_pyoma() -> Path:
    py = VENV / 'bin' / 'python'
    if not py.exists():
        print('making the pyOMA2 venv (benchmarks/.venv-pyoma2) ...', file=sys.stderr, flush=True)
        subprocess.run([python312(), '-m', 'venv', str(VENV)], check=True)
        subprocess.run([str(py), '-m', 'pip', 'install', '--quiet', 'pyoma-2'], check=True)
    return py


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seeds', type=int, default=5)
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    A, B = system(100.0, 120.0, 0.03)
    tmp = Path(tempfile.mkdtemp())
    files, truths, ours = [], None, {'hgb': [], 'hgb_60_rows': []}
    for seed in range(a.seeds):
        x, y, truth = record(A, B, FS, SECONDS, 100 + seed, harmonic_rpm=None)
        truths = truth
        # pyOMA2 gets the record already detrended and decimated to 1 kHz with the same
        # polyphase filter hgb uses (its own decimation is left out of its time)
        from hgb_identification.preprocess import decimate, detrend
        Xd, fsd, _ = decimate(np.column_stack([detrend(x), detrend(y)]), FS, 400.0)
        f = tmp / f'r{seed}.npz'
        np.savez(f, x=Xd[:, 0], y=Xd[:, 1])
        files.append(str(f))
        for name, kw in (('hgb', dict(max_order=ORDMAX)),
                         ('hgb_60_rows', dict(max_order=ORDMAX_PYOMA, block_rows=BR_PYOMA))):
            times = []
            for rep in range(REPEATS):
                t = time.perf_counter()
                res = identify(x, y, FS, method='ssi', **kw)
                times.append(time.perf_counter() - t)
            ours[name].append({'seconds': float(np.median(times)), 'fn': [m.frequency_hz for m in res.modes],
                               'xi': [m.damping_factor for m in res.modes]})
    py = ensure_pyoma()
    spec = {'files': files, 'fs': FS / 10, 'repeats': REPEATS, 'br': BR_PYOMA, 'ordmax': ORDMAX_PYOMA, 'sel_freq': [t[0] for t in truths]}
    proc = subprocess.run([str(py), '-c', PYOMA_SCRIPT, json.dumps(spec)], capture_output=True, text=True)
    if proc.returncode != 0:
        print(proc.stderr[-3000:], file=sys.stderr)
        raise SystemExit('pyOMA2 run failed')
    theirs = json.loads(proc.stdout.strip().splitlines()[-1])

    def errors(runs):
        ef, ez, missed = [], [], 0
        for r in runs:
            for f, z, _ in truths:
                if not r['fn']:
                    missed += 1
                    continue
                k = int(np.argmin(np.abs(np.array(r['fn']) - f)))
                if abs(r['fn'][k] / f - 1) > 0.05:             # nothing within 5%: the mode is missed
                    missed += 1
                    continue
                ef.append(abs(r['fn'][k] / f - 1))
                ez.append(abs(r['xi'][k] / z - 1))
        def stat(fn, v):
            return float(fn(v)) if v else float('nan')
        return {'mean_abs_frequency_error': stat(np.mean, ef), 'max_abs_frequency_error': stat(np.max, ef),
                'mean_abs_damping_error': stat(np.mean, ez), 'max_abs_damping_error': stat(np.max, ez),
                'missed_modes': missed, 'median_seconds': float(np.median([r['seconds'] for r in runs])),
                'selected_automatically': int(sum(r.get('selected_by_mpe', True) for r in runs))}
    result = {'record': f'{SECONDS:.0f} s, 2 channels, {FS:.0f} Hz', 'seeds': a.seeds,
              'truth': [{'frequency_hz': f, 'damping_factor': z, 'whirl': w} for f, z, w in truths],
              'hgb': errors(ours['hgb']), 'hgb_60_rows': errors(ours['hgb_60_rows']), 'pyoma2': errors(theirs)}
    result['time_ratio_hgb_over_pyoma2'] = result['hgb']['median_seconds'] / result['pyoma2']['median_seconds']
    result['time_ratio_hgb_60_rows_over_pyoma2'] = (result['hgb_60_rows']['median_seconds'] /
                                                   result['pyoma2']['median_seconds'])
    if a.json:
        print(json.dumps(result, indent=2))
        return
    print(f'SSI-cov on {result["record"]}, {a.seeds} seeds, truth 100 Hz backward / 120 Hz forward, zeta 0.03')
    print(f'{"":10s}{"time (s)":>10s}{"mean |df|/f":>13s}{"max":>9s}{"mean |dz|/z":>13s}{"max":>8s}{"missed":>8s}')
    for name in ('hgb', 'hgb_60_rows', 'pyoma2'):
        r = result[name]
        print(f'{name:10s}{r["median_seconds"]:10.3f}{r["mean_abs_frequency_error"]:13.5f}'
              f'{r["max_abs_frequency_error"]:9.5f}{r["mean_abs_damping_error"]:13.4f}'
              f'{r["max_abs_damping_error"]:8.4f}{r["missed_modes"]:8d}')
    print(f'time ratio hgb / pyOMA2: {result["time_ratio_hgb_over_pyoma2"]:.3f} (target <= 0.5); with pyOMA2\'s '
          f'{BR_PYOMA} block rows and orders <= {ORDMAX_PYOMA}: {result["time_ratio_hgb_60_rows_over_pyoma2"]:.3f}')
    print(f'pyOMA2 was given the true frequencies to select its poles and the decimated record; its mpe '
          f'selected poles in {result["pyoma2"]["selected_automatically"]} of {a.seeds} runs (else: the nearest '
          'poles of its highest order)')


if __name__ == '__main__':
    main()
