"""Calibration of the rig model's uncertain parameters to measured modes (ROS-free).

The paper leaves the bearing's clearance, its feed restrictors (discharge
coefficient, the pin's throttle, the pocket volume below the pin) and the ball
bearing's stiffness and damping open, and its own model misses the measured frequencies by about
13%.  ``calibrate`` fits chosen parameters by nonlinear least squares
(scipy.optimize.least_squares, in log-parameters) to a table of measured points
(injection pressure, speed, natural frequency, damping factor): residuals are the
relative frequency error and the damping-factor error (times a weight) of the
model mode nearest each measured frequency.  Uncertainties come from the
Jacobian at the optimum, cov = s^2 (J^T J)^-1 with s^2 the residual variance, and
the correlations cov_ij / (sigma_i sigma_j) say which parameters the data pin down
apart (|r| near 1: only a combination of the two is determined).
"""
from __future__ import annotations

import copy
import csv
import json
import io
from dataclasses import dataclass

import numpy as np
from scipy.optimize import OptimizeResult, least_squares

from hgb_core.modal import DEFAULT_MEASURED_MODE
from hgb_core.modal import measured_mode as pick_mode
from hgb_model.film import Bearing, BearingError, BearingModel, feed_pressures
from hgb_core.provenance import sha256_text
from hgb_model.files import FIT_TAG, file_record, read_text
from hgb_model.rotor import GasBearing, Rotor, RotorModel, gas_bearing_load

from .consistency import Sigma, chi_square, reference_points, residual_count
from .jacobian import BroydenJacobian

@dataclass(frozen=True)
class Parameter:
    """An open parameter of the rig model and where it lives: ``bearing`` (a key of
    the bearing file), ``orifices`` (a key of every orifice), ``ball`` (the rotor
    file's linear bearings, ``key`` for xx and yy)."""

    description: str
    unit: str
    bounds: tuple[float, float]          # physically admissible (the fit also stays within x/÷ 10 of its start)
    place: str                           # 'bearing', 'orifices' or 'ball'
    key: str
    start: float = 0.0                   # the fit's start where the file holds 0 (it works in log-parameters)


#: The one table of the open parameters: each one's mapping onto the model files.
TABLE = {
    'clearance': Parameter('gas bearing radial clearance', 'm', (5e-6, 100e-6), 'bearing', 'clearance'),
    'discharge_coefficient': Parameter('orifice discharge coefficient (orifice feed law)', '-',
                                       (0.05, 1.0), 'bearing', 'discharge_coefficient'),   # at most the ideal flow
    'pocket_volume': Parameter('gas volume between restrictor and film, every orifice', 'm^3',
                               (1e-11, 1e-7), 'orifices', 'pocket_volume', 1e-9),  # 100 mm^3: a 2 mm bore 32 mm deep
    'ball_stiffness': Parameter('ball bearing stiffness kxx = kyy', 'N/m', (1e5, 1e9), 'ball', 'k', 1e7),
    'ball_damping': Parameter('ball bearing damping cxx = cyy', 'N s/m', (0.1, 1e4), 'ball', 'c', 10.0),
    'feed_length': Parameter('feed pipe length of every orifice (paper, compressible feed laws)', 'm',
                             (1e-3, 1e4), 'orifices', 'feed_length'),
    'throttle_area': Parameter('effective area of a throttle in series with every curtain (orifice feed law)',
                               'm^2', (1e-10, 1e-5), 'orifices', 'throttle_area', 5e-8),  # up to ten bore areas
}
#: name -> (description, unit), and name -> admissible range: views of :data:`TABLE`
PARAMETERS = {k: (p.description, p.unit) for k, p in TABLE.items()}
PHYSICAL = {k: p.bounds for k, p in TABLE.items()}
#: the rig's open parameters that Tables 3-4 pin down, fitted together by default (the
#: curtain's C_d comes from the CFD, the pocket volume from the bore's geometry:
#: docs/fidelity.md)
DEFAULT_NAMES = ('clearance', 'throttle_area', 'ball_stiffness', 'ball_damping')


#: What a measured point may hold: (lowest, above the highest, why).
POINT_LIMITS = {'pressure_pa': (1e3, 1e7, ' (Pa, absolute)'), 'speed_rpm': (0.0, 80000.0, ' (rpm)'),
                'frequency_hz': (1e-3, 1e5, ' (Hz, > 0)'),
                'damping_factor': (0.0, 1.0, ': a fraction (0.12), not a percentage (12)')}
#: The most measured points a table may hold.
MAX_POINTS = 500


