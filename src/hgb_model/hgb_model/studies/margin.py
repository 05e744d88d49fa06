"""The schedule's margin from the posterior (``hgb-model schedule --confidence C
--posterior DIR``, ROS-free): the factor f that puts f x each point threshold at the
threshold's (1 - C) quantile over the posterior's predictive draws.

A draw's threshold is the model's at a posterior draw of its inputs, with the
surrogate's error (``DIR/draws.parquet`` of ``hgb-model posterior --out DIR``); the point
thresholds are the shipped default's (``hgb-model stability``).  f is the smallest over
strategies a-e of quantile / point, and at most 1.  A draw stable in the searched range
counts as above any threshold.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .study import STRATEGIES, StudyError


def posterior_ratios(folder, points=None) -> dict[str, np.ndarray]:
    """Each strategy's draws' thresholds over its point threshold (inf: stable in range);
    strategies whose point is stable in range have none.  ``points``: {strategy: rpm or
    None}; None: the shipped default's (:func:`default_thresholds`, computed once the
    draws are read)."""
    import pyarrow.parquet as pq
    path = Path(folder) / 'draws.parquet'
    if not path.exists():
        raise StudyError(f'{folder}: no draws.parquet (hgb-model posterior STUDY_DIR --out {folder} writes it)')
    try:
        table = pq.read_table(path)
    except (OSError, ValueError) as exc:
        raise StudyError(f'{path}: not a draws file of hgb-model posterior ({str(exc)[:120]})') from None
    missing = [f'threshold_{s}_rpm' for s in STRATEGIES if f'threshold_{s}_rpm' not in table.column_names]
    if missing:
        raise StudyError(f'{path}: no column {missing[0]}: not a draws file of hgb-model posterior')
    out = {}
    for s, p in _usable(points):
        v = np.array(table.column(f'threshold_{s}_rpm').to_pylist(), float)
        out[s] = np.where(np.isnan(v), np.inf, v) / p
    return out


def _usable(points) -> list[tuple[str, float]]:
    """(strategy, point threshold) of the strategies with a point threshold in range
    (``points`` None: the shipped default's, :func:`default_thresholds`)."""
    points = default_thresholds() if points is None else points
    return [(s, p) for s in STRATEGIES if (p := points.get(s)) is not None and math.isfinite(p) and p > 0]


def _factor(confidence: float, per: dict[str, float], samples: int, **source) -> tuple[float, dict]:
    """f, the smallest of the strategies' quantile / point and at most 1, and what it came from."""
    if not per:
        raise StudyError('no strategy has a point threshold in range: no factor follows from the posterior')
    factor = min([1.0] + list(per.values()))
    return factor, {'confidence': confidence, 'samples': samples, 'per_strategy': per, 'factor': factor,
                    'source': 'posterior', **source}


#: ``--posterior`` with no folder: the shipped posterior's summary (its thresholds' tails).
SHIPPED = 'shipped'


def posterior_factor(confidence: float, folder, points=None, made_from: dict | None = None) -> tuple[float, dict]:
    """(f, what it came from) at ``confidence`` from a posterior's draws and the point
    thresholds ``points`` (:func:`posterior_ratios`); ``folder`` :data:`SHIPPED`, a
    summary.json, or a folder with a summary.json and no draws: from the summary's
    thresholds' lower quantiles (:func:`tail_factor`; ``made_from``: the schedule's inputs,
    for which the shipped posterior must be the shipped files')."""
    if not 0.5 <= confidence < 1.0:
        raise StudyError(f'--confidence must be in [0.5, 1), got {confidence:g}')
    if folder == SHIPPED or Path(folder).is_file() or (Path(folder) / 'summary.json').is_file() and \
            not (Path(folder) / 'draws.parquet').exists():
        return tail_factor(confidence, folder, points, made_from)
    ratios = posterior_ratios(folder, points)
    per = {s: float(np.quantile(r, round(1.0 - confidence, 12), method='inverted_cdf')) for s, r in ratios.items()}
    return _factor(confidence, per, int(max((r.size for r in ratios.values()), default=0)), posterior=str(folder))


def tail_factor(confidence: float, where, points=None, made_from: dict | None = None) -> tuple[float, dict]:
    """The factor from a posterior summary's ``threshold_tails`` (the draws' lower quantiles
    at levels 0.01-0.50): the (1 - C) quantile over the point threshold, the quantile of
    the largest level at or below 1 - C (a lower quantile: the margin errs safe).  The same
    as :func:`posterior_factor` on the draws where 1 - C is a level.  The shipped summary
    (``where`` :data:`SHIPPED`) is read by :func:`.report.read_posterior`: only for the
    shipped files (``made_from``'s bearing and rotor; None: those)."""
    from .report import read_posterior
    if where == SHIPPED:
        summary, name = read_posterior(None, made_from or _shipped_inputs())
        if summary is None:
            raise StudyError(f'--posterior: {name}')
    else:
        summary, name = read_posterior(where, made_from or {})
    try:
        levels = [float(x) for x in summary['threshold_tails']['levels']]
        tails = summary['threshold_tails']['rpm']
        draws = int(summary['sampler']['draws'])
        assert all(len(tails[s]) == len(levels) for s in STRATEGIES)
    except (ValueError, KeyError, TypeError, AssertionError):
        raise StudyError(f'{name}: no threshold_tails (levels and rpm for a-e): a summary made before it kept '
                         'them (give its --out folder, with draws.parquet)') from None
    level = round(1.0 - confidence, 12)
    below = [k for k, x in enumerate(levels) if x <= level + 1e-12]
    if not below:
        raise StudyError(f'{name}: its thresholds\' quantiles start at {levels[0]:g}; --confidence {confidence:g} needs '
                         f'{level:g} (give the posterior\'s --out folder, with draws.parquet)')
    k = below[-1]
    per = {s: math.inf if tails[s][k] is None else float(tails[s][k]) / p for s, p in _usable(points)}
    return _factor(confidence, per, draws, posterior=name, quantile_level=levels[k])


def _shipped_inputs() -> dict:
    from hgb_model.files import file_record
    return {k: file_record(None, f'rig_{k}.yaml') for k in ('bearing', 'rotor')}


def default_thresholds(grid=None) -> dict[str, float | None]:
    """The shipped default's thresholds a-e (rpm; None: stable in range), as ``hgb-model
    stability`` finds them."""
    from hgb_model.rotor import THRESHOLD_RANGE_RPM, rig_system, threshold_fast
    out = {}
    for s in STRATEGIES:
        model, _ = rig_system(strategy=s, grid=grid, reduction=12)
        out[s] = threshold_fast(model, *THRESHOLD_RANGE_RPM).speed_rpm
    return out
