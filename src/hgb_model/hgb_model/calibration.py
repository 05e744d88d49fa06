"""Calibration of the rig model's uncertain parameters to measured modes (ROS-free).

The seed leaves the bearing's clearance and feed restriction and the ball
bearing's stiffness open, and its own model misses the measured frequencies by
about 13%.  ``calibrate`` fits chosen parameters by nonlinear least squares
(scipy.optimize.least_squares, in log-parameters) to a table of measured points
(injection pressure, speed, natural frequency, damping factor): residuals are the
relative frequency error and the damping-factor error (times a weight) of the
model mode nearest each measured frequency.  Uncertainties come from the
Jacobian at the optimum, cov = s^2 (J^T J)^-1 with s^2 the residual variance.
"""
from __future__ import annotations

import copy
import csv
import io
from dataclasses import replace

import numpy as np
from scipy.optimize import least_squares

from .bearing import Bearing, BearingError, BearingModel, feed_pressures
from .files import read_text
from .rotor import Rotor, RotorModel
from .system import GasBearing

#: name -> (description, unit)
PARAMETERS = {
    'clearance': ('gas bearing radial clearance', 'm'),
    'feed_length': ('effective feed length of every orifice', 'm'),
    'ball_stiffness': ('ball bearing stiffness kxx = kyy', 'N/m'),
    'discharge_coefficient': ('orifice discharge coefficient (orifice feed model)', '-'),
}


def read_points(path=None) -> list[dict]:
    """Measured points: pressure_pa, speed_rpm, frequency_hz and optionally damping_factor."""
    text, source = read_text(path, 'paper_tables34.csv', BearingError)
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith('#')]
    rows = list(csv.DictReader(io.StringIO('\n'.join(lines))))
    need = {'pressure_pa', 'speed_rpm', 'frequency_hz'}
    if not rows or not need <= set(rows[0]):
        raise BearingError(f'{source}: needs columns {", ".join(sorted(need))} (and optionally damping_factor)')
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
        if p['frequency_hz'] <= 0 or p['speed_rpm'] < 0 or p['pressure_pa'] <= 0:
            raise BearingError(f'{source}: line {k}: need frequency_hz > 0, speed_rpm >= 0, pressure_pa > 0')
        out.append(p)
    return out


def _base(rotor_file, bearing_file):
    bearing = Bearing.from_file(bearing_file)
    from .rotor import load_yaml
    data, source = load_yaml(rotor_file, 'rig_rotor.yaml')
    return bearing, data, source


def build(values: dict, bearing: Bearing, rotor_data: dict, source: str, grid, injection_model: str, feed_spec,
          f_max: float = 600.0, n_freq: int = 13, reduction: int | None = 12):
    """The rotor-bearing model with parameter values applied; returns (RotorModel, BearingModel)."""
    b = bearing
    if 'clearance' in values:
        b = b.with_(clearance=values['clearance'])
    if 'feed_length' in values:
        b = b.with_(orifices=tuple(replace(o, feed_length=values['feed_length']) for o in b.orifices))
    if 'discharge_coefficient' in values:
        b = b.with_(discharge_coefficient=values['discharge_coefficient'])
    bm = BearingModel(b, grid, injection_model)
    gas = GasBearing(bm, feed_pressures(b, feed_spec), f_max=f_max, n_freq=n_freq)
    rotor = Rotor.from_dict(rotor_data_with(values, rotor_data), source, gas_bearing=gas)
    return RotorModel(rotor, reduction=reduction), bm


def rotor_data_with(values: dict, rotor_data: dict) -> dict:
    """A copy of a rotor-file mapping with the fitted ball-bearing stiffness (kxx = kyy)
    in its linear bearings."""
    data = copy.deepcopy(rotor_data)
    if 'ball_stiffness' in values:
        for b in data.get('bearings') or []:
            if b.get('type') != 'gas':
                b['kxx'] = b['kyy'] = values['ball_stiffness']
    return data


def initial_values(names, bearing: Bearing, rotor_data: dict) -> dict:
    v = {}
    for n in names:
        if n == 'clearance':
            v[n] = bearing.clearance
        elif n == 'feed_length':
            v[n] = bearing.orifices[0].feed_length
        elif n == 'discharge_coefficient':
            v[n] = bearing.discharge_coefficient
        elif n == 'ball_stiffness':
            lin = [x for x in rotor_data.get('bearings', []) if x.get('type') != 'gas']
            v[n] = float(lin[0]['kxx'])
    return v


def predict(points, values, bearing, rotor_data, source, grid, injection_model, pattern, count=3):
    """Model mode nearest each measured frequency: list of (frequency_hz, damping_factor, whirl)."""
    out = []
    models = {}
    for p in points:
        spec = f'{pattern}@{p["pressure_pa"]}'
        if spec not in models:
            models[spec] = build(values, bearing, rotor_data, source, grid, injection_model, spec)[0]
        ms = models[spec].modes(p['speed_rpm'], count)
        m = min(ms, key=lambda m: abs(m.frequency_hz - p['frequency_hz']))
        out.append((m.frequency_hz, m.damping_factor, m.whirl))
    return out