def read_points(path=None) -> list[dict]:
    """Measured points: pressure_pa, speed_rpm, frequency_hz and optionally damping_factor."""
    text, source = read_text(path, 'paper_tables34.csv', BearingError)
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith('#')]
    rows = list(csv.DictReader(io.StringIO('\n'.join(lines))))
    need = {'pressure_pa', 'speed_rpm', 'frequency_hz'}
    if not rows or not need <= set(rows[0]):
        raise BearingError(f'{source}: needs columns {", ".join(sorted(need))} (and optionally damping_factor)')
    if len(rows) > MAX_POINTS:
        raise BearingError(f'{source}: {len(rows)} points, more than the limit of {MAX_POINTS}')
    out = []
    for k, r in enumerate(rows, start=2):
        try:
            p = {key: float(r[key]) for key in r if key is not None and r[key] not in (None, '')}
        except (TypeError, ValueError):
            raise BearingError(f'{source}: line {k} holds a non-number') from None
        bad = [key for key, v in p.items() if not np.isfinite(v)]
        if bad:
            raise BearingError(f'{source}: line {k}: {", ".join(bad)} not finite')
        if not need <= set(p):
            raise BearingError(f'{source}: line {k} lacks {", ".join(sorted(need - set(p)))}')
        for key, (lo, hi, why) in POINT_LIMITS.items():
            if key in p and not lo <= p[key] < hi:
                raise BearingError(f'{source}: line {k}: {key} {p[key]:g} is outside [{lo:g}, {hi:g}){why}')
        out.append(p)
    return out


def base_inputs(rotor_file, bearing_file):
    bearing = Bearing.from_file(bearing_file)
    from hgb_model.rotor import load_yaml
    data, source = load_yaml(rotor_file, 'rig_rotor.yaml')
    return bearing, data, source


def build(values: dict, bearing: Bearing, rotor_data: dict, source: str, grid, injection_model: str, feed_spec,  # noqa: PLR0913 - keyword options of a public entry point, each documented
          f_max: float = 600.0, n_freq: int = 3, reduction: int | None = 12, coefficients: str = 'whirl',
          bearing_model: BearingModel | None = None):
    """The rotor-bearing model with parameter values applied; returns (RotorModel, BearingModel)."""
    b = bearing_with(values, bearing)
    bm = bearing_model or BearingModel(b, grid, injection_model)
    data = rotor_data_with(values, rotor_data)
    gas = GasBearing(bm, feed_pressures(b, feed_spec), gas_bearing_load(data, source), f_max=f_max, n_freq=n_freq,
                     coefficients=coefficients)
    rotor = Rotor.from_dict(data, source, gas_bearing=gas)
    return RotorModel(rotor, reduction=reduction), bm


def bearing_with(values: dict, bearing: Bearing) -> Bearing:
    """The bearing with the values of its parameters (:data:`TABLE`) applied."""
    b = bearing
    for name, v in values.items():
        p = TABLE[name]
        if p.place == 'bearing':
            b = b.with_(**{p.key: v})
        elif p.place == 'orifices':
            b = b.with_orifices(**{p.key: v})
    return b


def bearing_data_with(values: dict, bearing_data: dict) -> dict:
    """A copy of a bearing-file mapping with the values of its parameters."""
    data = copy.deepcopy(bearing_data)
    for name, v in values.items():
        p = TABLE[name]
        if p.place == 'bearing':
            data[p.key] = v
        elif p.place == 'orifices':
            for o in data.get('orifices') or []:
                o[p.key] = v
    return data


def rotor_data_with(values: dict, rotor_data: dict) -> dict:
    """A copy of a rotor-file mapping with the fitted ball-bearing stiffness (kxx = kyy)
    and damping (cxx = cyy) in its linear bearings."""
    data = copy.deepcopy(rotor_data)
    for name, v in values.items():
        p = TABLE[name]
        if p.place == 'ball':
            for b in data.get('bearings') or []:
                if b.get('type') != 'gas':
                    b[p.key + 'xx'] = b[p.key + 'yy'] = v
    return data


def initial_values(names, bearing: Bearing, rotor_data: dict) -> dict:
    """Each parameter's value in the files (its ``start`` where the file holds 0)."""
    v = {}
    lin = [x for x in rotor_data.get('bearings', []) if x.get('type') != 'gas']
    for n in names:
        p = TABLE[n]
        if p.place == 'bearing':
            value = getattr(bearing, p.key)
        elif p.place == 'orifices':
            value = getattr(bearing.orifices[0], p.key)
        else:
            value = float(lin[0][p.key + 'xx'])
        v[n] = float(value) or p.start
    return v


