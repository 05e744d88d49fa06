"""The hybrid gas journal bearing at an operating point: the public API of the MRE
model of the paper, section 3.1, Eqs. 5-19 (ROS-free).

Where each part lives (docs/model.md derives them):

* hgb_model.film.geometry      the bearing, its orifices, feed pressures, the mesh (Eq. 10)
* hgb_model.film.feeds         the feed restrictors: orifice (default), compressible, paper (Eq. 8)
* hgb_model.film.pockets       the feed volumes: open to the film, or between throttle and curtain
* hgb_model.film.reynolds      the zeroth-order MRE (Eqs. 7, 9, 14, 16-18)
* hgb_model.film.equilibrium   the journal's equilibrium under load
* hgb_model.film.perturbation  Z(s), K and D (Eqs. 15, 19), the time integration that checks them
* hgb_model.film.bearing       this module: :class:`BearingModel`, operating points, caching

The names the rest of the project uses are those of :mod:`hgb_model.film`.

Sign conventions: K_ij = -dF_i/de_j and D_ij = -dF_i/d(de_j/dt), so the film acts
on the journal as ``f = -K e - D de/dt``; the impedance is ``Z(omega) = K + i omega D``.
"""
from __future__ import annotations

from typing import Sequence
from pathlib import Path

from dataclasses import dataclass

import numpy as np

from hgb_core.lru import LRU

from .geometry import Vector, PAPER_LOAD, Bearing, BearingError, Grid, check_injection_model, feed_pressures, parse_grid
from .perturbation import Coefficients, ReducedImpedance
from .reynolds import Reynolds
from .solution import StaticSolution

# --- the high-level model -------------------------------------------------------------

@dataclass
class OperatingPoint:
    """Result of :meth:`BearingModel.operating_point` (SI units)."""

    speed_rpm: float
    bearing_number: float
    eccentricity: np.ndarray
    force: np.ndarray
    coefficients: list[Coefficients]
    mass_flow_injected: np.ndarray
    mass_flow_out: float
    converged: bool
    iterations: int
    grid: tuple[int, int]
    feed: np.ndarray
    clearance: float
    solution: StaticSolution | None = None
    injection_model: str = ''

    @property
    def pocket_pressure(self) -> np.ndarray:
        """Per orifice, its pocket's pressure (Pa, absolute)."""
        if self.solution is None:
            raise BearingError('this operating point has no solution')
        return self.solution.pocket_pressure

    @property
    def warnings(self) -> list[str]:
        return list(self.solution.warnings) if self.solution is not None else []

    @property
    def eccentricity_ratio(self) -> float:
        return float(np.hypot(*self.eccentricity) / self.clearance)

    @property
    def attitude_angle_deg(self) -> float:
        """Angle between the load line and the journal's displacement (deg), measured in
        the spin direction from the load (the film force opposes the load)."""
        load_dir = np.arctan2(-self.force[1], -self.force[0])
        ecc_dir = np.arctan2(self.eccentricity[1], self.eccentricity[0])
        return float(np.rad2deg((ecc_dir - load_dir + np.pi) % (2 * np.pi) - np.pi))

    def to_dict(self) -> dict:
        return {
            'speed_rpm': self.speed_rpm, 'bearing_number': self.bearing_number,
            'eccentricity': [float(v) for v in self.eccentricity],
            'eccentricity_ratio': self.eccentricity_ratio,
            'attitude_angle_deg': self.attitude_angle_deg,
            'force': [float(v) for v in self.force],
            'mass_flow': {'injected': float(np.sum(self.mass_flow_injected)), 'outflow': self.mass_flow_out,
                          'injected_per_orifice': [float(v) for v in self.mass_flow_injected]},
            'feed_pressures': [float(v) for v in self.feed],
            'injection_model': self.injection_model,
            'feed': [{'orifice': k + 1, 'feed_pressure': float(pf), 'pocket_pressure': float(pp),
                      'mass_flow': float(m)}
                     for k, (pf, pp, m) in enumerate(zip(self.feed, self.pocket_pressure, self.mass_flow_injected))],
            'warnings': self.warnings,
            'coefficients': [{'whirl_frequency_hz': c.whirl_frequency_hz, 'K': c.K.tolist(), 'D': c.D.tolist()}
                             for c in self.coefficients],
            'grid': f'{self.grid[0]}x{self.grid[1]}', 'converged': bool(self.converged),
        }


DEFAULT_GRID = (72, 24)
#: the most solutions, coefficients and reduced films a BearingModel keeps (least recently used go)
CACHE_ENTRIES = 2048
#: the most Reynolds problems (operating points' set-ups) it keeps
REYNOLDS_ENTRIES = 32


