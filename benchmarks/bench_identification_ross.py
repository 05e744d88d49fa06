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

With ``--realizations N`` each case is drawn N times (new forces and noise, the same
rotor and truth: ``ross_cases.py --realization R``): a tool's error on a mode is then its
rms over the draws, not one draw's luck, and hgb's errors are also given in units of its
own jackknife deviations (an rms near 1: the uncertainty it states holds).  Printed per
mode, and the issue's test: where a peer's rms error is within 0.5 % in frequency or
20 % in damping factor, is hgb's?

    python benchmarks/bench_identification_ross.py [--cases 0,1,...] [--realizations N] [--json]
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
from ross_records import record_name  # noqa: E402  (benchmarks/ross_records.py)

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


def records(cases: list[int], realizations: int = 1) -> Path:
    """The ROSS-made records (each case's draws 0 .. realizations - 1 of its forces and
    noise), made where the current ross_cases.py has not made them."""
    script = HERE / 'ross_cases.py'
    key = hashlib.sha256(script.read_bytes()).hexdigest()[:16]
    folder = HERE / '.cache' / 'ross' / key
    for r in range(realizations):
        missing = [k for k in cases if not (folder / record_name(k, r)).exists()]
        if missing:
            py = peer_venv(VENV_ROSS, ['ross-rotordynamics', 'plotly<6'])
            print(f'making {len(missing)} ROSS records (draw {r}) in {folder} (about 20 s each) ...',
                  file=sys.stderr, flush=True)
            subprocess.run([str(py), str(script), str(folder), '--cases', ','.join(map(str, missing)),
                            '--realization', str(r)], check=True, stdout=subprocess.DEVNULL)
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
            'xi': [m.damping_factor for m in res.modes], 'error': '',
            'sd': [(m.frequency_std_hz, m.damping_std) for m in res.modes]}


def score(d, out: dict) -> dict:
    """Visible truth modes found, spurious modes, and each match (truth index -> (f, zeta),
    and with the tool's own deviations where it gives them: (f, zeta, f_sd, zeta_sd))."""
    tf, visible = d['truth_f_hz'], d['visibility_db'] >= 10.0
    found, used, spurious = {}, set(), 0
    sds = out.get('sd') or [()] * len(out['fn'])
    for f, z, sd in sorted(zip(out['fn'], out['xi'], sds), key=lambda p: p[0]):
        near = [k for k in range(tf.size) if abs(f / tf[k] - 1) <= MATCH and k not in used]
        if not near:
            spurious += int(not any(abs(f / t - 1) <= MATCH for t in tf))
            continue
        k = min(near, key=lambda k: abs(f - tf[k]))
        used.add(k)
        found[k] = (f, z, *sd)
    return {'visible': int(visible.sum()), 'found': sum(1 for k in found if visible[k]), 'spurious': spurious,
            'matches': found}


TOOLS = ('hgb', 'pyoma2', 'koma')
#: the accuracy asked of hgb where a peer reaches it (the issue's bound): |df|/f, |dzeta|/zeta
BOUND_DF, BOUND_DZ = 0.005, 0.20


def run(cases: list[int], realizations: int, quiet: bool) -> list[dict]:
    """Each tool on each record (case x draw): a row per record, with the record's truth."""
    folder = records(cases, realizations)
    py_pyoma = peer_venv(VENV_PYOMA, ['pyoma-2'], python312())
    py_koma = peer_venv(VENV_KOMA, ['koma-python'], python312())
    peers = {name: subprocess.Popen([str(py), '-c', PEER, name], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                    text=True) for name, py in (('pyoma2', py_pyoma), ('koma', py_koma))}
    rows = []
    for r in range(realizations):
        for k in cases:
            path = folder / record_name(k, r)
            d = np.load(path)
            job = {'file': str(path), **recipe(d)}
            outs = {'hgb': hgb(d)}
            for name, p in peers.items():
                p.stdin.write(json.dumps(job) + '\n')
                p.stdin.flush()
                outs[name] = json.loads(p.stdout.readline())
            rows.append({'case': k, 'realization': r, 'name': str(d['name']), **job,
                         'truth_f_hz': d['truth_f_hz'].tolist(), 'truth_zeta': d['truth_zeta'].tolist(),
                         **{t: {**o, **score(d, o)} for t, o in outs.items()}})
            if not quiet:
                print(f'case {k} draw {r}: ' + ', '.join(f'{t} {rows[-1][t]["found"]}/{rows[-1][t]["visible"]}'
                                                        f' (+{rows[-1][t]["spurious"]})' for t in outs),
                      file=sys.stderr, flush=True)
    for p in peers.values():
        p.stdin.close()
        p.wait()
    return rows


