"""``hgb-model posterior STUDY_DIR --out DIR``: the surrogate trained on a study's full
evaluations, the posterior sampled with emcee, diagnosed with ArviZ, the thresholds'
and the conclusions' posterior, checked against full-model evaluations at posterior
draws (on Dask) (ROS-free; :mod:`.posterior` holds the statistics)."""
from __future__ import annotations

import json
import math
import time
import warnings
from pathlib import Path

import numpy as np

from hgb_core.errors import ModelError
from hgb_core.provenance import path_record

from .calibration import read_points
from .posterior import HYPER, HYPER_BASIS, PRIORS, Posterior
from .report import conclusions
from .study import STRATEGIES, Study, observable_columns
from .surrogate import STABLE_MARGIN, train
from .verdicts import wilson

#: The sampler's defaults: walkers per dimension, steps dropped, steps kept, every n-th kept draw.
WALKERS_PER_DIM, BURN, STEPS, THIN = 4, 6000, 24000, 40
#: History matching's cut (:func:`implausible`): a model frequency this far (Hz) from a
#: measured one is more than ten of the likelihood's largest standard deviations away ...
IMPLAUSIBLE_HZ = 40.0
#: ... and so is a damping factor outside this range (the rig's: 0.02-0.12).
PLAUSIBLE_ZETA = (-0.05, 0.6)
#: Full-model points the sequential design adds at a first posterior's draws.
REFINE = 96
#: Posterior draws evaluated with the full model at the end, against the surrogate.
CHECK = 16
#: The first pass's steps dropped and kept: enough to find the region, not to describe it.
FIRST_PASS = 1000
#: Diagnostics a posterior must pass (else exit 1 naming which failed).
RHAT_MAX, ESS_MIN = 1.01, 400
QUANTILES = (0.05, 0.5, 0.95)
#: The thresholds' lower quantiles the summary keeps (the schedule's margin at confidence 1 - level
#: without the draws: ``hgb-model schedule --confidence C --posterior``).
TAIL_LEVELS = tuple(round(0.01 * k, 2) for k in range(1, 51))


class PosteriorError(ModelError):
    """A study that cannot be calibrated on (the message names what is missing)."""


def read_study_dir(folder) -> tuple[dict, list[dict]]:
    """(study.json's spec, the rows of results.parquet) of a study's folder, checked: the
    inputs of :data:`PRIORS` sampled, the observables and all thresholds computed."""
    from .engine import read_results
    d = Path(folder)
    if not (d / 'study.json').exists() or not (d / 'results.parquet').exists():
        raise PosteriorError(f'{folder}: not a study folder (study.json and results.parquet; hgb-model study --out)')
    spec = json.loads((d / 'study.json').read_text())['spec']
    missing = [n for n in PRIORS if n not in spec['parameters']]
    if missing:
        raise PosteriorError(f'{folder}: the study does not sample {", ".join(missing)} (docs/study/'
                             'posterior_training.yaml does)')
    if spec.get('observables') != 'vertical' or spec.get('refit'):
        raise PosteriorError(f'{folder}: the study must record observables: vertical and refit nothing')
    if set(spec['strategies']) != set(STRATEGIES):
        raise PosteriorError(f'{folder}: the study must find thresholds a-e')
    rows = read_results(d / 'results.parquet')
    if sum(r['status'] == 'ok' for r in rows) < 10 * len(PRIORS):
        raise PosteriorError(f'{folder}: {sum(r["status"] == "ok" for r in rows)} evaluated points; the surrogate '
                             f'needs at least {10 * len(PRIORS)}')
    return spec, rows


def implausible(row: dict, points) -> bool:
    """A point no rig like Tables 3-4's could be (history matching's cut, far beyond any
    error the likelihood allows): its mode more than :data:`IMPLAUSIBLE_HZ` from a measured
    frequency, or a damping factor outside :data:`PLAUSIBLE_ZETA` (growing, or overdamped,
    where the rig measured 0.02-0.12)."""
    cols = observable_columns(points)
    n = len(points)
    for k, p in enumerate(points):
        f, z = row.get(cols[k]), row.get(cols[n + k])
        if f is None or z is None or not (math.isfinite(f) and math.isfinite(z)):
            return True
        if abs(f - p['frequency_hz']) > IMPLAUSIBLE_HZ or not PLAUSIBLE_ZETA[0] < z < PLAUSIBLE_ZETA[1]:
            return True
    return False


