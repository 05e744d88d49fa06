"""Modes found against a truth this project did not make: hgb-identify, pyOMA2's SSI-cov
and koma's covssi on ten records made with ROSS, in one run.

The records (``benchmarks/ross_cases.py``, in ROSS's venv): ROSS's example rotors on
softer, damped, anisotropic, cross-coupled bearings, white forces at three nodes,
x and y at one disc, 60 s at 10 kHz, SNR 40 dB; the truth is ROSS's modal analysis,
and a mode is *visible* where its own PSD stands 10 dB over the noise's.  Made once
per version of ``ross_cases.py`` (kept under ``benchmarks/.cache/ross/<hash>``).

The recipes, each as its user would run it on the case's band (LO-HI Hz) after
decimation to about 2.5 HI:
- hgb: :func:`hgb_identification.identify.identify` (``--speed 0``: no rotor
  harmonics in these records), its defaults; timed in process.
- pyOMA2 (benchmarks/.venv-pyoma2): ``SingleSetup.decimate_data(q)``, ``SSI(method='cov',
  br=BR, ordmax=80, step=2)``, then its automatic clustering ``Clustering(quick='hdbscan',
  freqlim=band)``; timed from SingleSetup to the clustering's end.
- koma (benchmarks/.venv-koma): scipy's decimation, ``covssi(data, fs, i=BR,
  orders=2..80)``, ``find_stable_poles(s=2)`` (its defaults otherwise), ``PoleClusterer(min_samples=
  min_cluster_size=10)``, ``postprocess(prob_threshold=0.99)``, ``group_clusters``;
  timed likewise.
BR = the lags of one period of the band's low end at the decimated rate, at least 60.

Counted per tool: visible modes found (an identified mode within 2 % of the truth's
natural frequency, each truth mode once), spurious modes (within 2 % of no mode of
the band, visible or not), and on the modes all three found, |df|/f and |dzeta|/zeta.

    python benchmarks/bench_identification_ross.py [--cases 0,1,...] [--json]
"""
import argparse
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from peers import peer_venv, python312  # noqa: E402  (benchmarks/peers.py)

VENV_ROSS, VENV_PYOMA, VENV_KOMA = HERE / '.venv-ross', HERE / '.venv-pyoma2', HERE / '.venv-koma'
MATCH = 0.02
N_CASES = 10

PEER = r'''
import io, contextlib, json, logging, sys, time, warnings
warnings.filterwarnings('ignore')
logging.disable(logging.CRITICAL)
import numpy as np
TOOL = sys.argv[1]
for line in sys.stdin:
    job = json.loads(line)
    d = np.load(job['file'])
    data = np.column_stack([d['x'], d['y']]).astype(float)
    fs, (lo, hi), q, br = float(d['fs']), job['band'], job['q'], job['br']
    fn, xi, err = [], [], ''
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        t = time.perf_counter()
        try:
            if TOOL == 'pyoma2':
                from pyoma2.algorithms import SSI
                from pyoma2.algorithms.data.run_params import Clustering
                from pyoma2.setup import SingleSetup
                setup = SingleSetup(data, fs=fs)
                setup.decimate_data(q=q)
                ssi = SSI(name='SSIcov', method='cov', br=br, ordmax=80, step=2, calc_unc=False)
                setup.add_algorithms(ssi)
                setup.run_all()
                ssi.add_clustering(Clustering(name='auto', quick='hdbscan', freqlim=(lo, hi)))
                ssi.run_all_clustering()
                res = ssi.result.clustering_results['auto']
                fn, xi = np.asarray(res.Fn, float).ravel().tolist(), np.asarray(res.Xi, float).ravel().tolist()
            else:
                import koma.clustering, koma.oma
                from scipy.signal import decimate
                y = decimate(data, q, axis=0, ftype='fir') if q > 1 else data
                orders = np.arange(2, 82, 2)
                lambd, phi, order_fl = koma.oma.covssi(y, fs / q, br, orders, showinfo=False)
                ls, ps, os_, _ = koma.oma.find_stable_poles(lambd, phi, order_fl, 2)
                pc = koma.clustering.PoleClusterer(ls, ps, os_, min_samples=10, min_cluster_size=10)
                args = pc.postprocess(prob_threshold=0.99, normalize_and_maxreal=True)
                xi_a, om_a, *_ = koma.clustering.group_clusters(*args)
                fn = [float(np.mean(o)) / (2 * np.pi) for o in om_a]
                xi = [float(np.mean(x)) for x in xi_a]
                keep = [k for k, f in enumerate(fn) if lo <= f <= hi]
                fn, xi = [fn[k] for k in keep], [xi[k] for k in keep]
        except Exception as exc:
            err = f'{type(exc).__name__}: {exc}'
        seconds = time.perf_counter() - t
    print(json.dumps({'seconds': seconds, 'fn': fn, 'xi': xi, 'error': err}), flush=True)
'''


def records(cases: list[int]) -> Path:
    """The ROSS-made records, made where the current ross_cases.py has not made them."""
    script = HERE / 'ross_cases.py'
    key = hashlib.sha256(script.read_bytes()).hexdigest()[:16]
    folder = HERE / '.cache' / 'ross' / key
    missing = [k for k in cases if not (folder / f'case_{k}.npz').exists()]
    if missing:
        py = peer_venv(VENV_ROSS, ['ross-rotordynamics', 'plotly<6'])
        print(f'making {len(missing)} ROSS records in {folder} (about 20 s each) ...', file=sys.stderr, flush=True)
        subprocess.run([str(py), str(script), str(folder), '--cases', ','.join(map(str, missing))], check=True,
                       stdout=subprocess.DEVNULL)
    return folder


