"""Simulation-based calibration of hgb-model posterior: do its 90 % intervals of the
thresholds hold the truth in about 90 % of trials?

    python benchmarks/bench_posterior_sbc.py [--study docs/study/posterior_training] [--seeds 50] [--workers 2]

For each trial: a truth drawn from the prior (the inputs and the discrepancy's
hyperparameters), Tables 3-4-like data made from it on the surrogate (its mean, its own
error, the discrepancy and the measurement noise drawn), the posterior sampled as the
command does (shorter chains: --burn, --steps), and whether each threshold's 5-95 %
interval holds the truth's threshold (the surrogate's there, its own error drawn as the
posterior's draws carry it; a truth stable to the range's top is held when the interval
reaches "stable").  The surrogate is trained once
on the study and stands for the model here: this checks the inference (priors,
likelihood, sampler), not the surrogate's error, which hgb-model posterior measures on
held-out and posterior full-model points.  Trials on Dask, each seeded by its number.
"""
from __future__ import annotations

import functools
import json
import math
import pickle
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from dask_cases import parser, run_cases  # noqa: E402

STRATEGIES = 'abcde'


@functools.lru_cache(maxsize=2)
def _load(path: str):
    with open(path, 'rb') as f:
        return pickle.load(f)


def trial(path: str, seed: int, burn: int, steps: int) -> dict:
    from hgb_model.studies import STABLE_MARGIN, Posterior, observable_columns, read_points, sample_posterior
    sur, top = _load(path)
    points = read_points()
    obs = observable_columns(points)
    rng = np.random.default_rng(1000 + seed)
    probe = Posterior(sur, points, obs)
    while True:                                   # a truth the bearing can carry
        x = probe.prior_draws(1, rng)
        if np.isfinite(probe.log_prior(x))[0]:
            break
    U, _, psi = probe.split(x)
    mean, _ = sur.predict(U, obs, std=False)
    cov = probe.like.discrepancy(psi)[0] + np.diag(probe.like.noise + sur.error(obs) ** 2)
    y = mean[0] + np.linalg.cholesky(cov) @ rng.standard_normal(len(mean[0]))
    data = [dict(p, frequency_hz=float(y[k]), damping_factor=float(y[9 + k])) for k, p in enumerate(points)]
    post = Posterior(sur, data, obs)
    walkers = 4 * post.ndim
    chain, _ = sample_posterior(post, rng, walkers, burn, steps)
    flat = chain[::10].reshape(-1, post.ndim)
    thr = [f'threshold_{s}_rpm' for s in STRATEGIES]
    m, sd = sur.predict(post.split(flat)[0], thr)
    logt = m + sd * rng.standard_normal(m.shape)
    # the truth's thresholds: the surrogate's, with its own error drawn as the posterior carries it
    mt, st = sur.predict(U, thr)
    t_true = mt[0] + st[0] * rng.standard_normal(len(thr))
    out = {'seed': seed}
    for k, s in enumerate(STRATEGIES):
        stable = logt[:, k] >= math.log(top) - STABLE_MARGIN
        v = np.where(stable, np.inf, logt[:, k])
        lo, hi = np.quantile(v, (0.05, 0.95), method='inverted_cdf')
        truth_stable = t_true[k] >= math.log(top) - STABLE_MARGIN
        out[s] = bool(hi == np.inf) if truth_stable else bool(lo <= t_true[k] <= hi)
        out[f'{s}_truth_rpm'] = None if truth_stable else float(math.exp(t_true[k]))
    return out


def main(argv=None) -> int:
    ap = parser(__doc__, 50)
    ap.add_argument('--study', default='docs/study/posterior_training')
    ap.add_argument('--burn', type=int, default=1000)
    ap.add_argument('--steps', type=int, default=1500)
    a = ap.parse_args(argv)
    from hgb_model.studies import read_study_dir, surrogate_of, wilson
    t0 = time.perf_counter()
    spec, rows = read_study_dir(a.study)
    top = float(spec['speeds'][1])
    print('training the surrogate ...', file=sys.stderr, flush=True)
    sur = surrogate_of(rows, top)          # the study's own: the SBC's world need not be the posterior's region
    t_train = time.perf_counter() - t0
    with tempfile.TemporaryDirectory(prefix='hgb-sbc-') as tmp:
        path = str(Path(tmp, 'surrogate.pkl'))
        with open(path, 'wb') as f:
            pickle.dump((sur, top), f)
        res = run_cases(trial, [(path, s, a.burn, a.steps) for s in range(a.seeds)], a.workers)
    table = {}
    for s in STRATEGIES:
        k = sum(r[s] for r in res)
        lo, hi = wilson(k, len(res))
        table[s] = {'held': k, 'trials': len(res), 'coverage': k / len(res), 'wilson95': [lo, hi],
                    'truths_stable': sum(r[f'{s}_truth_rpm'] is None for r in res)}
    out = {'trials': len(res), 'burn': a.burn, 'steps': a.steps, 'coverage': table,
           'seconds': {'surrogate': t_train, 'all': time.perf_counter() - t0}, 'workers': a.workers}
    if a.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f'simulation-based calibration: {len(res)} truths from the prior, 90 % intervals '
          f'(burn {a.burn}, steps {a.steps}; {out["seconds"]["all"]:.0f} s on {a.workers} workers)')
    print(f'{"threshold":>10} {"held":>6} {"coverage":>9} {"Wilson 95 %":>14} {"truth stable":>13}')
    for s, r in table.items():
        print(f'{s:>10} {r["held"]:>3}/{r["trials"]:<2} {r["coverage"]:>9.2f} '
              f'{r["wilson95"][0]:>6.2f}-{r["wilson95"][1]:.2f} {r["truths_stable"]:>13}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