def predict(points, values, bearing, rotor_data, source, grid, injection_model, pattern, count=3,  # noqa: PLR0913 - keyword options of a public entry point, each documented
            measured_mode: str = DEFAULT_MEASURED_MODE):
    """The model mode each measured frequency stands for (``measured_mode``, the rule of
    hgb_core.modal.measured_mode: nearest, forward or backward): list of (frequency_hz,
    damping_factor, whirl, partner): partner is the nearest mode of the other whirl
    (the other member of a split pair) as (frequency_hz, damping_factor), or None."""
    out = []
    models = {}
    for p in points:
        spec = f'{pattern}@{p["pressure_pa"]}'
        if spec not in models:
            models[spec] = build(values, bearing, rotor_data, source, grid, injection_model, spec)[0]
        ms = models[spec].modes(p['speed_rpm'], count)
        m = pick_mode(ms, p['frequency_hz'], measured_mode)
        other = [q for q in ms if q.whirl != m.whirl]
        o = min(other, key=lambda q: abs(q.frequency_hz - m.frequency_hz)) if other else None
        out.append((m.frequency_hz, m.damping_factor, m.whirl,
                    None if o is None else (o.frequency_hz, o.damping_factor)))
    return out


def _chi_square(points, f, z, sigma) -> float | None:
    """The fit's chi-square (hgb_model.studies.consistency); None: no frequency scatter known."""
    try:
        return chi_square(points, f, z, sigma or Sigma())
    except ValueError:
        return None


class _Screened(Exception):
    """A refit given up (``calibrate``'s give_up)."""