def surrogate_of(rows: list[dict], top: float, seed: int = 1, say=None, restarts: int = 1, points=None):
    """The surrogate of the observables and thresholds a-e over :data:`PRIORS`' inputs,
    on the plausible rows (:func:`implausible`: those are its classifier's "no")."""
    say = say or (lambda s: None)
    points = points or read_points()
    say('training the surrogate ...')
    outputs = observable_columns(points) + [f'threshold_{s}_rpm' for s in STRATEGIES]
    return train(rows, list(PRIORS), outputs, {n for n, p in PRIORS.items() if p.log}, top, seed,
                 lambda k, n: say(f'  surrogate outputs {k}/{n}'), restarts, lambda r: implausible(r, points))


def sample(post: Posterior, rng, walkers: int, burn: int, steps: int, progress=None):
    """emcee's ensemble sampler (differential-evolution moves) from the best of 40 prior draws
    per walker; the chain after ``burn`` steps, (steps, walkers, ndim)."""
    import emcee
    start = post.prior_draws(40 * walkers, rng)
    lp = post(start)
    x0 = start[np.argsort(lp)[::-1][:walkers]]
    moves = [(emcee.moves.DEMove(), 0.8), (emcee.moves.DESnookerMove(), 0.2)]
    sampler = emcee.EnsembleSampler(walkers, post.ndim, post, vectorize=True, moves=moves)
    sampler.random_state = np.random.RandomState(int(rng.integers(2 ** 31))).get_state()
    total = burn + steps
    for k, _ in enumerate(sampler.sample(x0, iterations=total)):
        if progress and (k + 1) % 250 == 0:
            progress(k + 1, total)
    return sampler.get_chain()[burn:], float(np.mean(sampler.acceptance_fraction))


def diagnostics(chain: np.ndarray, names: list[str]) -> dict:
    """ArviZ's rank-normalised split R-hat and bulk ESS per parameter (walkers as chains)."""
    import arviz as az
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        idata = az.from_dict(posterior={n: np.swapaxes(chain[:, :, k], 0, 1) for k, n in enumerate(names)})
        rhat = az.rhat(idata)
        ess = az.ess(idata, method='bulk')
    return {'rhat': {n: float(rhat[n]) for n in names}, 'ess_bulk': {n: float(ess[n]) for n in names}}


def _ess_of(values: np.ndarray) -> float:
    """Bulk ESS of one quantity laid out (steps, walkers)."""
    import arviz as az
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        return float(az.ess(np.swapaxes(values, 0, 1), method='bulk'))


