"""Design studies of the rig model (ROS-free): a study file names parameters of the
bearing and rotor files, a design over them (a full grid, a Latin hypercube or a
Sobol sample) and what to compute at each point; :func:`evaluate` computes one
point, the same way ``hgb-model stability`` and ``calibrate`` do, so a study's row
is what those commands give on files that carry the point's values.

A study file (YAML)::

    grid: 48x16                  # the Reynolds grid of every evaluation
    design: grid                 # or {lhs: 200, seed: 1} or {sobol: 256, seed: 1}
    parameters:
      orifices.pocket_volume: {values: [1.0e-9, 3.0e-9, 1.0e-8]}
      orifices.throttle_area: {range: [3.0e-8, 1.0e-7], n: 4}     # log: true for log spacing
      rotor.ball_stiffness: {range: [1.0e6, 5.0e6], n: 3}
    refit: [clearance, ball_stiffness, ball_damping]             # optional, refitted to Tables 3-4
    strategies: [a, b, c, d, e]
    speeds: 2000:40000:250       # the threshold's search range (its ends; scan + Brent)
    least_damping_at: 10000      # optional: each strategy's least damping factor at this speed (rpm)
    bearing: FILE                # optional: the bearing file the values are applied to (default: the rig's)
    rotor: FILE                  # optional: the rotor file (default: the rig's)

Parameter names: any key of the bearing file (``clearance``, ``length``,
``supply_pressure``, ...), ``orifices.KEY`` for every orifice, ``orifices.N.KEY``
for orifice N (from 1), ``rotor.ball_stiffness`` and ``rotor.ball_damping`` (the
ball bearing's kxx = kyy and cxx = cyy), and ``rotor.PATH`` into the rotor file
(``rotor.material.E``, ``rotor.discs.1.mass``: list items from 1).
"""
from __future__ import annotations

import copy
import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hgb_core.errors import ModelError
from hgb_core.inputs import load_yaml, quote
from hgb_model.files import read_yaml
from hgb_model.film import Bearing, BearingError, BearingModel, parse_grid, speed_range
from hgb_model.rotor import RotorError, Rotor, rig_system, threshold_fast

from .calibration import PARAMETERS as CAL_PARAMETERS
from .calibration import bearing_with, calibrate, predict, read_points, rotor_data_with
from .report import conclusions

#: The most points a study may hold.
MAX_POINTS = 100_000
STRATEGIES = ('a', 'b', 'c', 'd', 'e')
FIELDS = {'grid', 'design', 'parameters', 'refit', 'strategies', 'speeds', 'least_damping_at', 'bearing', 'rotor',
          'count'}


class StudyError(ModelError):
    """A study file that cannot run; the message names the problem."""


@dataclass
class Study:
    """A parsed study: the points (parameter name -> value, in design order) and what
    to compute at each."""

    parameters: list[str]
    points: list[dict[str, float]]
    grid: tuple[int, int]
    strategies: list[str]
    speeds: tuple[float, float]
    refit: list[str] = field(default_factory=list)
    least_damping_at: float | None = None
    bearing: str | None = None
    rotor: str | None = None
    count: int = 6
    spec: dict = field(default_factory=dict)

    @property
    def digest(self) -> str:
        """A hash of what the study computes: a restart must be the same study."""
        return hashlib.sha256(json.dumps(self.spec, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _number(v: Any, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise StudyError(f'{what} must be a number, got {quote(v)}')
    try:
        x = float(v)
    except ValueError:
        raise StudyError(f'{what} must be a number, got {quote(v)}') from None
    if not math.isfinite(x):
        raise StudyError(f'{what} is not finite')
    return x


def _levels(name: str, spec: Any) -> tuple[list[float] | None, tuple[float, float, bool] | None, int]:
    """A parameter's values list, or its range (lo, hi, log) and n."""
    if not isinstance(spec, dict):
        raise StudyError(f'parameter {name}: give {{values: [...]}} or {{range: [lo, hi], n: N}}')
    unknown = set(spec) - {'values', 'range', 'n', 'log'}
    if unknown or ('values' in spec) == ('range' in spec):
        raise StudyError(f'parameter {name}: give either values or range (and n, log), got {quote(sorted(spec))}')
    if 'values' in spec:
        vals = spec['values']
        if not isinstance(vals, list) or not vals:
            raise StudyError(f'parameter {name}: values must be a non-empty list')
        return [_number(v, f'{name} value') for v in vals], None, len(vals)
    r = spec['range']
    if not (isinstance(r, list) and len(r) == 2):
        raise StudyError(f'parameter {name}: range must be [lo, hi]')
    lo, hi = (_number(v, f'{name} range') for v in r)
    if not lo < hi:
        raise StudyError(f'parameter {name}: empty range [{lo:g}, {hi:g}]')
    log = spec.get('log', False)
    if not isinstance(log, bool):
        raise StudyError(f'parameter {name}: log must be true or false')
    if log and lo <= 0:
        raise StudyError(f'parameter {name}: a log range needs lo > 0')
    n = spec.get('n', 2)
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise StudyError(f'parameter {name}: n must be an integer >= 1, got {quote(n)}')
    return None, (lo, hi, log), n


def _scale(u: np.ndarray, lo: float, hi: float, log: bool) -> np.ndarray:
    return np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo))) if log else lo + u * (hi - lo)


