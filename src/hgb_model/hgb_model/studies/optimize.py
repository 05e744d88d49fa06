"""Optimal injection pressures (ROS-free): the per-orifice feed pressures, within
ambient..supply and only on the orifices that have actuators, that give the most
stable rotor-bearing system, at one speed (the largest least damping factor of
the modes) or over a speed range (the highest stability threshold), and a speed
schedule of them with hysteresis.

The optimiser is scipy's bounded Nelder-Mead on the pressures scaled to 0..1,
started from the best of the paper's strategies a-e that the actuated orifices
can realise, so its result is never worse than that start.  Every value is
computed as ``hgb-model modes`` (least damping factor of the ``count`` modes of
the reduced model) and ``hgb-model stability`` (scan + Brent) compute it.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from hgb_core.errors import ModelError
from hgb_model.film import DEFAULT_GRID, BearingModel, feed_pressures
from hgb_model.rotor import THRESHOLD_MODES, rig_system, threshold_fast

PAPER = ('a', 'b', 'c', 'd', 'e')


@dataclass
class Optimum:
    objective: str
    speed_rpm: float | list
    pressures: list[float]
    value: float | None
    strategies: dict[str, float | None]
    evaluations: int
    seconds: float
    history: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {'objective': self.objective, 'speed_rpm': self.speed_rpm, 'pressures': self.pressures,
                'value': self.value, 'strategies': self.strategies, 'evaluations': self.evaluations,
                'seconds': self.seconds}


class Objective:
    """Stability of the rig at given feed pressures; evaluations counted and cached."""

    def __init__(self, rotor_file=None, bearing_file=None, grid=DEFAULT_GRID, injection_model=None,
                 count: int = THRESHOLD_MODES, reduction: int | None = 12):
        self.bm = BearingModel.from_file(bearing_file, grid, injection_model)
        self.rotor_file, self.count, self.reduction = rotor_file, int(count), reduction
        self.evaluations = 0
        self._cache: dict = {}

    @property
    def ambient(self) -> float:
        return self.bm.bearing.ambient_pressure

    @property
    def supply(self) -> float:
        return self.bm.bearing.supply_pressure

    def _model(self, pressures):
        return rig_system(self.rotor_file, pressures=list(pressures), bearing_model=self.bm,
                          reduction=self.reduction)[0]

    def damping(self, pressures, speed_rpm: float) -> float:
        """The least damping factor of the modes at the speed (-)."""
        key = ('d', tuple(np.round(pressures, 1)), float(speed_rpm))
        if key not in self._cache:
            self.evaluations += 1
            ms = self._model(pressures).modes(float(speed_rpm), self.count)
            self._cache[key] = float(min(m.damping_factor for m in ms))
        return self._cache[key]

    def threshold(self, pressures, lo: float, hi: float) -> float | None:
        """The stability threshold speed (rpm) in lo..hi; None: stable throughout."""
        key = ('t', tuple(np.round(pressures, 1)), float(lo), float(hi))
        if key not in self._cache:
            self.evaluations += 1
            self._cache[key] = threshold_fast(self._model(pressures), lo, hi, self.count).speed_rpm
        return self._cache[key]


def _feasible(bm, strategy: str, actuated) -> bool:
    p = feed_pressures(bm.bearing, strategy)
    return all(p[k] <= bm.bearing.ambient_pressure + 1e-6 for k in range(len(p)) if k not in actuated)


def optimize(obj: Objective, objective: str, speed=None, speeds=None, orifices=(2, 4), max_evaluations: int = 40,
             progress=None) -> Optimum:
    """The best pressures for ``objective`` ('damping' at ``speed``; 'threshold' over
    ``speeds`` = (lo, hi)); the paper's strategies a-e evaluated beside it."""
    t0 = time.perf_counter()
    n = len(obj.bm.bearing.orifices)
    act = [k - 1 for k in orifices]
    if not act or any(not 0 <= k < n for k in act) or len(set(act)) != len(act):
        raise ModelError(f'--orifices must name distinct orifices 1..{n}, got {list(orifices)}')
    amb, sup = obj.ambient, obj.supply

    def value(p):
        if objective == 'damping':
            return obj.damping(p, speed)
        thr = obj.threshold(p, speeds[0], speeds[1])
        return float(speeds[1]) if thr is None else thr          # stable throughout: as good as the range

    strategies = {}
    for s in PAPER:
        p = feed_pressures(obj.bm.bearing, s)
        v = value(p)
        strategies[s] = None if (objective == 'threshold' and obj.threshold(p, *speeds) is None) else v
    feasible = [s for s in PAPER if _feasible(obj.bm, s, act)]
    start = max(feasible, key=lambda s: value(feed_pressures(obj.bm.bearing, s)))
    p0 = feed_pressures(obj.bm.bearing, start)

    def full(u):
        p = np.full(n, amb)
        p[act] = amb + np.clip(u, 0.0, 1.0) * (sup - amb)
        return p

    history = []

    def cost(u):
        v = value(full(u))
        history.append((full(u).tolist(), v))
        if progress:
            progress(len(history))
        return -v
    u0 = (p0[act] - amb) / (sup - amb)
    # a simplex that spans a good part of the box, so the search is not only local
    simplex = [u0] + [np.clip(u0 + 0.35 * np.eye(len(act))[j] * (1 if u0[j] < 0.5 else -1), 0, 1)
                      for j in range(len(act))]
    minimize(cost, u0, method='Nelder-Mead', bounds=[(0.0, 1.0)] * len(act),
             options={'maxfev': max_evaluations, 'initial_simplex': np.array(simplex), 'xatol': 0.01,
                      'fatol': 1e-4 if objective == 'damping' else 1.0})       # the best lies in history
    best_p, best_v = p0, value(p0)
    for p, v in history:
        if v > best_v:
            best_p, best_v = np.array(p), v
    if objective == 'threshold' and obj.threshold(best_p, *speeds) is None:
        best_v = None
    return Optimum(objective, speed if objective == 'damping' else list(speeds), [float(v) for v in best_p],
                   None if best_v is None else float(best_v), strategies, obj.evaluations,
                   time.perf_counter() - t0, history)