def summarise(rows: list[dict]) -> dict:
    """Per tool: visible modes found, spurious, seconds, and the errors on the modes all three found."""
    summary = {t: {'found': sum(r[t]['found'] for r in rows), 'visible': sum(r[t]['visible'] for r in rows),
                   'spurious': sum(r[t]['spurious'] for r in rows),
                   'seconds_median': float(np.median([r[t]['seconds'] for r in rows])),
                   'errors': [r[t]['error'] for r in rows if r[t]['error']]} for t in TOOLS}
    df, dz = {t: [] for t in TOOLS}, {t: [] for t in TOOLS}
    for r in rows:
        common = set.intersection(*(set(r[t]['matches']) for t in TOOLS))
        for k in common:
            for t in TOOLS:
                f, z = r[t]['matches'][k][:2]
                df[t].append(abs(f / r['truth_f_hz'][k] - 1))
                dz[t].append(abs(z / r['truth_zeta'][k] - 1))
    for t in TOOLS:
        summary[t].update({'common_modes': len(df[t]), 'median_df': float(np.median(df[t])) if df[t] else None,
                           'max_df': float(np.max(df[t])) if df[t] else None,
                           'median_dzeta': float(np.median(dz[t])) if dz[t] else None,
                           'max_dzeta': float(np.max(dz[t])) if dz[t] else None})
    return summary


def per_mode(rows: list[dict]) -> dict:
    """Each truth mode hgb found, over the draws: per tool the draws it was found in and
    its rms |df|/f and |dzeta|/zeta (the error a tool makes on that mode, not one draw's
    luck); hgb's errors in units of its own jackknife deviations (rms near 1: its stated
    uncertainty holds); and the issue's test: where a peer's rms error is within the
    bound, is hgb's?"""
    acc: dict[tuple[int, int], dict] = {}
    zf, zz = [], []
    for r in rows:
        for t in TOOLS:
            for k, (f, z, *sd) in r[t]['matches'].items():
                e = acc.setdefault((r['case'], int(k)), {'f_hz': r['truth_f_hz'][k], 'zeta': r['truth_zeta'][k],
                                                         **{u: {'df': [], 'dz': []} for u in TOOLS}})
                e[t]['df'].append(f / e['f_hz'] - 1)
                e[t]['dz'].append(z / e['zeta'] - 1)
                if t == 'hgb' and sd and sd[0] > 0 and sd[1] > 0:
                    zf.append((f - e['f_hz']) / sd[0])
                    zz.append((z - e['zeta']) / sd[1])
    modes, held, asked = [], 0, 0
    for (case, k), e in sorted(acc.items()):
        if not e['hgb']['df']:
            continue
        row = {'case': case, 'mode': k, 'f_hz': e['f_hz'], 'zeta': e['zeta']}
        for t in TOOLS:
            n = len(e[t]['df'])
            row[t] = {'draws': n, 'rms_df': float(np.sqrt(np.mean(np.square(e[t]['df'])))) if n else None,
                      'rms_dz': float(np.sqrt(np.mean(np.square(e[t]['dz'])))) if n else None}
        for which, bound in (('rms_df', BOUND_DF), ('rms_dz', BOUND_DZ)):
            if any(row[t][which] is not None and row[t][which] <= bound for t in ('pyoma2', 'koma')):
                asked += 1
                held += int(row['hgb'][which] <= bound)
                row.setdefault('asked', []).append(which)
                if row['hgb'][which] > bound:
                    row.setdefault('missed', []).append(which)
        modes.append(row)
    return {'modes': modes, 'asked': asked, 'held': held, 'hgb_z_rms_f': float(np.sqrt(np.mean(np.square(zf)))),
            'hgb_z_rms_zeta': float(np.sqrt(np.mean(np.square(zz)))), 'hgb_z_within_2': [
                float(np.mean(np.abs(zf) < 2)), float(np.mean(np.abs(zz) < 2))], 'hgb_z_n': len(zf)}