def calibrate(points, names, rotor_file=None, bearing_file=None, grid=(48, 16), injection_model=None,  # noqa: PLR0913 - keyword options of a public entry point, each documented
              pattern='vertical', damping_weight=1.0, progress=None, max_nfev: int = 60,
              bearing: Bearing | None = None, rotor_data: dict | None = None,
              measured_mode: str = DEFAULT_MEASURED_MODE, sigma=None, xtol: float = 1e-6,
              reference: str = 'frequency_hz', jacobian: str = 'finite', ftol: float = 1e-8,
              baseline: bool = True, give_up: tuple[int, float] | None = None) -> dict:
    """Fit ``names`` to the measured ``points``; ``bearing``: the bearing to start
    from instead of ``bearing_file``'s (e.g. with --pocket-volume applied); ``rotor_data``
    the rotor-file mapping instead of ``rotor_file``'s; ``measured_mode`` the rule that
    pairs a measured frequency with a model mode (:func:`predict`).  ``sigma``: a
    :class:`Sigma` weighs each residual by its measurement's standard deviation (the
    fit minimises the chi-square, :func:`chi_square`); None: relative frequency error
    and damping error times ``damping_weight``.  ``reference``: the columns fitted to,
    ``frequency_hz`` (and ``damping_factor``), or ``mre_frequency_hz`` (and
    ``mre_damping_factor``): the paper's own model's predictions.  ``jacobian``:
    ``finite`` differences each iteration, or ``broyden`` updates between them
    (hgb_model.studies.jacobian: one evaluation an iteration); ``baseline``: also
    predict at the starting values (the ``default_*`` columns; NaN without).
    ``give_up`` (n, c): stop after n evaluations if no sum of squared residuals so far
    is below c (a study's screen: ``screened`` in the result, the best point so far)."""
    points = reference_points(points, reference)
    n_residuals = residual_count(points) if damping_weight > 0 else len(points)
    if n_residuals <= len(names):
        raise BearingError(f'{len(points)} measured points give {n_residuals} residuals for {len(names)} '
                           f'parameters ({", ".join(names)}): a fit needs more residuals than parameters '
                           'to say anything of their uncertainty')
    file_bearing, file_rotor, source = base_inputs(rotor_file, bearing_file)
    bearing = bearing or file_bearing
    rotor_data = file_rotor if rotor_data is None else rotor_data
    x0_values = initial_values(names, bearing, rotor_data)
    x0 = np.zeros(len(names))
    f_meas = np.array([p['frequency_hz'] for p in points])
    z_meas = np.array([p.get('damping_factor', np.nan) for p in points])
    use_z = np.isfinite(z_meas) & (damping_weight > 0)
    calls = [0]
    best: list = [np.inf, None, None]      # the lowest sum of squares so far, its x and residuals

    def values_of(x):
        return {n: x0_values[n] * float(np.exp(xi)) for n, xi in zip(names, x)}

    def residuals(x):
        calls[0] += 1
        if progress:
            progress(calls[0])
        try:
            pred = predict(points, values_of(x), bearing, rotor_data, source, grid, injection_model, pattern,
                           measured_mode=measured_mode)
        except BearingError:
            return np.full(len(points) + int(use_z.sum()), 10.0 if sigma is None else 1e3)  # outside the model's range
        f = np.array([q[0] for q in pred])
        z = np.array([q[1] for q in pred])
        r = sigma.residuals(points, f, z) if sigma is not None else \
            np.r_[(f - f_meas) / f_meas, damping_weight * (z - z_meas)[use_z]]
        if r @ r < best[0]:
            best[:] = [float(r @ r), np.array(x, float), r]
        if give_up and calls[0] >= give_up[0] and best[0] > give_up[1]:
            raise _Screened
        return r

    r0 = residuals(x0)
    lo = np.array([max(-np.log(10.0), np.log(PHYSICAL[n][0] / x0_values[n])) for n in names])
    hi = np.array([min(np.log(10.0), np.log(PHYSICAL[n][1] / x0_values[n])) for n in names])
    jac: dict = {}
    if jacobian == 'broyden':
        bj = BroydenJacobian(residuals)
        fun, jac = bj.fun, {'jac': bj.jac}
    else:
        fun = residuals
    screened = False
    try:
        res = least_squares(fun, np.clip(x0, lo + 1e-9, hi - 1e-9), bounds=(lo, hi), diff_step=1e-3, xtol=xtol,
                            ftol=ftol, max_nfev=max_nfev, **jac)
    except _Screened:
        screened = True
        res = OptimizeResult(x=best[1], fun=best[2], cost=best[0] / 2, success=False,
                             jac=np.full((r0.size, len(names)), np.nan),
                             message=f'screened: no chi-square below {give_up[1]:g} in {give_up[0]} evaluations')
    m, n = res.fun.size, len(names)
    dof = max(m - n, 1)
    s2 = 2 * res.cost / dof
    try:
        cov = s2 * np.linalg.inv(res.jac.T @ res.jac)
        sig = np.sqrt(np.clip(np.diag(cov), 0, None))
        corr = cov / np.outer(sig, sig)
    except np.linalg.LinAlgError:
        sig = np.full(n, np.inf)
        corr = np.full((n, n), np.nan)
    fitted = values_of(res.x)
    pred = predict(points, fitted, bearing, rotor_data, source, grid, injection_model, pattern,
                   measured_mode=measured_mode)
    pred0 = predict(points, x0_values, bearing, rotor_data, source, grid, injection_model, pattern,
                    measured_mode=measured_mode) if baseline else [(np.nan, np.nan)] * len(points)
    rows = []
    for p, q, q0 in zip(points, pred, pred0):
        rows.append({'pressure_pa': p['pressure_pa'], 'speed_rpm': p['speed_rpm'],
                     'frequency_hz': p['frequency_hz'], 'damping_factor': p.get('damping_factor'),
                     'model_frequency_hz': q[0], 'model_damping_factor': q[1], 'model_whirl': q[2],
                     'partner_frequency_hz': None if q[3] is None else q[3][0],
                     'partner_damping_factor': None if q[3] is None else q[3][1],
                     'default_frequency_hz': q0[0], 'default_damping_factor': q0[1]})
    f_fit = np.array([r['model_frequency_hz'] for r in rows])
    z_fit = np.array([r['model_damping_factor'] for r in rows])
    return {
        'parameters': {k: {'initial': x0_values[k], 'fitted': fitted[k], 'std': fitted[k] * sig[i],
                           'unit': PARAMETERS[k][1], 'description': PARAMETERS[k][0]}
                       for i, k in enumerate(names)},
        'correlation': {'names': list(names), 'matrix': corr.tolist()},
        'mean_frequency_error': float(np.mean(np.abs(f_fit - f_meas) / f_meas)),
        'mean_damping_error': float(np.nanmean(np.abs(z_fit - z_meas))) if use_z.any() else None,
        'rms_residual_initial': float(np.sqrt(np.mean(r0 ** 2))),
        'rms_residual_fitted': float(np.sqrt(np.mean(res.fun ** 2))),
        'points': rows, 'evaluations': calls[0], 'success': bool(res.success), 'message': res.message,
        'degrees_of_freedom': m - n, 'uncertainty': '1 sigma from the Jacobian at the optimum',
        'pattern': pattern, 'injection_model': injection_model, 'grid': f'{grid[0]}x{grid[1]}',
        'measured_mode': measured_mode, 'reference': reference, 'screened': screened,
        'chi_square': _chi_square(points, f_fit, z_fit, sigma),
    }