def schedule(obj: Objective, speeds, orifices=(2, 4), hysteresis_rpm: float = 250.0, min_gain: float = 0.002,
             max_evaluations: int = 25, progress=None,
             threshold_factor: float = 1.0) -> dict:
    """The damping-optimal pressures against speed, merged into bands.

    At each speed s of the grid the optimum's pressures are found; the band in force
    goes on while it is within ``min_gain`` of that optimum in least damping factor
    *and* stays stable up to the next grid speed (its threshold, scan + Brent, lies
    beyond it).  A new band takes the most damped of the optimum and the feasible
    paper strategies that is stable up to the next grid speed, so a band is never
    scheduled into its own instability between grid points.  The supervisor switches
    up at a band's start and down again only ``hysteresis_rpm`` below it (no chatter
    at a switch speed).  ``threshold_factor`` < 1 (``--confidence``): a band must stay
    stable up to the next grid speed / factor, so that the threshold's quantile
    (factor x its point value) lies beyond it."""
    t0 = time.perf_counter()
    act = [k - 1 for k in orifices]
    speeds = [float(v) for v in speeds]
    bands = []

    def stable(p, lo, hi):
        return hi <= lo or obj.threshold(p, lo, hi) is None

    for i, s in enumerate(speeds):
        # stable to the next grid speed with a margin: the switch there takes the injection's
        # slew and the feed's lag, and speeds are measured with some error
        nxt = speeds[i + 1] + max(500.0, 0.05 * speeds[i + 1]) if i + 1 < len(speeds) else s
        nxt = nxt / threshold_factor if nxt > s else nxt
        opt = optimize(obj, 'damping', speed=s, orifices=orifices, max_evaluations=max_evaluations)
        if bands:
            cur = bands[-1]['pressures']
            current = obj.damping(cur, s)
            if opt.value - current < min_gain and stable(cur, s, nxt):
                bands[-1]['to_rpm'] = s
                bands[-1]['least_damping'].append(current)
                continue
        cands = [opt.pressures] + [list(map(float, feed_pressures(obj.bm.bearing, k))) for k in PAPER
                                   if _feasible(obj.bm, k, act)]
        ok = [p for p in cands if stable(p, s, nxt)] or cands
        best = max(ok, key=lambda p: obj.damping(p, s))
        bands.append({'from_rpm': s, 'to_rpm': s, 'pressures': [float(v) for v in best],
                      'least_damping': [obj.damping(best, s)], 'stable_to_next': bool(stable(best, s, nxt))})
        if progress:
            progress(i + 1, len(speeds))
    for b in bands:
        b['least_damping'] = float(min(b['least_damping']))
    return {'objective': 'damping', 'orifices': list(orifices), 'count': obj.count,
            'hysteresis_rpm': float(hysteresis_rpm), 'min_gain': min_gain, 'threshold_factor': threshold_factor,
            'speeds_rpm': speeds, 'bands': bands,
            'evaluations': obj.evaluations, 'seconds': time.perf_counter() - t0}