def run_posterior(folder, out, workers: int | None = None, scheduler: str | None = None, seed: int = 1,  # noqa: PLR0913 - keyword options of a public entry point, each documented
                  burn: int = BURN, steps: int = STEPS, check: int = CHECK, progress=None, points=None,
                  surrogate=None, restarts: int = 1, refine: int = REFINE) -> dict:
    """The posterior of a study's folder into ``out``: draws.parquet, added.parquet (the
    sequential design's full evaluations) and summary.json.  ``points``: the measured
    points (default: the paper's Tables 3-4); ``surrogate``: one trained already (no
    refinement then); ``refine``: full-model points added at a first posterior's draws,
    the surrogate then retrained on the region they and it span (:func:`refined`)."""
    t0 = time.perf_counter()
    spec, rows = read_study_dir(folder)
    points = points or read_points()
    obs = observable_columns(points)
    thr = [f'threshold_{s}_rpm' for s in STRATEGIES]
    top = float(spec['speeds'][1])
    say = progress or (lambda s: None)
    rng = np.random.default_rng(seed)
    added: list[dict] = []
    if surrogate is not None:
        sur = surrogate
    else:
        sur = surrogate_of(rows, top, seed, say, restarts, points)
        if refine:
            sur, added = refined(sur, rows, spec, points, rng, refine, burn, workers, scheduler, top, seed, restarts, say)
    t_train = time.perf_counter() - t0
    post = Posterior(sur, points, obs)
    walkers = WALKERS_PER_DIM * post.ndim
    chain, accept = sample(post, rng, walkers, burn, steps, lambda k, n: say(f'  sampling step {k}/{n}'))
    diag = diagnostics(chain, post.names)
    kept = chain[::THIN]                                          # (k, walkers, ndim)
    flat = kept.reshape(-1, post.ndim)
    U, X, psi = post.split(flat)
    # the surrogate's own predictive error carried (the GP's standard deviation at each draw:
    # where the sequential design put points it is small; the full-model check says how honest)
    m, sd = sur.predict(U, thr)
    logt = m + sd * rng.standard_normal(m.shape)
    stable = logt >= math.log(top) - STABLE_MARGIN
    rpm = np.where(stable, np.inf, np.exp(logt))
    flags = [conclusions({s: (None if np.isinf(rpm[i, k]) else rpm[i, k]) for k, s in enumerate(STRATEGIES)})
             for i in range(rpm.shape[0])]
    shape = kept.shape[:2]
    summary_c = {}
    for c in ('i', 'ii', 'iii'):
        ind = np.array([f[c] for f in flags], float)
        p = float(ind.mean())
        n_eff = _ess_of(ind.reshape(shape)) if 0 < p < 1 else float(ind.size)
        n_eff = min(max(n_eff, 1.0), float(ind.size)) if math.isfinite(n_eff) else 1.0
        # the Monte Carlo error of p, and its 95 % interval on the draws' effective number
        summary_c[c] = {'p': p, 'mc_se': math.sqrt(p * (1 - p) / n_eff), 'ess': n_eff,
                        'interval': list(wilson(round(p * n_eff), round(n_eff)))}
    thresholds, tails = {}, {}
    for k, s in enumerate(STRATEGIES):
        v = rpm[:, k]
        q = np.quantile(v, QUANTILES, method='inverted_cdf')           # 'stable' (inf) stays inf
        thresholds[s] = {**{f'p{round(100 * a):02d}': (None if np.isinf(x) else float(x)) for a, x in zip(QUANTILES, q)},
                         'p_stable': float(np.mean(np.isinf(v)))}
        tails[s] = [None if np.isinf(x) else float(x) for x in np.quantile(v, TAIL_LEVELS, method='inverted_cdf')]
    predictive = predictive_check(post, U, psi, points, rng)
    full = _full_check(spec, X, sur, rng, check, workers, scheduler, obs, thr, say) if check else {}
    ok = max(diag['rhat'].values()) <= RHAT_MAX and min(diag['ess_bulk'].values()) >= ESS_MIN
    failed = [f'R-hat of {n} {v:.3f} > {RHAT_MAX}' for n, v in diag['rhat'].items() if v > RHAT_MAX] + \
             [f'bulk ESS of {n} {v:.0f} < {ESS_MIN}' for n, v in diag['ess_bulk'].items() if v < ESS_MIN]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _write_draws(out / 'draws.parquet', post, X, psi, rpm, flags, kept.shape)
    if added:
        import pyarrow as pa
        import pyarrow.parquet as pq
        pq.write_table(pa.Table.from_pylist(added), out / 'added.parquet')
    summary = {
        'thresholds': thresholds, 'threshold_range_rpm': [float(spec['speeds'][0]), top],
        'threshold_tails': {'levels': list(TAIL_LEVELS), 'rpm': tails},
        'conclusions': summary_c, 'predictive': predictive,
        'parameters': {n: {f'p{round(100 * a):02d}': float(v) for a, v in zip(QUANTILES, np.quantile(X[:, j], QUANTILES))}
                       for j, n in enumerate(sur.inputs)},
        'discrepancy': {n: {f'p{round(100 * a):02d}': float(v) for a, v in zip(QUANTILES, np.quantile(psi[:, k], QUANTILES))}
                        for k, n in enumerate(HYPER)},
        'diagnostics': {'rhat_max': max(diag['rhat'].values()), 'ess_min': min(diag['ess_bulk'].values()),
                        'passed': ok, 'failed': failed, **diag, 'acceptance': accept,
                        'surrogate_rmse': sur.rmse, 'surrogate_coverage_2sigma': sur.coverage,
                        'surrogate_trained_on': sur.trained_on, 'n_full_evaluations': len(rows) + len(added),
                        'study_points': len(rows), 'added_points': len(added),
                        'edge_fraction': _edges(U, sur.inputs),
                        'posterior_check': full},
        'sampler': {'walkers': walkers, 'burn': burn, 'steps': steps, 'thin': THIN, 'seed': seed,
                    'draws': int(flat.shape[0])},
        'priors': {n: {**p.__dict__} for n, p in PRIORS.items()},
        'discrepancy_priors': {'log_normal_median_sd': HYPER, 'basis': HYPER_BASIS},
        'measured_mode': 'vertical',
        'inputs': {'study': path_record(Path(folder) / 'results.parquet'), 'study_spec': path_record(
            Path(folder) / 'study.json')},
        'seconds': {'surrogate': t_train, 'all': time.perf_counter() - t0},
    }
    (out / 'summary.json').write_text(json.dumps(summary, indent=1, default=_jsonable) + '\n')
    return summary


