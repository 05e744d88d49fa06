"""The calibration's uncertainty carried into the predictions (ROS-free): samples of
the fitted parameters from calibrate's covariance, each evaluated as a study point
(on Dask), give the thresholds a-e with their 5/50/95 % quantiles, the probability
that each of the paper's conclusions holds, and each threshold's dominant
parameters (Spearman's rank correlation).

The distribution: ``calibrate`` fits the logarithms of its parameters, and its
covariance is theirs (1-sigma of a parameter / its value); the samples are the
multivariate normal of the log-parameters with that covariance, truncated to the
parameters' physical bounds (:data:`~hgb_model.studies.calibration.PHYSICAL`) by
drawing again.  The files of the calibration (``calibrate --out DIR``: bearing.yaml,
rotor.yaml, fit.json) carry the point estimate; the shipped default's fit is
``hgb_model/data/rig_fit.json`` beside the shipped files.
"""
from __future__ import annotations

import json
import math
from importlib import resources
from pathlib import Path

import numpy as np
from hgb_model.rotor import THRESHOLD_RANGE_RPM

from .calibration import PHYSICAL
from .engine import read_results, run_study
from .study import STRATEGIES, Study, StudyError
from .verdicts import sensitivity as rank_correlations

#: A calibration parameter's name in a study file.
STUDY_NAME = {'clearance': 'clearance', 'discharge_coefficient': 'discharge_coefficient',
              'pocket_volume': 'orifices.pocket_volume', 'throttle_area': 'orifices.throttle_area',
              'feed_length': 'orifices.feed_length', 'ball_stiffness': 'rotor.ball_stiffness',
              'ball_damping': 'rotor.ball_damping'}
QUANTILES = (0.05, 0.5, 0.95)
MAX_SAMPLES = 20_000


def read_fit(folder) -> tuple[dict, str | None, str | None]:
    """(fit, bearing file, rotor file) of a calibration folder; None: the shipped default."""
    if folder is None:
        fit = json.loads(resources.files('hgb_model').joinpath('data/rig_fit.json').read_text())
        return fit, None, None
    d = Path(folder)
    if not (d / 'fit.json').exists():
        raise StudyError(f'{folder} holds no fit.json: give a folder written by hgb-model calibrate --out')
    try:
        fit = json.loads((d / 'fit.json').read_text())
    except ValueError as exc:
        raise StudyError(f'{d / "fit.json"}: not JSON ({exc})') from None
    return fit, str(d / 'bearing.yaml'), str(d / 'rotor.yaml')


def samples(fit: dict, n: int, seed: int) -> list[dict[str, float]]:
    """The point estimate first, then n draws of the parameters (log-normal with the
    fit's covariance, truncated to the physical bounds)."""
    params = fit['parameters']
    names = list(params)
    value = np.array([float(params[k]['fitted']) for k in names])
    sigma = np.array([float(params[k]['std']) for k in names]) / value        # of the log
    sigma = np.where(np.isfinite(sigma), sigma, 0.0)
    corr = np.array(fit.get('correlation', {}).get('matrix') or np.eye(len(names)), float)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    np.fill_diagonal(corr, 1.0)
    cov = corr * np.outer(sigma, sigma)
    lo = np.log([PHYSICAL[k][0] for k in names])
    hi = np.log([PHYSICAL[k][1] for k in names])
    rng = np.random.default_rng(seed)
    out = [dict(zip(names, value))]
    tries = 0
    while len(out) < n + 1:
        tries += 1
        if tries > 100 * (n + 1):
            raise StudyError('the distribution lies mostly outside the physical bounds: cannot draw the samples')
        z = rng.multivariate_normal(np.zeros(len(names)), cov, method='eigh')
        x = np.log(value) + z
        if np.all((x >= lo) & (x <= hi)):
            out.append(dict(zip(names, value * np.exp(z))))      # z = 0: the point itself, to the bit
    return out


def study_of(fit: dict, points: list[dict[str, float]], bearing, rotor, grid, speeds, strategies=STRATEGIES) -> Study:
    names = [STUDY_NAME[k] for k in fit['parameters']]
    pts = [{STUDY_NAME[k]: float(v) for k, v in p.items()} for p in points]
    spec = {'uncertainty': True, 'parameters': names, 'points': pts, 'grid': grid, 'strategies': list(strategies),
            'speeds': list(speeds), 'bearing': bearing, 'rotor': rotor}
    return Study(names, pts, tuple(grid), list(strategies), tuple(speeds), [], None, bearing, rotor, 6, spec)


def _quantile(v: np.ndarray, q: float) -> float | None:
    """A quantile with 'stable in range' (NaN) above every threshold; None when the
    quantile itself is stable in range."""
    x = np.where(np.isnan(v), np.inf, v)
    r = float(np.quantile(x, q, method='inverted_cdf'))
    return None if not math.isfinite(r) else r


def sensitivity(rows: list[dict], fit: dict, strategies=STRATEGIES) -> dict:
    """{strategy: {parameter: Spearman rho of its value with the threshold}}; a sample
    stable in range counts as above every threshold found (None where undefined)."""
    names = {k: STUDY_NAME[k] for k in fit['parameters']}
    rho = rank_correlations(rows, list(names.values()), strategies)
    return {s: {k: (None if math.isnan(v := rho[f'threshold_{s}_rpm'][n]) else v) for k, n in names.items()}
            for s in strategies}