def print_text(summary: dict, modes: dict, realizations: int) -> None:
    print(f'{"tool":8s} {"visible found":>14s} {"spurious":>9s} {"common":>7s} {"median |df|":>12s} '
          f'{"max |df|":>9s} {"median |dz|":>12s} {"max |dz|":>9s} {"s/record":>9s}')
    for t in TOOLS:
        s = summary[t]
        print(f'{t:8s} {s["found"]:>6d} of {s["visible"]:<5d} {s["spurious"]:9d} {s["common_modes"]:7d} '
              f'{s["median_df"]:12.3%} {s["max_df"]:9.3%} {s["median_dzeta"]:12.1%} {s["max_dzeta"]:9.1%} '
              f'{s["seconds_median"]:9.2f}')
        for e in s['errors']:
            print(f'    {t} error: {e}')
    ratio = summary['pyoma2']['seconds_median'] / summary['hgb']['seconds_median']
    print(f'hgb is {ratio:.1f}x faster than pyOMA2 (median per record), '
          f'{summary["koma"]["seconds_median"] / summary["hgb"]["seconds_median"]:.1f}x than koma')
    print(f'\nper mode over {realizations} draw(s): rms |df|/f, rms |dzeta|/zeta (draws found)')
    for m in modes['modes']:
        cells = ' | '.join(f'{t} ' + (f'{m[t]["rms_df"]:6.2%} {m[t]["rms_dz"]:6.1%} ({m[t]["draws"]})'
                                      if m[t]['draws'] else '       -              ') for t in TOOLS)
        flag = '  hgb outside the bound where a peer is within: ' + ', '.join(m['missed']) if m.get('missed') else ''
        print(f'case {m["case"]} mode {m["mode"]:2d} {m["f_hz"]:7.2f} Hz zeta {m["zeta"]:.4f}: {cells}{flag}')
    print(f'where a peer is within {BOUND_DF:.1%} / {BOUND_DZ:.0%} (rms over the draws), hgb is too: '
          f'{modes["held"]} of {modes["asked"]}')
    print(f'hgb\'s errors in its own jackknife deviations ({modes["hgb_z_n"]} estimates): rms {modes["hgb_z_rms_f"]:.2f} '
          f'(frequency), {modes["hgb_z_rms_zeta"]:.2f} (damping); within 2 deviations '
          f'{modes["hgb_z_within_2"][0]:.0%}, {modes["hgb_z_within_2"][1]:.0%}')


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--cases', default=','.join(str(k) for k in range(N_CASES)))
    ap.add_argument('--realizations', type=int, default=1,
                    help='draws of each case\'s forces and noise (the same rotor and truth); default 1')
    ap.add_argument('--json', action='store_true')
    a = ap.parse_args()
    cases = [int(v) for v in a.cases.split(',')]
    rows = run(cases, a.realizations, a.json)
    summary, modes = summarise(rows), per_mode(rows)
    if a.json:
        for r in rows:
            for t in TOOLS:
                r[t]['matches'] = {str(k): v for k, v in r[t]['matches'].items()}
        print(json.dumps({'summary': summary, 'per_mode': modes, 'cases': rows}, indent=2))
        return 0
    print_text(summary, modes, a.realizations)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