def design_points(parameters: dict, design: Any) -> list[dict[str, float]]:
    """The points of a design: a full grid, or an LHS / Sobol sample (scipy.stats.qmc)."""
    names = list(parameters)
    levels = {n: _levels(n, s) for n, s in parameters.items()}
    if design in (None, 'grid'):
        axes = []
        for n in names:
            vals, rng, k = levels[n]
            if vals is None:
                lo, hi, log = rng
                vals = list(_scale(np.linspace(0, 1, k), lo, hi, log)) if k > 1 else [lo]
            axes.append([float(v) for v in vals])
        total = math.prod(len(a) for a in axes)
        if total > MAX_POINTS:
            raise StudyError(f'the grid has {total} points, more than the limit of {MAX_POINTS}')
        grids = np.meshgrid(*axes, indexing='ij') if axes else []
        return [{n: float(g.ravel()[i]) for n, g in zip(names, grids)} for i in range(total)]
    if not (isinstance(design, dict) and len(set(design) - {'seed'}) == 1 and set(design) - {'seed'} <= {'lhs', 'sobol'}):
        raise StudyError(f'design must be grid, {{lhs: N, seed: S}} or {{sobol: N, seed: S}}, got {quote(design)}')
    kind = next(k for k in design if k != 'seed')
    n = design[kind]
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_POINTS:
        raise StudyError(f'design {kind}: the number of points must be an integer in 1..{MAX_POINTS}')
    seed = design.get('seed', 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise StudyError('design seed must be an integer')
    from scipy.stats import qmc
    d = len(names)
    sampler = qmc.LatinHypercube(d=d, seed=seed) if kind == 'lhs' else qmc.Sobol(d=d, scramble=True, seed=seed)
    u = sampler.random(n)
    out = []
    for row in u:
        point = {}
        for j, name in enumerate(names):
            vals, rng, _ = levels[name]
            point[name] = float(vals[min(int(row[j] * len(vals)), len(vals) - 1)]) if vals is not None else \
                float(_scale(np.array(row[j]), *rng))
        out.append(point)
    return out


def apply(point: dict[str, float], bearing_data: dict, rotor_data: dict) -> tuple[dict, dict]:
    """Copies of the bearing and rotor file mappings with a point's values set."""
    b, r = copy.deepcopy(bearing_data), copy.deepcopy(rotor_data)
    for name, v in point.items():
        parts = name.split('.')
        if parts[0] == 'rotor':
            if len(parts) == 2 and parts[1] in ('ball_stiffness', 'ball_damping'):
                r = rotor_data_with({parts[1]: v}, r)
            else:
                _set_path(r, parts[1:], v, name)
        elif parts[0] == 'orifices':
            orifices = b.get('orifices') or []
            if len(parts) == 2:
                for o in orifices:
                    o[parts[1]] = v
            else:
                k = int(parts[1])
                if not 1 <= k <= len(orifices):
                    raise StudyError(f'{name}: the bearing has orifices 1..{len(orifices)}')
                orifices[k - 1][parts[2]] = v
        else:
            b[name] = v
    return b, r


def _set_path(data: Any, path: list[str], v: float, name: str) -> None:
    for i, key in enumerate(path):
        last = i == len(path) - 1
        if isinstance(data, list):
            if not key.isdigit() or not 1 <= int(key) <= len(data):
                raise StudyError(f'{name}: {key!r} is not an item 1..{len(data)} of the rotor file')
            if last:
                data[int(key) - 1] = v
            else:
                data = data[int(key) - 1]
        elif isinstance(data, dict):
            if key not in data:
                raise StudyError(f'{name}: the rotor file has no key {key!r} there')
            if last:
                data[key] = v
            else:
                data = data[key]
        else:
            raise StudyError(f'{name}: the rotor file has no key {key!r} there')


def _check_name(name: str, bearing_data: dict) -> None:
    parts = name.split('.')
    known = set(bearing_data) - {'orifices'}
    if parts[0] == 'rotor' and len(parts) >= 2:
        return
    if parts[0] == 'orifices' and len(parts) in (2, 3):
        key = parts[-1]
        if len(parts) == 3 and not parts[1].isdigit():
            raise StudyError(f'unknown parameter {name} (orifices.N.KEY takes an orifice number N)')
        if key not in {'angle_deg', 'axial_position', 'diameter', 'feed_length', 'pocket_volume', 'throttle_area'}:
            raise StudyError(f'unknown parameter {name} (an orifice key: angle_deg, axial_position, diameter, '
                             'feed_length, pocket_volume, throttle_area)')
        return
    if len(parts) == 1 and (name in known or name in {'temperature', 'gas_constant', 'discharge_coefficient',
                                                      'heat_capacity_ratio'}):
        return
    raise StudyError(f'unknown parameter {name} (a bearing-file key, orifices.KEY, orifices.N.KEY, rotor.KEY)')


def load_study(path) -> Study:
    """A study file, checked whole: unknown keys, empty ranges, n < 1, and every
    value against the bearing and rotor files' own checks (StudyError, one line)."""
    data = load_yaml(path, StudyError)
    if not isinstance(data, dict):
        raise StudyError(f'{path}: a study is a mapping (grid, design, parameters, strategies, speeds)')
    unknown = set(data) - FIELDS
    if unknown:
        raise StudyError(f'{path}: unknown key(s) {quote(sorted(map(str, unknown)))}')
    params = data.get('parameters') or {}
    if not isinstance(params, dict):
        raise StudyError(f'{path}: parameters must be a mapping of name -> {{values}} or {{range, n}}')
    try:
        grid = parse_grid(str(data.get('grid', '48x16')))
    except BearingError as exc:
        raise StudyError(f'{path}: grid: {exc}') from None
    strategies = data.get('strategies', list(STRATEGIES))
    if not isinstance(strategies, list) or not strategies or not set(strategies) <= set(STRATEGIES):
        raise StudyError(f'{path}: strategies must be a list of the paper\'s a-e, got {quote(strategies)}')
    try:
        sp = speed_range(str(data.get('speeds', '2000:40000:250')))
    except Exception as exc:  # noqa: BLE001 - the speed parser's own one-line message
        raise StudyError(f'{path}: speeds: {exc}') from None
    if sp.size < 2:
        raise StudyError(f'{path}: speeds must be a range (START:STOP:STEP with START < STOP)')
    refit = data.get('refit') or []
    if not isinstance(refit, list) or not set(refit) <= set(CAL_PARAMETERS):
        raise StudyError(f'{path}: refit names calibrate\'s parameters ({", ".join(sorted(CAL_PARAMETERS))}), '
                         f'got {quote(refit)}')
    lda = data.get('least_damping_at')
    lda = None if lda is None else _number(lda, 'least_damping_at')
    bearing_file, rotor_file = data.get('bearing'), data.get('rotor')
    bearing_data, _ = read_yaml(bearing_file, 'rig_bearing.yaml', StudyError)
    rotor_data, _ = read_yaml(rotor_file, 'rig_rotor.yaml', StudyError)
    for name in params:
        _check_name(str(name), bearing_data)
    points = design_points({str(k): v for k, v in params.items()}, data.get('design', 'grid'))
    # every value within the files' own checks, before any computation
    seen: set = set()
    for point in points:
        for name, v in point.items():
            if (name, v) in seen:
                continue
            seen.add((name, v))
            b, r = apply({name: v}, bearing_data, rotor_data)
            try:
                Bearing.from_dict(b, str(bearing_file or 'rig_bearing.yaml'))
                Rotor.from_dict(r, 'rotor', gas_bearing=lambda s, f: (np.eye(2), np.eye(2)))
            except (BearingError, RotorError) as exc:
                raise StudyError(f'{path}: {name} = {v:g}: {exc}') from None
    count = data.get('count', 6)
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= 20:
        raise StudyError(f'{path}: count must be an integer 1..20')
    spec = {'parameters': list(params), 'points': points, 'grid': grid, 'strategies': strategies,
            'speeds': [float(sp[0]), float(sp[-1])], 'refit': refit, 'least_damping_at': lda,
            'bearing': bearing_file, 'rotor': rotor_file, 'count': count}
    return Study(list(map(str, params)), points, grid, list(strategies), (float(sp[0]), float(sp[-1])), list(refit),
                 lda, bearing_file, rotor_file, count, spec)


def columns(study: Study) -> list[str]:
    """The results' columns, in order (the studies issue's results.parquet schema)."""
    return (['point'] + study.parameters + [f'refit.{n}' for n in study.refit]
            + ['freq_error_mean', 'zeta_error_mean'] + [f'threshold_{s}_rpm' for s in study.strategies]
            + ([f'least_damping_{s}' for s in study.strategies] if study.least_damping_at is not None else [])
            + ['conclusion_i', 'conclusion_ii', 'conclusion_iii', 'status', 'seconds'])


def evaluate(study: Study, index: int) -> dict:
    """One point's row: never raises; a point that cannot be computed is a row whose
    status gives the reason (the other columns NaN)."""
    t0 = time.perf_counter()
    point = study.points[index]
    row: dict[str, Any] = {'point': index, **point}
    try:
        row.update(_evaluate(study, point))
        row['status'] = 'ok'
    except (ModelError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        row['status'] = f'{type(exc).__name__}: {quote(str(exc), 200)}'
    except Exception as exc:  # noqa: BLE001 - a study's point never stops the study
        row['status'] = f'{type(exc).__name__}: {quote(str(exc), 200)}'
    for c in columns(study):
        row.setdefault(c, math.nan if not c.startswith('conclusion') else None)
    row['seconds'] = time.perf_counter() - t0
    return row


def _evaluate(study: Study, point: dict[str, float]) -> dict:
    bearing_data, _ = read_yaml(study.bearing, 'rig_bearing.yaml', StudyError)
    rotor_data, source = read_yaml(study.rotor, 'rig_rotor.yaml', StudyError)
    b_data, r_data = apply(point, bearing_data, rotor_data)
    bearing = Bearing.from_dict(b_data, str(study.bearing or 'rig_bearing.yaml'))
    out: dict[str, Any] = {}
    values: dict[str, float] = {}
    points = read_points()
    if study.refit:
        fit = calibrate(points, study.refit, grid=study.grid, bearing=bearing, rotor_data=r_data)
        values = {k: v['fitted'] for k, v in fit['parameters'].items()}
        out.update({f'refit.{k}': v for k, v in values.items()})
        bearing = bearing_with(values, bearing)
        r_data = rotor_data_with(values, r_data)
    pred = predict(points, {}, bearing, r_data, source, study.grid, None, 'vertical')
    out['freq_error_mean'] = float(np.mean([abs(q[0] / p['frequency_hz'] - 1) for p, q in zip(points, pred)]))
    out['zeta_error_mean'] = float(np.mean([abs(q[1] - p['damping_factor']) for p, q in zip(points, pred)]))
    bm = BearingModel(bearing, study.grid, None)
    thresholds = {}
    lo, hi = study.speeds
    for s in study.strategies:
        model, _ = rig_system(strategy=s, bearing_model=bm, reduction=12, rotor_data=r_data)
        thr = threshold_fast(model, lo, hi, study.count).speed_rpm
        thresholds[s] = thr
        out[f'threshold_{s}_rpm'] = math.nan if thr is None else float(thr)
        if study.least_damping_at is not None:
            out[f'least_damping_{s}'] = float(min(m.damping_factor for m in
                                                  model.modes(study.least_damping_at, study.count)))
    if set(STRATEGIES) <= set(thresholds):
        c = conclusions(thresholds)
        out.update({f'conclusion_{k}': bool(v) for k, v in c.items()})
    return out


__all__ = ['Study', 'StudyError', 'load_study', 'design_points', 'apply', 'columns', 'evaluate']