class BearingModel:
    """The bearing at any operating point, with the mesh built once and the
    coefficients cached over (speed, feed pressures, whirl frequency, load)."""

    def __init__(self, bearing: Bearing, grid=DEFAULT_GRID, injection_model: str | None = None):
        if isinstance(grid, str):
            grid = parse_grid(grid)
        injection_model = check_injection_model(injection_model or bearing.injection_model)
        self.bearing = bearing
        self.grid_shape = tuple(grid)
        self._grids: dict = {}
        self.grid = self.grid_for(None)
        self.injection_model = injection_model
        # bounded (hgb_core.lru): a node following the rig's speed and pressures for hours
        # holds at most these; a Reynolds problem is ~0.7 MB at 72x24, a solution ~20 kB
        self._cache: LRU = LRU(CACHE_ENTRIES)
        self._warm: LRU = LRU(64)                # (feed, load) -> {speed: equilibrium}, 64 speeds each
        self._reynolds: LRU = LRU(REYNOLDS_ENTRIES)  # (speed, feed) -> Reynolds: its set-up is reused

    @classmethod
    def from_file(cls, path: str | Path | None = None, grid: tuple[int, int] = DEFAULT_GRID, injection_model: str | None = None) -> 'BearingModel':
        return cls(Bearing.from_file(path), grid, injection_model)

    def grid_for(self, feed: Vector | None) -> Grid:
        """The mesh for a set of feed pressures: refined around the fed orifices."""
        pa = self.bearing.ambient_pressure
        fed = tuple(True for _ in self.bearing.orifices) if feed is None else \
            tuple(bool(p > pa * (1 + 1e-12)) for p in feed)
        if fed not in self._grids:
            self._grids[fed] = Grid.build(self.bearing, self.grid_shape[0], self.grid_shape[1], fed=fed)
        return self._grids[fed]

    def reynolds(self, speed_rpm: float, feed: Vector | None = None) -> Reynolds:
        return Reynolds(self.bearing, self.grid_for(feed), speed_rpm, feed, self.injection_model)

    def operating_point(self, speed_rpm: float, feed: Vector | None = None, whirl_hz: Sequence[float] = (0.0,), load: Vector = PAPER_LOAD,
                        eccentricity: Vector | None = None, strategy: str | None = None) -> OperatingPoint:
        """Equilibrium under ``load`` (N, on the journal) or the fixed ``eccentricity`` (m),
        with K, D at the whirl frequencies (Hz).  ``feed``: per-orifice pressures (Pa,
        absolute) or None with ``strategy`` (default none)."""
        b = self.bearing
        if feed is None:
            feed = feed_pressures(b, strategy or 'none')
        else:
            feed = feed_pressures(b, pressures=feed)
        key = (round(float(speed_rpm), 6), tuple(np.round(feed, 3)),
               None if eccentricity is None else tuple(np.round(np.asarray(eccentricity) / b.clearance, 12)),
               tuple(np.round(load, 9)))
        rey = self._problem(speed_rpm, feed)
        if key in self._cache:
            sol = self._cache[key]
        else:
            if eccentricity is not None:
                e = np.asarray(eccentricity, float)
                if e.shape != (2,) or not np.all(np.isfinite(e)):
                    raise BearingError('eccentricity must be two finite numbers EX,EY (m)')
                if np.hypot(*e) >= b.clearance:
                    raise BearingError(f'eccentricity {np.hypot(*e):.3g} m is not inside the clearance '
                                       f'{b.clearance:.3g} m')
                sol = rey.solve(e / b.clearance)
            else:
                # Newton starts from the converged equilibrium at the nearest speed (same feed, load)
                done = self._warm.setdefault(key[1:], {})
                near = min(done, key=lambda v: abs(v - key[0]), default=None)
                sol = rey.equilibrium(load, *(done[near] if near is not None else (None, None)))
                if sol.converged:
                    done[key[0]] = (sol.eps, sol.state)
                    if len(done) > 64:                   # bounded: a node following the speed for hours
                        done.pop(next(iter(done)))
            self._cache[key] = sol
        todo = [f for f in whirl_hz if (key, float(f)) not in self._cache]
        if todo:
            for c in rey.coefficients(sol, todo):
                self._cache[(key, c.whirl_frequency_hz)] = c
        coefs = [self._cache[(key, float(f))] for f in whirl_hz]
        op = OperatingPoint(speed_rpm=float(speed_rpm), bearing_number=rey.Lam, eccentricity=sol.eps * b.clearance,
                            force=sol.force, coefficients=coefs, mass_flow_injected=sol.mass_flow_injected,
                            mass_flow_out=sol.mass_flow_out, converged=sol.converged, iterations=sol.iterations,
                            grid=self.grid_shape, feed=feed, clearance=b.clearance, solution=sol,
                            injection_model=self.injection_model)
        return op

    def impedance(self, speed_rpm: float, feed: Vector | None, s_values: Sequence[complex], load: Vector = PAPER_LOAD) -> list[np.ndarray]:
        """Z(s) (N/m, complex 2 x 2) at complex frequencies s (1/s) about the equilibrium
        under ``load`` at this speed and feed: ``f = -Z(s) e`` for e(t) = e^{s t}."""
        op = self.operating_point(speed_rpm, feed, (), load)
        if op.solution is None:
            raise BearingError('no equilibrium to take the impedance about')
        return self._problem(speed_rpm, op.feed).impedance(op.solution, s_values)

    def reduced_impedance(self, speed_rpm: float, feed: Vector | None, whirl_hz: Sequence[float],
                          load: Vector = PAPER_LOAD) -> ReducedImpedance:
        """Z(s) about the equilibrium under ``load`` as a reduced model with expansion
        frequencies ``whirl_hz`` (Hz; :meth:`FilmDynamics.reduced`), built once per point."""
        op = self.operating_point(speed_rpm, feed, (), load)
        if op.solution is None:
            raise BearingError('no equilibrium to take the impedance about')
        key = ('reduced', round(float(speed_rpm), 6), tuple(np.round(op.feed, 3)), tuple(np.round(load, 9)),
               tuple(float(f) for f in whirl_hz))
        if key not in self._cache:
            self._cache[key] = self._problem(speed_rpm, op.feed).reduced(op.solution, whirl_hz)
        return self._cache[key]

    def _problem(self, speed_rpm: float, feed) -> Reynolds:
        """The Reynolds problem at (speed, checked feed pressures), set up once."""
        key = (round(float(speed_rpm), 6), tuple(np.round(feed, 3)))
        if key not in self._reynolds:
            self._reynolds[key] = self.reynolds(speed_rpm, feed)
        return self._reynolds[key]