def predictive_check(post: Posterior, U: np.ndarray, psi: np.ndarray, points, rng) -> dict:
    """The posterior predictive of Tables 3-4: one replicate of the data at each draw
    (:meth:`.posterior.Likelihood.replicate`), each measured number's 5 / 50 / 95 %
    predictive quantiles, whether it lies inside that 90 % interval, and the share of
    replicates below it (near 0 or 1: the model and its discrepancy do not explain it)."""
    rep = post.like.replicate(U, psi, rng)
    n = len(points)
    rows = []
    for k, p in enumerate(points):
        row = {'pressure_pa': p['pressure_pa'], 'speed_rpm': p['speed_rpm']}
        for j, (name, measured) in enumerate((('frequency_hz', p['frequency_hz']),
                                              ('damping_factor', p['damping_factor']))):
            v = rep[:, k + j * n]
            q = np.quantile(v, QUANTILES)
            row[name] = {'measured': measured, **{f'p{round(100 * a):02d}': float(x) for a, x in zip(QUANTILES, q)},
                         'inside_90': bool(q[0] <= measured <= q[-1]), 'share_below': float(np.mean(v < measured))}
        rows.append(row)
    inside = [r[c]['inside_90'] for r in rows for c in ('frequency_hz', 'damping_factor')]
    return {'points': rows, 'inside_90': int(sum(inside)), 'of': len(inside)}