def format_fit(fit: dict) -> str:
    lines = [f'calibration ({fit["evaluations"]} model evaluations, {fit["message"]})',
             '  +- is one standard deviation from the Jacobian at the optimum, cov = s^2 (J^T J)^-1, '
             f'with s^2 the residual variance over {fit.get("degrees_of_freedom", "?")} degrees of freedom']
    for k, p in fit['parameters'].items():
        lines.append(f'  {k:22s} {p["initial"]:.4g} -> {p["fitted"]:.4g} +- {p["std"]:.2g} {p["unit"]}')
    names, corr = fit['correlation']['names'], fit['correlation']['matrix']
    if len(names) > 1:
        lines.append('  correlations (|r| near 1: only a combination of the two is determined)')
        for i, a in enumerate(names):
            lines.append(f'    {a:22s} ' + ' '.join(f'{corr[i][j]:+6.2f}' for j in range(len(names))))
    lines.append(f'  rms residual {fit["rms_residual_initial"]:.4f} -> {fit["rms_residual_fitted"]:.4f}')
    lines.append(f'  {"kPa":>6s} {"rpm":>6s} {"f meas":>7s} {"f fit":>7s} {"f dflt":>7s} {"z meas":>7s} '
                 f'{"z fit":>7s} {"z dflt":>7s}  matched mode')
    for r in fit['points']:
        z = r['damping_factor']
        lines.append(f'  {r["pressure_pa"] / 1e3:6.1f} {r["speed_rpm"]:6.0f} {r["frequency_hz"]:7.1f} '
                     f'{r["model_frequency_hz"]:7.1f} {r["default_frequency_hz"]:7.1f} '
                     f'{(z if z is not None else float("nan")):7.3f} {r["model_damping_factor"]:7.3f} '
                     f'{r["default_damping_factor"]:7.3f}  {r["model_whirl"]} ({fit.get("measured_mode", "nearest")})')
    return '\n'.join(lines)


def write_calibrated(fit: dict, folder, bearing_file=None, rotor_file=None, fixed: dict | None = None,
                     table=None) -> list[str]:
    """The bearing and rotor files with the fitted values (and the ``fixed`` ones the
    fit started from, e.g. --pocket-volume), for model_node's ``bearing_file`` and
    ``rotor_file`` parameters (and every hgb-model command).  Both carry the fit's id
    (``# hgb-fit: ID``: a rotor and a bearing of different fits get a warning) and
    the table of measured points it was fitted to, with its SHA-256; ``fit.json``
    beside them keeps the fit's values, 1-sigma and correlations (hgb-model uncertainty)."""
    import yaml
    from pathlib import Path

    from hgb_model.files import read_yaml
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    values = {**(fixed or {}), **{k: v['fitted'] for k, v in fit['parameters'].items()}}
    tab = file_record(table, 'paper_tables34.csv', BearingError)
    bearing, bsrc = read_yaml(bearing_file, 'rig_bearing.yaml', BearingError)
    rotor, rsrc = read_yaml(rotor_file, 'rig_rotor.yaml', BearingError)
    bearing = bearing_data_with(values, bearing)
    rotor = rotor_data_with(values, rotor)
    head = ['# Calibrated by hgb-model calibrate: ' + ', '.join(
        f'{k} = {v["fitted"]:.6g} +- {v["std"]:.2g} {v["unit"]}' for k, v in fit['parameters'].items()),
        f'# rms residual {fit["rms_residual_initial"]:.4f} -> {fit["rms_residual_fitted"]:.4f}; '
        f'from {{src}} (see its comments for where the other numbers come from)',
        f'# fitted to {tab["path"]} (sha256 {tab["sha256"]}), {len(fit["points"])} points, {fit.get("reference")}',
        FIT_TAG + sha256_text(json.dumps({k: v['fitted'] for k, v in fit['parameters'].items()}, sort_keys=True)
                              + tab['sha256'])[:16]]
    files = []
    for name, data, src in (('bearing.yaml', bearing, bsrc), ('rotor.yaml', rotor, rsrc)):
        path = out / name
        path.write_text('\n'.join(h.format(src=src) for h in head) + '\n'
                        + yaml.safe_dump(data, sort_keys=False, default_flow_style=None))
        files.append(str(path))
    # the fit itself, for hgb-model uncertainty: values, 1-sigma, correlations, the table's hash
    (out / 'fit.json').write_text(json.dumps({**{k: fit[k] for k in ('parameters', 'correlation', 'grid',
                                                                       'pattern', 'degrees_of_freedom')
                                                 if k in fit}, 'table': tab}, indent=1, default=str) + '\n')
    files.append(str(out / 'fit.json'))
    return files