def calibrate(points, names, rotor_file=None, bearing_file=None, grid=(48, 16), injection_model='paper',
              pattern='vertical', damping_weight=1.0, progress=None) -> dict:
    bearing, rotor_data, source = _base(rotor_file, bearing_file)
    x0_values = initial_values(names, bearing, rotor_data)
    x0 = np.zeros(len(names))
    f_meas = np.array([p['frequency_hz'] for p in points])
    z_meas = np.array([p.get('damping_factor', np.nan) for p in points])
    use_z = np.isfinite(z_meas) & (damping_weight > 0)
    calls = [0]

    def values_of(x):
        return {n: x0_values[n] * float(np.exp(xi)) for n, xi in zip(names, x)}

    def residuals(x):
        calls[0] += 1
        if progress:
            progress(calls[0])
        try:
            pred = predict(points, values_of(x), bearing, rotor_data, source, grid, injection_model, pattern)
        except BearingError:
            return np.full(len(points) + int(use_z.sum()), 10.0)      # outside the model's range
        f = np.array([q[0] for q in pred])
        z = np.array([q[1] for q in pred])
        return np.r_[(f - f_meas) / f_meas, damping_weight * (z - z_meas)[use_z]]

    r0 = residuals(x0)
    res = least_squares(residuals, x0, bounds=(-np.log(10.0), np.log(10.0)), diff_step=1e-3, xtol=1e-6,
                        ftol=1e-8, max_nfev=60)
    m, n = res.fun.size, len(names)
    dof = max(m - n, 1)
    s2 = 2 * res.cost / dof
    try:
        cov = s2 * np.linalg.inv(res.jac.T @ res.jac)
        sig = np.sqrt(np.clip(np.diag(cov), 0, None))
    except np.linalg.LinAlgError:
        sig = np.full(n, np.inf)
    fitted = values_of(res.x)
    pred = predict(points, fitted, bearing, rotor_data, source, grid, injection_model, pattern)
    pred0 = predict(points, x0_values, bearing, rotor_data, source, grid, injection_model, pattern)
    rows = []
    for p, q, q0 in zip(points, pred, pred0):
        rows.append({'pressure_pa': p['pressure_pa'], 'speed_rpm': p['speed_rpm'],
                     'frequency_hz': p['frequency_hz'], 'damping_factor': p.get('damping_factor'),
                     'model_frequency_hz': q[0], 'model_damping_factor': q[1], 'model_whirl': q[2],
                     'default_frequency_hz': q0[0], 'default_damping_factor': q0[1]})
    return {
        'parameters': {k: {'initial': x0_values[k], 'fitted': fitted[k], 'std': fitted[k] * sig[i],
                           'unit': PARAMETERS[k][1], 'description': PARAMETERS[k][0]}
                       for i, k in enumerate(names)},
        'rms_residual_initial': float(np.sqrt(np.mean(r0 ** 2))),
        'rms_residual_fitted': float(np.sqrt(np.mean(res.fun ** 2))),
        'points': rows, 'evaluations': calls[0], 'success': bool(res.success), 'message': res.message,
        'pattern': pattern, 'injection_model': injection_model, 'grid': f'{grid[0]}x{grid[1]}',
    }


def format_fit(fit: dict) -> str:
    lines = [f'calibration ({fit["evaluations"]} model evaluations, {fit["message"]})']
    for k, p in fit['parameters'].items():
        lines.append(f'  {k:22s} {p["initial"]:.4g} -> {p["fitted"]:.4g} +- {p["std"]:.2g} {p["unit"]}')
    lines.append(f'  rms residual {fit["rms_residual_initial"]:.4f} -> {fit["rms_residual_fitted"]:.4f}')
    lines.append(f'  {"kPa":>6s} {"rpm":>6s} {"f meas":>7s} {"f fit":>7s} {"f dflt":>7s} {"z meas":>7s} '
                 f'{"z fit":>7s} {"z dflt":>7s}')
    for r in fit['points']:
        z = r['damping_factor']
        lines.append(f'  {r["pressure_pa"] / 1e3:6.1f} {r["speed_rpm"]:6.0f} {r["frequency_hz"]:7.1f} '
                     f'{r["model_frequency_hz"]:7.1f} {r["default_frequency_hz"]:7.1f} '
                     f'{(z if z is not None else float("nan")):7.3f} {r["model_damping_factor"]:7.3f} '
                     f'{r["default_damping_factor"]:7.3f}')
    return '\n'.join(lines)


def write_calibrated(fit: dict, folder, bearing_file=None, rotor_file=None) -> list[str]:
    """The bearing and rotor files with the fitted values, for model_node's
    ``bearing_file`` and ``rotor_file`` parameters (and every hgb-model command)."""
    import yaml
    from pathlib import Path

    from .files import read_yaml
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    values = {k: v['fitted'] for k, v in fit['parameters'].items()}
    bearing, bsrc = read_yaml(bearing_file, 'rig_bearing.yaml', BearingError)
    rotor, rsrc = read_yaml(rotor_file, 'rig_rotor.yaml', BearingError)
    if 'clearance' in values:
        bearing['clearance'] = values['clearance']
    if 'discharge_coefficient' in values:
        bearing['discharge_coefficient'] = values['discharge_coefficient']
    if 'feed_length' in values:
        for o in bearing.get('orifices') or []:
            o['feed_length'] = values['feed_length']
    rotor = rotor_data_with(values, rotor)
    head = ['# Calibrated by hgb-model calibrate: ' + ', '.join(
        f'{k} = {v["fitted"]:.6g} +- {v["std"]:.2g} {v["unit"]}' for k, v in fit['parameters'].items()),
        f'# rms residual {fit["rms_residual_initial"]:.4f} -> {fit["rms_residual_fitted"]:.4f}; '
        f'from {{src}} (see its comments for where the other numbers come from)']
    files = []
    for name, data, src in (('bearing.yaml', bearing, bsrc), ('rotor.yaml', rotor, rsrc)):
        path = out / name
        path.write_text('\n'.join(h.format(src=src) for h in head) + '\n'
                        + yaml.safe_dump(data, sort_keys=False, default_flow_style=None))
        files.append(str(path))
    return files