def recipe(d) -> dict:
    lo, hi = (float(v) for v in d['band'])
    fs = float(d['fs'])
    q = max(int(fs // (2.5 * hi)), 1)
    return {'band': [lo, hi], 'q': q, 'br': max(60, int(np.ceil(fs / q / lo)))}


def hgb(d) -> dict:
    from hgb_identification.identify import identify
    lo, hi = (float(v) for v in d['band'])
    t = time.perf_counter()
    res = identify(d['x'].astype(float), d['y'].astype(float), float(d['fs']), speed_rpm=0.0, band=(lo, hi))
    return {'seconds': time.perf_counter() - t, 'fn': [m.frequency_hz for m in res.modes],
            'xi': [m.damping_factor for m in res.modes], 'error': ''}


def score(d, out: dict) -> dict:
    """Visible truth modes found, spurious modes, and each match (truth index -> (f, zeta))."""
    tf, visible = d['truth_f_hz'], d['visibility_db'] >= 10.0
    found, used, spurious = {}, set(), 0
    for f, z in sorted(zip(out['fn'], out['xi']), key=lambda p: p[0]):
        near = [k for k in range(tf.size) if abs(f / tf[k] - 1) <= MATCH and k not in used]
        if not near:
            spurious += int(not any(abs(f / t - 1) <= MATCH for t in tf))
            continue
        k = min(near, key=lambda k: abs(f - tf[k]))
        used.add(k)
        found[k] = (f, z)
    return {'visible': int(visible.sum()), 'found': sum(1 for k in found if visible[k]), 'spurious': spurious,
            'matches': found}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--cases', default=','.join(str(k) for k in range(N_CASES)))
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    cases = [int(v) for v in a.cases.split(',')]
    folder = records(cases)
    py_pyoma = peer_venv(VENV_PYOMA, ['pyoma-2'], python312())
    py_koma = peer_venv(VENV_KOMA, ['koma-python'], python312())
    peers = {name: subprocess.Popen([str(py), '-c', PEER, name], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                    text=True) for name, py in (('pyoma2', py_pyoma), ('koma', py_koma))}
    rows = []
    for k in cases:
        path = folder / f'case_{k}.npz'
        d = np.load(path)
        job = {'file': str(path), **recipe(d)}
        outs = {'hgb': hgb(d)}
        for name, p in peers.items():
            p.stdin.write(json.dumps(job) + '\n')
            p.stdin.flush()
            outs[name] = json.loads(p.stdout.readline())
        rows.append({'case': k, 'name': str(d['name']), **job,
                     **{t: {**o, **score(d, o)} for t, o in outs.items()}})
        if not a.json:
            print(f'case {k}: ' + ', '.join(f'{t} {rows[-1][t]["found"]}/{rows[-1][t]["visible"]}'
                                          f' (+{rows[-1][t]["spurious"]})' for t in outs), file=sys.stderr, flush=True)
    for p in peers.values():
        p.stdin.close()
        p.wait()
    tools = ('hgb', 'pyoma2', 'koma')
    summary = {t: {'found': sum(r[t]['found'] for r in rows), 'visible': sum(r[t]['visible'] for r in rows),
                   'spurious': sum(r[t]['spurious'] for r in rows),
                   'seconds_median': float(np.median([r[t]['seconds'] for r in rows])),
                   'errors': [r[t]['error'] for r in rows if r[t]['error']]} for t in tools}
    df, dz = {t: [] for t in tools}, {t: [] for t in tools}
    for r in rows:
        d = np.load(folder / f'case_{r["case"]}.npz')
        common = set.intersection(*(set(r[t]['matches']) for t in tools))
        for k in common:
            for t in tools:
                f, z = r[t]['matches'][k]
                df[t].append(abs(f / d['truth_f_hz'][k] - 1))
                dz[t].append(abs(z / d['truth_zeta'][k] - 1))
    for t in tools:
        summary[t].update({'common_modes': len(df[t]), 'median_df': float(np.median(df[t])) if df[t] else None,
                           'max_df': float(np.max(df[t])) if df[t] else None,
                           'median_dzeta': float(np.median(dz[t])) if dz[t] else None,
                           'max_dzeta': float(np.max(dz[t])) if dz[t] else None})
    if a.json:
        for r in rows:
            for t in tools:
                r[t]['matches'] = {str(k): v for k, v in r[t]['matches'].items()}
        print(json.dumps({'summary': summary, 'cases': rows}, indent=2))
        return 0
    print(f'{"tool":8s} {"visible found":>14s} {"spurious":>9s} {"common":>7s} {"median |df|":>12s} '
          f'{"max |df|":>9s} {"median |dz|":>12s} {"max |dz|":>9s} {"s/record":>9s}')
    for t in tools:
        s = summary[t]
        print(f'{t:8s} {s["found"]:>6d} of {s["visible"]:<5d} {s["spurious"]:9d} {s["common_modes"]:7d} '
              f'{s["median_df"]:12.3%} {s["max_df"]:9.3%} {s["median_dzeta"]:12.1%} {s["max_dzeta"]:9.1%} '
              f'{s["seconds_median"]:9.2f}')
        for e in s['errors']:
            print(f'    {t} error: {e}')
    ratio = summary['pyoma2']['seconds_median'] / summary['hgb']['seconds_median']
    print(f'hgb is {ratio:.1f}x faster than pyOMA2 (median per record), '
          f'{summary["koma"]["seconds_median"] / summary["hgb"]["seconds_median"]:.1f}x than koma')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