def _jsonable(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return str(x)


def _write_draws(path: Path, post, X, psi, rpm, flags, shape) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq
    steps, walkers = shape[:2]
    cols = {'step': np.repeat(np.arange(steps), walkers), 'walker': np.tile(np.arange(walkers), steps)}
    cols.update({n: X[:, j] for j, n in enumerate(post.sur.inputs)})
    cols.update({n: psi[:, k] for k, n in enumerate(HYPER)})
    cols.update({f'threshold_{s}_rpm': np.where(np.isinf(rpm[:, k]), np.nan, rpm[:, k]) for k, s in enumerate(STRATEGIES)})
    cols.update({f'conclusion_{c}': np.array([f[c] for f in flags]) for c in ('i', 'ii', 'iii')})
    pq.write_table(pa.table(cols), path)


def full_rows(spec: dict, inputs: list[str], X: np.ndarray, workers, scheduler) -> list[dict]:
    """The full model (the study's evaluation, on Dask) at physical inputs X (n, d)."""
    import tempfile
    from .engine import read_results, run_study
    pts = [{name: float(x[j]) for j, name in enumerate(inputs)} for x in X]
    study = Study(list(inputs), pts, tuple(spec['grid']), list(STRATEGIES), tuple(spec['speeds']), [], None,
                  spec.get('bearing'), spec.get('rotor'), spec.get('count', 10),
                  {**spec, 'points': pts, 'design': 'posterior'}, 'vertical')
    with tempfile.TemporaryDirectory(prefix='hgb-posterior-') as tmp:
        run_study(study, tmp, workers, scheduler)
        return read_results(Path(tmp) / 'results.parquet')


def refined(sur, rows, spec, points, rng, n, burn, workers, scheduler, top, seed, restarts, say):  # noqa: PLR0913 - keyword options of a public entry point, each documented
    """The sequential design: a first posterior on ``sur`` (:data:`FIRST_PASS` steps twice), the full
    model at ``n`` of its draws, and a surrogate retrained on the study's and those points
    inside the region the draws span (their 0.5-99.5 % box in the unit cube, widened by a
    quarter of its width each side); (surrogate, the added rows)."""
    post = Posterior(sur, points, observable_columns(points))
    first = min(burn, FIRST_PASS)
    chain, _ = sample(post, rng, WALKERS_PER_DIM * post.ndim, first, first, lambda k, m: say(f'  first pass {k}/{m}'))
    flat = chain.reshape(-1, post.ndim)
    U, X, _ = post.split(flat)
    say(f'full model at {n} draws of the first pass ...')
    added = full_rows(spec, sur.inputs, X[rng.choice(len(X), size=n, replace=False)], workers, scheduler)
    lo, hi = np.quantile(U, 0.005, axis=0), np.quantile(U, 0.995, axis=0)
    lo, hi = np.clip(lo - 0.25 * (hi - lo), 0, 1), np.clip(hi + 0.25 * (hi - lo), 0, 1)
    pool = rows + added
    while True:
        inside = [r for r in pool if _inside(sur, r, lo, hi)]
        good = sum(r['status'] == 'ok' and not implausible(r, points) for r in inside)
        if good >= 10 * len(sur.inputs) or (lo <= 0).all() and (hi >= 1).all():
            break
        w = hi - lo
        lo, hi = np.clip(lo - 0.25 * w, 0, 1), np.clip(hi + 0.25 * w, 0, 1)
    say(f'retraining on {len(inside)} points of the region ...')
    return surrogate_of(inside, top, seed, say, restarts, points), added


def _inside(sur, row, lo, hi) -> bool:
    x = np.array([[row[n] for n in sur.inputs]], float)
    if not np.all(np.isfinite(x)):
        return False
    u = sur.unit(x)[0]
    return bool(np.all((u >= lo) & (u <= hi)))


def _edges(U: np.ndarray, inputs) -> dict:
    """The share of draws within 2 % of each face of the surrogate's cloud: mass piled on a
    face that is not the prior's means the region was cut too small."""
    return {n: {'low': float(np.mean(U[:, j] < 0.02)), 'high': float(np.mean(U[:, j] > 0.98))}
            for j, n in enumerate(inputs)}


def _full_check(spec, X, sur, rng, n, workers, scheduler, obs, thr, say) -> dict:  # noqa: PLR0913 - keyword options of a public entry point, each documented
    """The full model at n posterior draws against the surrogate: each observable's and
    threshold's error there, and the share within twice its held-out RMSE and within twice
    the GP's own standard deviation there."""
    idx = rng.choice(X.shape[0], size=min(n, X.shape[0]), replace=False)
    say(f'full model at {len(idx)} posterior draws ...')
    rows = full_rows(spec, sur.inputs, X[idx], workers, scheduler)
    good = [r for r in rows if r['status'] == 'ok']
    if not good:
        return {'points': len(idx), 'ok': 0}
    U = sur.unit(np.array([[r[name] for name in sur.inputs] for r in good]))
    from .surrogate import target
    m, sd = sur.predict(U, obs + thr)
    e = sur.error(obs + thr)
    err = {}
    for k, name in enumerate(obs + thr):
        y = target(good, name, float(spec['speeds'][1]))
        err[name] = {'rmse': float(np.sqrt(np.mean((m[:, k] - y) ** 2))),
                     'within_2_rmse': float(np.mean(np.abs(m[:, k] - y) <= 2 * e[k])),
                     'within_2_sd': float(np.mean(np.abs(m[:, k] - y) <= 2 * sd[:, k]))}
    return {'points': len(idx), 'ok': len(good), 'errors': err}


__all__ = ['PosteriorError', 'read_study_dir', 'implausible', 'surrogate_of', 'sample', 'diagnostics', 'run_posterior',
           'predictive_check', 'full_rows', 'refined']
