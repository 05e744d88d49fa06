"""The paper's three conclusions over a study's consistent region (ROS-free): how
often each holds among the points consistent with Tables 3-4, with its sampling
error; the consistent point nearest the paper's ranking; the parameters the
thresholds depend on most; and how far a future rig measurement would shrink the
region.  ``hgb-model verdicts RESULTS.parquet`` prints it (docs/fidelity.md).

A future measurement's effect is estimated from the study itself: each consistent
point in turn is taken as the truth, the measurement's residuals
((m_i - m_truth) / sigma_m, for every quantity it reads) are added to every
consistent point's chi-square, and the points still within the 95 % limit (with
as many more degrees of freedom) are the region that measurement would leave.  The
refitted clearance and ball bearing of each point are kept (a refit with the new
residuals would move them a little, which this does not follow).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hgb_core.paper import TABLE5

from .consistency import limit

CONCLUSIONS = ('i', 'ii', 'iii')


@dataclass(frozen=True)
class Measurement:
    """A future measurement: the study columns it reads and each one's standard
    deviation, absolute plus relative to the value."""

    name: str
    columns: tuple[str, ...]
    absolute: tuple[float, ...]
    relative: tuple[float, ...]
    accuracy: str


#: The candidates of the issue, at accuracies a rig would have.  A run-up that meets
#: no onset in the study's range reads "stable" (the range's top, 1.05 x).
MEASUREMENTS = (
    Measurement('pocket pressure tap', ('pocket_pressure_pa_400', 'pocket_pressure_pa_800'), (2.5e3, 2.5e3),
                (0.0, 0.0), 'orifice 2\'s pocket at 400 and 800.5 kPa, 4000 rpm; +-2.5 kPa (0.25 % of 10 bar)'),
    Measurement('flow meter on one injector', ('injector_flow_kg_s_400', 'injector_flow_kg_s_800'), (0.0, 0.0),
                (0.02, 0.02), 'orifice 2\'s mass flow at 400 and 800.5 kPa, 4000 rpm; 2 % of reading'),
    Measurement('metrology of L and V', ('length_to_diameter', 'orifices.axial_fraction', 'orifices.pocket_volume',
                                         'orifices.dead_volume'), (0.0025, 0.0025, 0.0, 1e-8), (0.0, 0.0, 0.1, 0.1),
                'L and the orifices\' position to 0.1 mm, the pocket and dead volumes to 10 % (+-0.01 cm^3)'),
    Measurement('run-up of c and e towards onset', ('threshold_c_rpm', 'threshold_e_rpm'), (0.0, 0.0),
                (0.03, 0.03), 'each onset to 3 % (hgb-campaign\'s run-ups find the twin\'s within 2 %)'),
)


def wilson(k: int, n: int) -> tuple[float, float]:
    """The Wilson 95 % interval of a proportion k / n (scipy's ``binomtest``); NaN for n 0."""
    if n == 0:
        return (math.nan, math.nan)
    from scipy.stats import binomtest
    ci = binomtest(int(k), int(n)).proportion_ci(0.95, method='wilson')
    return (float(ci.low), float(ci.high))


#: A probability whose 95 % interval reaches further than this either side of it rests
#: on a small sample: the tools say so in their text and JSON.
SMALL_SAMPLE = 0.2
#: A quantile from fewer draws than this beyond it (n (1 - C) for confidence C) is said
#: to rest on a small sample.
TAIL_DRAWS = 10


def probability(k: int, n: int) -> dict:
    """k of n as a probability: ``p``, its Wilson ``interval_95``, ``n`` and ``small_sample``
    (the interval wider than :data:`SMALL_SAMPLE` either side, or no sample)."""
    lo, hi = wilson(k, n)
    return {'p': k / n if n else math.nan, 'interval_95': (lo, hi), 'n': n,
            'small_sample': not n or (hi - lo) / 2 > SMALL_SAMPLE}


def small_sample_warning(what: str, k: int, n: int) -> str | None:
    """The warning for a probability of k in n on a small sample (None if it is not)."""
    v = probability(k, n)
    if not v['small_sample']:
        return None
    if not n:
        return f'{what}: no sample to judge it on'
    lo, hi = v['interval_95']
    return (f'{what}: P = {v["p"]:.2f} from {n} samples, 95 % {lo:.2f}-{hi:.2f}: a small sample (the interval is '
            f'wider than +-{SMALL_SAMPLE}); more samples are needed to decide it')


def draw_probabilities(conclusions: dict, n: int) -> tuple[dict, list[str]]:
    """Each conclusion's probability over ``n`` draws ({name: p or None}) as
    :func:`probability` (its count k = p n), and the small-sample warnings."""
    probs, warns = {}, []
    for c, p in conclusions.items():
        if p is None:
            probs[c] = {'p': None, 'interval_95': None, 'n': n, 'small_sample': True}
            warns.append(f'conclusion {c}: no draw computed it')
            continue
        k = round(p * n)
        probs[c] = probability(k, n)
        if (w := small_sample_warning(f'conclusion {c}', k, n)):
            warns.append(w)
    return probs, warns


def tail_warning(what: str, confidence: float, n: int) -> str | None:
    """The warning for a (1 - confidence) quantile of n draws with fewer than
    :data:`TAIL_DRAWS` beyond it (None if there are enough)."""
    beyond = n * (1.0 - confidence)
    if beyond >= TAIL_DRAWS:
        return None
    return (f'{what}: the {1 - confidence:.0%} quantile of {n} draws ({beyond:.1f} beyond it, fewer than '
            f'{TAIL_DRAWS}): a small sample; its factor is not a {confidence:.0%} confidence')


def numeric(rows, parameters) -> list[str]:
    """The parameters with numbers for values (not the measured-mode rule)."""
    return [p for p in parameters if all(not isinstance(r.get(p), str) for r in rows)]


def stable_as(thresholds, top: float) -> np.ndarray:
    """Thresholds (rpm) with a point stable in range (NaN) at 1.05 x ``top``, the
    range's top: above every threshold found."""
    v = np.asarray(thresholds, float)
    return np.where(np.isnan(v), 1.05 * top, v)


def sensitivity(rows, parameters, strategies) -> dict[str, dict[str, float]]:
    """{threshold_S_rpm: {parameter: Spearman rho}} over the rows computed (a point
    stable in range ranks above every threshold found; NaN where undefined)."""
    from scipy.stats import spearmanr
    ok = [r for r in rows if r['status'] == 'ok']
    parameters = numeric(ok, parameters)
    out = {}
    for s in strategies:
        key = f'threshold_{s}_rpm'
        y = np.array([r[key] for r in ok], float)
        y = stable_as(y, np.nanmax(y) if np.isfinite(y).any() else 0.0)
        out[key] = {}
        for p in parameters:
            x = np.array([r[p] for r in ok], float)
            rho = spearmanr(x, y).statistic if len(ok) > 2 and np.ptp(x) > 0 and np.ptp(y) > 0 else np.nan
            out[key][p] = float(rho)
    return out


def _column(rows, key, top):
    v = np.array([r.get(key, math.nan) for r in rows], float)
    return stable_as(v, top) if key.startswith('threshold_') else v


def _distance(row, top) -> float:
    """How far a point's thresholds are from Table 5 (rms of the log ratios; stable:
    1.05 x the range's top)."""
    v = stable_as([row[f'threshold_{s}_rpm'] for s in TABLE5], top)
    return float(np.sqrt(np.mean(np.log(v / np.array([TABLE5[s] for s in TABLE5], float)) ** 2)))


def summarize(rows, parameters, points, fitted: int, top: float = 40000.0) -> dict:
    """The verdicts of a study's rows (:func:`hgb_model.studies.engine.read_results`);
    ``points`` the measured table the consistency was judged on, ``fitted`` the
    number of parameters refitted at each point, ``top`` the range's top (rpm)."""
    ok = [r for r in rows if r['status'] == 'ok']
    cons = [r for r in ok if r.get('consistent') is True]
    out: dict = {'points': len(rows), 'ok': len(ok), 'failed': len(rows) - len(ok),
                 'screened': sum(r.get('screened') is True for r in ok), 'consistent': len(cons),
                 'failures': {}, 'conclusions': {}, 'by_measured_mode': {}}
    for r in rows:
        if r['status'] != 'ok':
            reason = r['status'].split(':', 2)[-1].strip().strip("'")[:90]
            out['failures'][reason] = out['failures'].get(reason, 0) + 1
    out['warnings'] = []
    for c in CONCLUSIONS:
        k = sum(r[f'conclusion_{c}'] is True for r in cons)
        v = probability(k, len(cons))
        out['conclusions'][c] = {'holds': k, 'of': len(cons), 'probability': v['p'], 'interval_95': v['interval_95'],
                                 'small_sample': v['small_sample']}
        if (w := small_sample_warning(f'conclusion {c}', k, len(cons))):
            out['warnings'].append(w)
    out['all_three'] = sum(all(r[f'conclusion_{c}'] is True for c in CONCLUSIONS) for r in cons)
    for rule in sorted({str(r.get('measured_mode')) for r in ok}):
        sub = [r for r in cons if str(r.get('measured_mode')) == rule]
        out['by_measured_mode'][rule] = {'consistent': len(sub), 'of': sum(str(r.get('measured_mode')) == rule
                                                                           for r in ok),
                                         **{c: (sum(r[f'conclusion_{c}'] is True for r in sub) / len(sub)
                                                if sub else math.nan) for c in CONCLUSIONS}}
    if not cons:
        return out
    best = max(cons, key=lambda r: (sum(r[f'conclusion_{c}'] is True for c in CONCLUSIONS), -_distance(r, top)))
    out['nearest_paper'] = {**{k: best[k] for k in best if k != 'seconds'}, 'log_distance': _distance(best, top)}
    num = numeric(cons, parameters)
    rho = sensitivity(cons, num, TABLE5)
    sens = {s: rho[f'threshold_{s}_rpm'] for s in TABLE5}
    out['sensitivity'] = sens
    score = {p: float(np.mean(v)) if (v := [abs(sens[s][p]) for s in TABLE5 if not math.isnan(sens[s][p])])
             else 0.0 for p in num}
    out['influence'] = score
    # the maps' axes: the two continuous parameters of most influence (a two-valued one is said apart)
    cont = [p for p in num if len({r[p] for r in cons}) > 2]
    out['most_influential'] = sorted(cont, key=lambda p: -score[p])[:2]
    out['measurements'] = [measurement_effect(m, cons, points, fitted, top) for m in MEASUREMENTS]
    return out


def measurement_effect(m: Measurement, cons, points, fitted: int, top: float) -> dict:
    """The region a measurement would leave, and how decided each conclusion would
    then be (1: every truth leaves a region where it holds everywhere or nowhere)."""
    X = np.column_stack([_column(cons, c, top) for c in m.columns])
    chi = np.array([r['chi_square'] for r in cons], float)
    lim = limit(points, fitted - len(m.columns))          # as many more degrees of freedom as it reads
    held = {c: np.array([r[f'conclusion_{c}'] is True for r in cons], float) for c in CONCLUSIONS}
    fractions, decided = [], {c: [] for c in CONCLUSIONS}
    for j in range(len(cons)):
        sigma = np.array(m.absolute) + np.array(m.relative) * np.abs(X[j])
        extra = np.sum(((X - X[j]) / np.where(sigma > 0, sigma, np.inf)) ** 2, axis=1)
        keep = chi + extra <= lim
        keep[j] = True
        fractions.append(keep.mean())
        for c in CONCLUSIONS:
            p = held[c][keep].mean()
            decided[c].append(abs(2 * p - 1))
    base = {c: abs(2 * held[c].mean() - 1) for c in CONCLUSIONS}
    return {'name': m.name, 'accuracy': m.accuracy, 'region_left': float(np.mean(fractions)),
            'decided': {c: float(np.mean(v)) for c, v in decided.items()}, 'decided_now': base}


def format_summary(s: dict) -> str:
    lines = [f'{s["points"]} points: {s["ok"]} computed ({s["screened"]} screened out by the refit\'s screen), '
             f'{s["failed"]} failed, {s["consistent"]} consistent with Tables 3-4']
    for reason, n in s['failures'].items():
        lines.append(f'  failed ({n}): {reason}')
    for c, v in s['conclusions'].items():
        lo, hi = v['interval_95']
        lines.append(f'  conclusion {c:3s} holds at {v["holds"]} of {v["of"]}: P = {v["probability"]:.2f} '
                     f'(95 % {lo:.2f}-{hi:.2f})')
    lines.append(f'  all three at {s.get("all_three", 0)} of {s["consistent"]}')
    lines += [f'  warning: {w}' for w in s.get('warnings', ())]
    for rule, v in s['by_measured_mode'].items():
        lines.append(f'  measured mode {rule}: {v["consistent"]} of {v["of"]} consistent; P(i, ii, iii) = '
                     + ', '.join('-' if math.isnan(v[c]) else f'{v[c]:.2f}' for c in CONCLUSIONS))
    if 'nearest_paper' in s:
        b = s['nearest_paper']
        lines.append(f'  nearest the paper\'s ranking: point {b["point"]} (' + ', '.join(
            f'{s_}: {"stable" if math.isnan(b[f"threshold_{s_}_rpm"]) else round(b[f"threshold_{s_}_rpm"])}'
            for s_ in TABLE5) + ')')
        lines.append('  influence on the thresholds (mean |Spearman rho| over a-e): ' + ', '.join(
            f'{p} {v:.2f}' for p, v in sorted(s['influence'].items(), key=lambda kv: -kv[1])))
        lines.append(f'  the maps\' axes: {", ".join(s["most_influential"])}')
        for m in s['measurements']:
            lines.append(f'  {m["name"]}: leaves {m["region_left"]:.0%} of the region; decides i, ii, iii to '
                         + ', '.join(f'{m["decided"][c]:.2f}' for c in CONCLUSIONS)
                         + ' (now ' + ', '.join(f'{m["decided_now"][c]:.2f}' for c in CONCLUSIONS) + ')')
    return '\n'.join(lines)


__all__ = ['Measurement', 'MEASUREMENTS', 'wilson', 'probability', 'small_sample_warning', 'tail_warning', 'draw_probabilities', 'numeric', 'sensitivity', 'summarize', 'measurement_effect', 'format_summary']
