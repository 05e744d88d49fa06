"""The parameters and designs of a study (ROS-free): a parameter's levels, the points
of a full grid, a Latin hypercube or a Sobol sample (scipy.stats.qmc), and a point's
values set in the bearing and rotor file mappings (hgb_model.studies.study)."""
from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np

from hgb_core.errors import ModelError
from hgb_core.inputs import quote
from hgb_core.modal import MEASURED_MODES

from .calibration import rotor_data_with

#: The most points a study may hold.
MAX_POINTS = 100_000


class StudyError(ModelError):
    """A study file that cannot run; the message names the problem."""


#: Study parameters that take names, not numbers: name -> allowed values.
CATEGORICAL = {'measured_mode': MEASURED_MODES}
#: Derived study parameters (applied after the file's own keys).
DERIVED = ('length_to_diameter', 'orifices.axial_fraction')

def number(v: Any, what: str) -> float:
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
        if name in CATEGORICAL:
            bad = [v for v in vals if v not in CATEGORICAL[name]]
            if bad:
                raise StudyError(f'parameter {name}: values are {", ".join(CATEGORICAL[name])}, got {quote(bad)}')
            return list(vals), None, len(vals)
        return [number(v, f'{name} value') for v in vals], None, len(vals)
    if name in CATEGORICAL:
        raise StudyError(f'parameter {name}: give values (of {", ".join(CATEGORICAL[name])}), not a range')
    r = spec['range']
    if not (isinstance(r, list) and len(r) == 2):
        raise StudyError(f'parameter {name}: range must be [lo, hi]')
    lo, hi = (number(v, f'{name} range') for v in r)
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
            axes.append([v if isinstance(v, str) else float(v) for v in vals])
        total = math.prod(len(a) for a in axes)
        if total > MAX_POINTS:
            raise StudyError(f'the grid has {total} points, more than the limit of {MAX_POINTS}')
        index = np.meshgrid(*[np.arange(len(a)) for a in axes], indexing='ij') if axes else []
        return [{n: a[int(g.ravel()[i])] for n, a, g in zip(names, axes, index)} for i in range(total)]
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
            if vals is not None:
                v = vals[min(int(row[j] * len(vals)), len(vals) - 1)]
                point[name] = v if isinstance(v, str) else float(v)
            else:
                point[name] = float(_scale(np.array(row[j]), *rng))
        out.append(point)
    return out


def apply(point: dict[str, float], bearing_data: dict, rotor_data: dict) -> tuple[dict, dict]:
    """Copies of the bearing and rotor file mappings with a point's values set."""
    b, r = copy.deepcopy(bearing_data), copy.deepcopy(rotor_data)
    for name, v in point.items():
        parts = name.split('.')
        if name in DERIVED or name in CATEGORICAL:
            continue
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
    orifices = b.get('orifices') or []
    fractions = [o['axial_position'] / b['length'] for o in orifices]
    if 'orifices.axial_fraction' in point:
        fractions = [point['orifices.axial_fraction']] * len(orifices)
    if 'length_to_diameter' in point:
        b['length'] = point['length_to_diameter'] * 2 * b['radius']
    for o, frac in zip(orifices, fractions):
        o['axial_position'] = frac * b['length']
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
