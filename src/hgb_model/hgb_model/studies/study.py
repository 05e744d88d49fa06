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
    observables: vertical        # optional: the model's 18 numbers of Tables 3-4 under this measured-mode rule
    bearing: FILE                # optional: the bearing file the values are applied to (default: the rig's)
    rotor: FILE                  # optional: the rotor file (default: the rig's)

Parameter names: any key of the bearing file (``clearance``, ``length``,
``supply_pressure``, ...), ``orifices.KEY`` for every orifice, ``orifices.N.KEY``
for orifice N (from 1), ``rotor.ball_stiffness`` and ``rotor.ball_damping`` (the
ball bearing's kxx = kyy and cxx = cyy), and ``rotor.PATH`` into the rotor file
(``rotor.material.E``, ``rotor.discs.1.mass``: list items from 1).  Two derived
names keep the orifices in place as the bearing changes: ``length_to_diameter``
(L / D, the bearing's length from its radius) and ``orifices.axial_fraction`` (each
orifice's axial position / L; 0.5 centred; when only L / D is sampled the file's
fractions are kept).  ``measured_mode`` takes ``values`` of the calibration's rules
(nearest, forward, backward: which member of a split pair Tables 3-4 measured).

Each row with refits carries ``chi_square`` (the fit's, hgb_model.studies.consistency)
and ``consistent`` (within its 95 % region); every row the pocket pressure (Pa) and
the injector's mass flow (kg/s) of orifice 2 with the vertical pair fed at 400 and
800.5 kPa, 4000 rpm (what a pressure tap and a flow meter would read).
"""
from __future__ import annotations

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
from hgb_model.film import OPTIONAL_KEYS, ORIFICE_KEYS, Bearing, BearingError, BearingModel, feed_pressures, parse_grid, speed_range
from hgb_model.rotor import (THRESHOLD_MODES, THRESHOLD_SPEEDS, RotorError, Rotor, gas_bearing_load, rig_system,
                             threshold_fast)

from .calibration import PARAMETERS as CAL_PARAMETERS
from .calibration import bearing_data_with, bearing_with, calibrate, predict, read_points, rotor_data_with
from .consistency import Sigma, chi_square, consistent, limit
from .design import CATEGORICAL, DERIVED, MAX_POINTS, StudyError, apply, design_points, number
from .report import conclusions
from hgb_core.modal import DEFAULT_MEASURED_MODE, MEASURED_MODES

STRATEGIES = ('a', 'b', 'c', 'd', 'e')
FIELDS = {'grid', 'design', 'parameters', 'refit', 'strategies', 'speeds', 'least_damping_at', 'bearing', 'rotor',
          'count', 'observables'}
#: A refit's screen: given up when no chi-square within SCREEN times the consistent
#: limit has been seen in its first SCREEN_EVALUATIONS evaluations (the study's
#: ``screened`` column; docs/fidelity.md measures what it loses)
SCREEN, SCREEN_EVALUATIONS = 4.0, 10
#: Where the measurement columns are read: (label, feed of the vertical pair (Pa), speed (rpm)).
TAPS = (('400', 400e3, 4000.0), ('800', 800.5e3, 4000.0))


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
    count: int = THRESHOLD_MODES
    spec: dict = field(default_factory=dict)
    #: a measured-mode rule: each row carries the model's frequency and damping factor
    #: at every point of Tables 3-4 under it (:func:`observable_columns`); None: not
    observables: str | None = None

    @property
    def digest(self) -> str:
        """A hash of what the study computes: a restart must be the same study."""
        return hashlib.sha256(json.dumps(self.spec, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _check_name(name: str, bearing_data: dict) -> None:
    parts = name.split('.')
    known = set(bearing_data) - {'orifices'}
    if (parts[0] == 'rotor' and len(parts) >= 2) or name in DERIVED or name in CATEGORICAL:
        return
    if parts[0] == 'orifices' and len(parts) in (2, 3):
        key = parts[-1]
        if len(parts) == 3 and not parts[1].isdigit():
            raise StudyError(f'unknown parameter {name} (orifices.N.KEY takes an orifice number N)')
        if key not in ORIFICE_KEYS:
            raise StudyError(f'unknown parameter {name} (an orifice key: {", ".join(ORIFICE_KEYS)}, or '
                             'orifices.axial_fraction)')
        return
    if len(parts) == 1 and (name in known or name in OPTIONAL_KEYS):
        return
    raise StudyError(f'unknown parameter {name} (a bearing-file key, orifices.KEY, orifices.N.KEY, rotor.KEY)')


def load_study(path) -> Study:  # noqa: C901 - one pass over a file or a run whose branches are its cases, tested case by case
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
        sp = speed_range(str(data.get('speeds', THRESHOLD_SPEEDS)))
    except Exception as exc:  # noqa: BLE001 - the speed parser's own one-line message
        raise StudyError(f'{path}: speeds: {exc}') from None
    if sp.size < 2:
        raise StudyError(f'{path}: speeds must be a range (START:STOP:STEP with START < STOP)')
    refit = data.get('refit') or []
    if not isinstance(refit, list) or not set(refit) <= set(CAL_PARAMETERS):
        raise StudyError(f'{path}: refit names calibrate\'s parameters ({", ".join(sorted(CAL_PARAMETERS))}), '
                         f'got {quote(refit)}')
    lda = data.get('least_damping_at')
    lda = None if lda is None else number(lda, 'least_damping_at')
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
                raise StudyError(f'{path}: {name} = {v if isinstance(v, str) else format(v, "g")}: {exc}') from None
    observables = data.get('observables')
    if observables is not None and observables not in MEASURED_MODES:
        raise StudyError(f'{path}: observables names a measured-mode rule ({", ".join(MEASURED_MODES)}), '
                         f'got {quote(observables)}')
    count = data.get('count', THRESHOLD_MODES)
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= 20:
        raise StudyError(f'{path}: count must be an integer 1..20')
    spec = {'parameters': list(params), 'points': points, 'grid': grid, 'strategies': strategies,
            'speeds': [float(sp[0]), float(sp[-1])], 'refit': refit, 'least_damping_at': lda,
            'bearing': bearing_file, 'rotor': rotor_file, 'count': count}
    if observables is not None:                  # (absent otherwise: earlier studies keep their digest)
        spec['observables'] = observables
    return Study(list(map(str, params)), points, grid, list(strategies), (float(sp[0]), float(sp[-1])), list(refit),
                 lda, bearing_file, rotor_file, count, spec, observables)


def is_flag(column: str) -> bool:
    """A yes/no column (None where not computed): the verdicts, ``consistent``, ``screened``."""
    return column.startswith('conclusion_') or column in ('consistent', 'screened')


def observable_columns(points) -> list[str]:
    """The model's numbers of measured points (Tables 3-4): ``obs_f_P_V`` (Hz) then
    ``obs_zeta_P_V``, P the feed pressure (Pa) and V the speed (rpm), in the points' order."""
    keys = [f'{p["pressure_pa"]:.0f}_{p["speed_rpm"]:.0f}' for p in points]
    return [f'obs_f_{k}' for k in keys] + [f'obs_zeta_{k}' for k in keys]


def columns(study: Study) -> list[str]:
    """The results' columns, in order (the studies issue's results.parquet schema)."""
    return (['point'] + study.parameters + [f'refit.{n}' for n in study.refit]
            + (observable_columns(read_points()) if study.observables else [])
            + ['freq_error_mean', 'zeta_error_mean', 'chi_square', 'consistent', 'screened']
            + [f'threshold_{s}_rpm' for s in study.strategies]
            + ([f'least_damping_{s}' for s in study.strategies] if study.least_damping_at is not None else [])
            + [f'{what}_{label}' for label, *_ in TAPS for what in ('pocket_pressure_pa', 'injector_flow_kg_s')]
            + ['conclusion_i', 'conclusion_ii', 'conclusion_iii', 'status', 'seconds'])


def evaluate(study: Study, index: int, screen: bool = True) -> dict:
    """One point's row: never raises; a point that cannot be computed is a row whose
    status gives the reason (the other columns NaN).  ``screen``: give a hopeless
    refit up (:data:`SCREEN`); False: refit to the end (what the screen loses)."""
    t0 = time.perf_counter()
    point = study.points[index]
    row: dict[str, Any] = {'point': index, **point}
    try:
        row.update(_evaluate(study, point, screen))
        row['status'] = 'ok'
    except (ModelError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        row['status'] = f'{type(exc).__name__}: {quote(str(exc), 200)}'
    except Exception as exc:  # noqa: BLE001 - a study's point never stops the study
        row['status'] = f'{type(exc).__name__}: {quote(str(exc), 200)}'
    for c in columns(study):
        row.setdefault(c, None if is_flag(c) else math.nan)
    row['seconds'] = time.perf_counter() - t0
    return row


def _point_files(study: Study, point: dict) -> tuple[dict, dict, str]:
    """The study's bearing and rotor file mappings with a point's values, and the
    rotor file's source."""
    bearing_data, _ = read_yaml(study.bearing, 'rig_bearing.yaml', StudyError)
    rotor_data, source = read_yaml(study.rotor, 'rig_rotor.yaml', StudyError)
    return (*apply(point, bearing_data, rotor_data), source)


def _evaluate(study: Study, point: dict[str, float], screen: bool = True) -> dict:
    b_data, r_data, source = _point_files(study, point)
    bearing = Bearing.from_dict(b_data, str(study.bearing or 'rig_bearing.yaml'))
    out: dict[str, Any] = {}
    points = read_points()
    rule = str(point.get('measured_mode', DEFAULT_MEASURED_MODE))
    if study.refit:
        fit = calibrate(points, study.refit, grid=study.grid, bearing=bearing, rotor_data=r_data,
                        measured_mode=rule, sigma=Sigma(), xtol=1e-3, ftol=1e-3, jacobian='broyden',
                        max_nfev=40, baseline=False,
                        give_up=(SCREEN_EVALUATIONS, SCREEN * limit(points, len(study.refit))) if screen else None)
        out['screened'] = fit['screened']
        values = {k: v['fitted'] for k, v in fit['parameters'].items()}
        out.update({f'refit.{k}': v for k, v in values.items()})
        bearing = bearing_with(values, bearing)
        r_data = rotor_data_with(values, r_data)
    pred = [(r['model_frequency_hz'], r['model_damping_factor']) for r in fit['points']] if study.refit else \
        predict(points, {}, bearing, r_data, source, study.grid, None, 'vertical', measured_mode=rule)
    if study.observables:
        obs = pred if study.observables == rule else \
            predict(points, {}, bearing, r_data, source, study.grid, None, 'vertical', measured_mode=study.observables)
        out.update(zip(observable_columns(points), [q[0] for q in obs] + [q[1] for q in obs]))
    out['freq_error_mean'] = float(np.mean([abs(q[0] / p['frequency_hz'] - 1) for p, q in zip(points, pred)]))
    out['zeta_error_mean'] = float(np.mean([abs(q[1] - p['damping_factor']) for p, q in zip(points, pred)]))
    out['chi_square'] = chi_square(points, [q[0] for q in pred], [q[1] for q in pred])
    out['consistent'] = consistent(points, out['chi_square'], len(study.refit))
    bm = BearingModel(bearing, study.grid, None)
    load = gas_bearing_load(r_data, source)
    for label, feed_pa, speed in TAPS:
        op = bm.operating_point(speed, feed_pressures(bearing, f'vertical@{feed_pa}'), (), load)
        out[f'pocket_pressure_pa_{label}'] = float(op.pocket_pressure[1])
        out[f'injector_flow_kg_s_{label}'] = float(op.mass_flow_injected[1])
    if out.get('screened'):
        return out                                # inconsistent: no verdicts to carry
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


def row_files(study: Study, row: dict) -> tuple[dict, dict]:
    """The bearing and rotor file mappings a study's row was computed on: the study's
    files with the row's values and its refitted ones (``refit.NAME``)."""
    b, r, _ = _point_files(study, {k: row[k] for k in study.parameters})
    refit = {k: row[f'refit.{k}'] for k in study.refit}
    return bearing_data_with(refit, b), rotor_data_with(refit, r)


__all__ = ['observable_columns', 'row_files', 'is_flag', 'MAX_POINTS', 'CATEGORICAL', 'Study', 'StudyError', 'load_study', 'design_points', 'apply', 'columns', 'evaluate']