def summarise(rows: list[dict], fit: dict, strategies=STRATEGIES) -> dict:
    point, draws = rows[0], rows[1:]
    ok = [r for r in draws if r['status'] == 'ok']
    out = {'samples': len(draws), 'failed': len(draws) - len(ok), 'thresholds': {}, 'conclusions': {},
           'sensitivity': {}}
    for s in strategies:
        v = np.array([r[f'threshold_{s}_rpm'] for r in ok], float)
        p = point[f'threshold_{s}_rpm']
        out['thresholds'][s] = {**{f'p{round(q * 100):02d}': _quantile(v, q) for q in QUANTILES},
                                'point': None if p is None or math.isnan(p) else float(p),
                                'stable_fraction': float(np.mean(np.isnan(v))) if v.size else None}
    for c in ('i', 'ii', 'iii'):
        vals = [r.get(f'conclusion_{c}') for r in ok]
        vals = [bool(x) for x in vals if x is not None]
        out['conclusions'][c] = float(np.mean(vals)) if vals else None
    out['sensitivity'] = sensitivity(ok, fit, strategies)
    return out


def run_uncertainty(n: int, seed: int, calibration, out, workers=None, scheduler=None, grid=(48, 16),  # noqa: PLR0913 - keyword options of a public entry point, each documented
                    speeds=THRESHOLD_RANGE_RPM, progress=None) -> dict:
    if not 1 <= n <= MAX_SAMPLES:
        raise StudyError(f'--samples must be 1..{MAX_SAMPLES}')
    fit, bearing, rotor = read_fit(calibration)
    study = study_of(fit, samples(fit, n, seed), bearing, rotor, grid, speeds)
    summary = run_study(study, out, workers, scheduler, progress)
    result = summarise(read_results(summary['results']), fit)
    result.update({'seed': seed, 'calibration': str(calibration) if calibration else 'hgb_model/data/rig_fit.json',
                   'grid': f'{grid[0]}x{grid[1]}', 'speeds_rpm': list(speeds), 'seconds': summary['seconds'],
                   'workers': summary['workers']})
    (Path(out) / 'uncertainty.json').write_text(json.dumps(result, indent=1) + '\n')
    write_ratios(out)
    return result


def ratios(rows: list[dict], strategies=STRATEGIES) -> dict[str, list[float]]:
    """Per strategy, each draw's threshold over the point's (inf: the draw is stable in
    range), sorted; strategies stable at the point are left out."""
    point, draws = rows[0], [r for r in rows[1:] if r['status'] == 'ok']
    out = {}
    for s in strategies:
        p = point[f'threshold_{s}_rpm']
        if p is None or math.isnan(p):
            continue
        v = np.array([r[f'threshold_{s}_rpm'] for r in draws], float) / p
        out[s] = sorted(float(x) for x in np.where(np.isnan(v), np.inf, v))
    return out


def write_ratios(folder) -> Path:
    """DIR/threshold_ratios.json from an uncertainty run's results (hgb-model schedule --confidence)."""
    rows = read_results(Path(folder) / 'results.parquet')
    path = Path(folder) / 'threshold_ratios.json'
    path.write_text(json.dumps({'samples': len(rows) - 1, 'ratios': ratios(rows)}, indent=1) + '\n')
    return path


def threshold_factor(confidence: float, folder=None) -> tuple[float, dict]:
    """The factor f that makes f x a threshold its (1 - confidence) quantile: the smallest,
    over strategies a-e, of the quantile of their draws' thresholds relative to the point
    (an uncertainty run's folder, or the shipped fit's ``data/rig_threshold_ratios.json``)."""
    if not 0.5 <= confidence < 1.0:
        raise StudyError(f'--confidence must be in [0.5, 1), got {confidence:g}')
    if folder is None:
        data = json.loads(resources.files('hgb_model').joinpath('data/rig_threshold_ratios.json').read_text())
    else:
        path = Path(folder) / 'threshold_ratios.json'
        if not (Path(folder) / 'uncertainty.json').exists():
            # a design study's folder has results.parquet too: its rows are no draws of the calibration
            raise StudyError(f'{folder}: not an hgb-model uncertainty folder (no uncertainty.json)')
        if not path.exists():
            write_ratios(folder)
        try:
            data = json.loads(path.read_text())
            ratios = {str(s): np.array(r, float) for s, r in data['ratios'].items()}
        except (ValueError, TypeError, KeyError, AttributeError):
            raise StudyError(f'{path}: not a ratios file of hgb-model uncertainty (delete it: it is written '
                             'again from results.parquet)') from None
        # inf is a draw stable in the search range (ratios() writes it so); NaN or <= 0 is no ratio
        bad = [s for s, x in ratios.items() if not (np.all(~np.isnan(x)) and np.all(x > 0))]
        if bad:
            raise StudyError(f'{path}: ratios must be numbers > 0 or inf, a draw stable in range '
                             f'(strategy {", ".join(bad)})')
        if not any(x.size for x in ratios.values()):
            raise StudyError(f'{path}: no threshold ratio for any strategy (every draw failed or was stable): '
                             'no factor follows from it')
        data = {**data, 'ratios': ratios}
    per = {}
    for s, r in data['ratios'].items():
        x = np.array(r, float)
        per[s] = float(np.quantile(x, round(1.0 - confidence, 12), method='inverted_cdf')) if x.size else 1.0
    factor = min([1.0] + list(per.values()))
    return factor, {'confidence': confidence, 'samples': data['samples'], 'per_strategy': per, 'factor': factor}
