"""Geometry of the hybrid gas journal bearing: the bearing and its orifices as read
from the rig's YAML, the feed pressures of a strategy, and the finite-volume mesh of
the unwrapped film (ROS-free).

Conventions (docs/model.md derives them)
----------------------------------------
* theta: angle on the bearing from +x (horizontal) towards +y (vertical, up), which is
  also the spin direction; z: axial, 0..L.  The unwrapped film is x = R theta.
* e = (e_x, e_y): displacement of the *journal* centre from the bearing centre (m).
  Film thickness (Eq. 10, with the journal's displacement):
  ``h = C - e_x cos(theta) - e_y sin(theta)``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Sequence, Union

import numpy as np
from hgb_core.strategy import N_ORIFICES, StrategyError, check_pressures, resolve

from hgb_model.files import read_yaml
from hgb_core.errors import ModelError
from hgb_core.inputs import quote

#: A vector of floats as the film's functions take it: an array, a list or a tuple.
Vector = Union[Sequence[float], np.ndarray]

GRAVITY = 9.80665
#: The most orifices a bearing file may list (the rig has 4).
MAX_ORIFICES = 64
#: The paper's stated static load on the gas bearing, 4 kg (section 4.4), N: the film's own
#: default, for a bearing on its own.  It exceeds the rig rotor's whole weight (34.7 N);
#: every model with a rotor loads the film with the rotor's static reaction at the gas
#: bearing instead (hgb_model.rotor.gas_bearing_load: 35.7 N on the shipped rotor).
PAPER_LOAD = (0.0, -4.0 * GRAVITY)
#: The feed laws (hgb_model.film.feeds), the rig's first.
INJECTION_MODELS = ('orifice', 'compressible', 'paper')


def check_injection_model(name: str | None, label: str = 'injection model') -> str:
    """The feed law's name, checked: one of :data:`INJECTION_MODELS` (BearingError otherwise)."""
    if name not in INJECTION_MODELS:
        raise BearingError(f'unknown {label} {name!r} (known: {", ".join(INJECTION_MODELS)})')
    return name


class BearingError(ModelError):
    """Bad bearing data or operating point; the message names the problem."""


@dataclass(frozen=True)
class Orifice:
    """An injection orifice: angle (deg, from +x towards +y), axial position of its
    centre (m from the z = 0 end), diameter (m); the length (m) of the feed pipe
    of the ``paper`` and ``compressible`` feed laws (0: none given), the
    pocket volume (m^3): the gas between the restrictor and the film when the
    orifice is fed (the bore below the piezo pin), the effective area (m^2,
    its discharge coefficient included) of a throttle in series upstream of the
    ``orifice`` law's curtain, the pin's annular gap (0: none), and the dead
    volume (m^3): the gas connected to the orifice when it is not fed (the bore
    below a closed pin, a plugged line up to its valve), open to the film."""

    angle_deg: float
    axial_position: float
    diameter: float
    feed_length: float = 0.0
    pocket_volume: float = 0.0
    throttle_area: float = 0.0
    dead_volume: float = 0.0


#: The bearing file's required keys besides its orifices (all numbers).
REQUIRED_KEYS = ('radius', 'length', 'clearance', 'viscosity', 'ambient_pressure', 'supply_pressure')
#: The bearing file's optional numeric keys.
OPTIONAL_KEYS = ('temperature', 'gas_constant', 'discharge_coefficient', 'heat_capacity_ratio',
                 'pocket_polytropic_index')
#: The physical range of each number of a bearing file (SI): a gas journal bearing of this
#: model (its solvers fail, or answer nonsense, far outside; e.g. a viscosity of 1e300
#: made the film's factor singular; a discharge coefficient up to 20: what a fit to a CFD flow may need)
BOUNDS = {'radius': (1e-4, 1.0), 'length': (1e-4, 2.0), 'clearance': (1e-7, 1e-3), 'viscosity': (1e-7, 1e-2),
          'ambient_pressure': (1e3, 1e7), 'supply_pressure': (1e3, 1e8), 'temperature': (20.0, 2000.0),
          'gas_constant': (10.0, 1e4), 'discharge_coefficient': (1e-3, 20.0), 'heat_capacity_ratio': (1.0, 2.0),
          'pocket_polytropic_index': (1.0, 2.0)}
#: The orifice's keys in a bearing file, required ones first.
ORIFICE_KEYS = ('angle_deg', 'axial_position', 'diameter', 'feed_length', 'pocket_volume', 'throttle_area',
                'dead_volume')


@dataclass(frozen=True)
class Bearing:
    """Geometry and gas of the hybrid bearing, SI units, pressures absolute."""

    radius: float
    length: float
    clearance: float
    viscosity: float
    ambient_pressure: float
    supply_pressure: float
    orifices: tuple[Orifice, ...] = ()
    temperature: float = 293.15
    gas_constant: float = 287.06
    discharge_coefficient: float = 0.7
    heat_capacity_ratio: float = 1.4
    #: n of the pockets' and dead volumes' gas, p / rho^n constant: 1 isothermal, up to
    #: the heat-capacity ratio (adiabatic); they store V / (n R_g T) dp/dt
    pocket_polytropic_index: float = 1.0
    injection_model: str = 'orifice'
    source: str = ''

    def __post_init__(self):
        for name in REQUIRED_KEYS + OPTIONAL_KEYS:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) and v > 0):
                raise BearingError(f'bearing {name} must be a positive number, got {v!r}')
            lo, hi = BOUNDS[name]
            if not lo <= v <= hi:
                raise BearingError(f'bearing {name} {v:g} is outside its physical range {lo:g}..{hi:g} (SI units)')
        if self.supply_pressure < self.ambient_pressure:
            raise BearingError('bearing supply_pressure is below ambient_pressure (both absolute Pa)')
        if self.clearance >= self.radius:
            raise BearingError('bearing clearance must be much smaller than its radius')
        check_injection_model(self.injection_model, 'injection_model')
        if not 1.0 <= self.pocket_polytropic_index <= self.heat_capacity_ratio:
            raise BearingError(f'bearing pocket_polytropic_index {self.pocket_polytropic_index:g} is outside '
                               f'1 (isothermal) .. heat_capacity_ratio {self.heat_capacity_ratio:g} (adiabatic)')
        for k, o in enumerate(self.orifices, start=1):
            if not (np.isfinite(o.diameter) and o.diameter > 0):
                raise BearingError(f'orifice {k} diameter must be positive, got {o.diameter!r}')
            for name in ORIFICE_KEYS[3:]:
                v = getattr(o, name)
                if not (np.isfinite(v) and v >= 0):
                    raise BearingError(f'orifice {k} {name} must be zero or positive, got {v!r}')
            if not 0 <= o.axial_position <= self.length:
                raise BearingError(f'orifice {k} axial_position {o.axial_position} is outside 0..length')
            if not np.isfinite(o.angle_deg):
                raise BearingError(f'orifice {k} angle_deg is not a number')

    @property
    def bearing_number_per_rad_s(self) -> float:
        """Lambda / Omega (s): Lambda = 6 mu Omega R^2 / (p_a C^2)."""
        return 6 * self.viscosity * self.radius ** 2 / (self.ambient_pressure * self.clearance ** 2)

    def bearing_number(self, speed_rpm: float) -> float:
        return self.bearing_number_per_rad_s * speed_rpm * np.pi / 30

    @classmethod
    def from_dict(cls, d: dict, source: str = '') -> 'Bearing':
        if not isinstance(d, dict):
            raise BearingError(f'{source or "bearing"}: expected a mapping of bearing fields')
        missing = [k for k in REQUIRED_KEYS if k not in d]
        if missing:
            raise BearingError(f'{source or "bearing"}: missing field(s) ' + ', '.join(missing))
        known = set(REQUIRED_KEYS) | {'orifices', 'injection_model', *OPTIONAL_KEYS}
        unknown = sorted(set(d) - known)
        if unknown:
            raise BearingError(f'{source or "bearing"}: unknown field(s) ' + ', '.join(unknown))
        orifices = []
        listed = d.get('orifices') or []
        if not isinstance(listed, list):
            raise BearingError(f'{source or "bearing"}: orifices must be a list of mappings '
                               f'(angle_deg, axial_position, diameter), got {type(listed).__name__}')
        if len(listed) > MAX_ORIFICES:
            raise BearingError(f'{source or "bearing"}: {len(listed)} orifices, more than the limit of {MAX_ORIFICES}')
        for k, o in enumerate(listed, start=1):
            try:
                extra = set(o) - set(ORIFICE_KEYS)
                if extra:
                    raise ModelError('unknown field(s) ' + ', '.join(sorted(extra)))
                orifices.append(Orifice(*(float(o[key]) for key in ORIFICE_KEYS[:3]),
                                        *(float(o.get(key, 0.0)) for key in ORIFICE_KEYS[3:])))
            except (KeyError, TypeError, ValueError) as exc:
                raise BearingError(f'{source or "bearing"}: orifice {k} needs numeric angle_deg, '
                                   f'axial_position, diameter (optional {", ".join(ORIFICE_KEYS[3:])}) '
                                   f'({quote(str(exc))})') from None
        kw: dict[str, Any] = {}
        if 'injection_model' in d:
            kw['injection_model'] = str(d['injection_model'])
        for key in known - {'orifices', 'injection_model'}:
            if key in d:
                try:
                    kw[key] = float(d[key])
                except (TypeError, ValueError):
                    raise BearingError(f'{source or "bearing"}: {key} must be a number, got {quote(d[key])}') from None
        return cls(orifices=tuple(orifices), source=source, **kw)

    @classmethod
    def from_file(cls, path: str | Path | None = None) -> 'Bearing':
        """Read a bearing YAML file; None: the rig's bearing shipped with hgb_model."""
        data, source = read_yaml(path, 'rig_bearing.yaml', BearingError)
        return cls.from_dict(data, source)

    def with_(self, **changes) -> 'Bearing':
        return replace(self, **changes)

    def with_orifices(self, **changes) -> 'Bearing':
        """The bearing with the same change to every orifice (e.g. pocket_volume=2e-9)."""
        return replace(self, orifices=tuple(replace(o, **changes) for o in self.orifices))


def feed_pressures(bearing: Bearing, strategy: str | None = None, pressures: Vector | None = None) -> np.ndarray:
    """Per-orifice feed pressures (Pa, absolute) of a strategy or explicit list, checked
    against ambient and supply; ambient means not fed."""
    n = len(bearing.orifices)
    if pressures is not None:
        try:
            return np.array(check_pressures(pressures, bearing.ambient_pressure, bearing.supply_pressure, n))
        except StrategyError as exc:
            raise BearingError(str(exc)) from None
    if strategy is None:
        strategy = 'none'
    if n != N_ORIFICES:
        if strategy in ('none', 'a'):
            return np.full(n, bearing.ambient_pressure)
        raise BearingError(f'strategy {strategy!r} needs {N_ORIFICES} orifices, the bearing has {n}')
    try:
        return np.array(resolve(strategy, bearing.ambient_pressure, bearing.supply_pressure).pressures)
    except StrategyError as exc:
        raise BearingError(str(exc)) from None


# --- the mesh -----------------------------------------------------------------------

def _stretched(n: int, span: float, centres, width: float, refine: float, periodic: bool,
               offset: float = 0.0) -> np.ndarray:
    """n + 1 face positions on [offset, offset + span], denser by up to ``refine`` near
    ``centres`` (Gaussian bumps of half-width ``width``); a smooth map, so refining n
    keeps the scheme's order."""
    s = np.linspace(0.0, span, 40001)
    dens = np.ones_like(s)
    for c in centres:
        d = s + offset - c
        if periodic:
            d = (d + span / 2) % span - span / 2
        dens += (refine - 1) * np.exp(-(d / width) ** 2)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (dens[1:] + dens[:-1]) * np.diff(s))])
    cdf /= cdf[-1]
    faces = offset + np.interp(np.linspace(0, 1, n + 1), cdf, s)
    faces[0], faces[-1] = offset, offset + span
    return faces


@dataclass
class Grid:
    """Finite-volume mesh of the unwrapped film: ``n_theta`` x ``n_z`` cells,
    refined around the orifices.  Cell c = i_z * n_theta + i_theta."""

    n_theta: int
    n_z: int
    theta_faces: np.ndarray
    z_faces: np.ndarray          # in units of R (Z = z / R)
    weights: list                # per orifice: (cell indices, weights summing to 1)

    @classmethod
    def build(cls, bearing: Bearing, n_theta: int, n_z: int, fed: Sequence[bool] | None = None, refine: float = 6.0) -> 'Grid':
        """The mesh, refined around the fed orifices (``fed``: a flag per orifice,
        default all); uniform when none is fed, which suits the pure aerodynamic film."""
        if n_theta < 8 or n_z < 2:
            raise BearingError(f'grid {n_theta}x{n_z} too coarse (at least 8x2)')
        R = bearing.radius
        fed = [True] * len(bearing.orifices) if fed is None else list(fed)
        active = [o for o, f in zip(bearing.orifices, fed) if f]
        angles = [np.deg2rad(o.angle_deg) % (2 * np.pi) for o in active]
        if angles:
            a = np.sort(angles)
            gaps = np.diff(np.r_[a, a[0] + 2 * np.pi])
            j = int(np.argmax(gaps))
            offset = (a[j] + gaps[j] / 2) % (2 * np.pi)        # a face between orifices
            w = 1.5 * max(o.diameter for o in active) / R
            theta_f = _stretched(n_theta, 2 * np.pi, angles, w, refine, True, offset)
            zc = sorted({o.axial_position / R for o in active})
            z_f = _stretched(n_z, bearing.length / R, zc, w, refine, False)
        else:
            theta_f = np.linspace(0, 2 * np.pi, n_theta + 1)
            z_f = np.linspace(0, bearing.length / R, n_z + 1)
        g = cls(n_theta, n_z, theta_f, z_f, [])
        g.weights = [g._orifice_weights(o, R) for o in bearing.orifices]
        return g

    @property
    def n(self) -> int:
        return self.n_theta * self.n_z

    @property
    def theta(self) -> np.ndarray:
        return 0.5 * (self.theta_faces[1:] + self.theta_faces[:-1])

    @property
    def z(self) -> np.ndarray:
        return 0.5 * (self.z_faces[1:] + self.z_faces[:-1])

    @property
    def dtheta(self) -> np.ndarray:
        return np.diff(self.theta_faces)

    @property
    def dz(self) -> np.ndarray:
        return np.diff(self.z_faces)

    def area(self) -> np.ndarray:
        """Cell areas in (R^2) units, flattened."""
        return np.outer(self.dz, self.dtheta).ravel()

    def _orifice_weights(self, o: Orifice, R: float):
        """Weights of the parabolic Hagen-Poiseuille profile (r0^2 - r^2) over the cells
        the orifice covers; they sum to 1.  Integrated exactly along z and by the
        midpoint rule on 1000 strips along theta, so cells larger or smaller than the
        orifice both work."""
        m = 1000
        r0 = o.diameter / 2 / R
        u = ((np.arange(m) + 0.5) / m * 2 - 1) * r0             # strips across the orifice (theta)
        s = np.sqrt(r0 ** 2 - u ** 2)
        th = (np.deg2rad(o.angle_deg) + u - self.theta_faces[0]) % (2 * np.pi) + self.theta_faces[0]
        it = np.clip(np.searchsorted(self.theta_faces, th, side='right') - 1, 0, self.n_theta - 1)
        V = np.clip(self.z_faces[None, :] - o.axial_position / R, -s[:, None], s[:, None])
        anti = s[:, None] ** 2 * V - V ** 3 / 3                # antiderivative of s^2 - v^2
        per_cell = np.diff(anti, axis=1)                          # (strip, z cell)
        cells = np.arange(self.n_z)[None, :] * self.n_theta + it[:, None]
        acc = np.bincount(cells.ravel(), per_cell.ravel(), self.n)
        idx = np.nonzero(acc > 0)[0]
        return idx, acc[idx] / acc[idx].sum()


#: Largest Reynolds grid accepted (cells): 4x the unknowns of a 288x96 study grid,
#: a few seconds and ~1 GB per solve; beyond it a solve exhausts memory.
MAX_GRID_CELLS = 120_000


def parse_grid(text: str) -> tuple[int, int]:
    try:
        a, b = text.lower().split('x')
        nt, nz = int(a), int(b)
    except ValueError:
        raise BearingError(f'malformed grid {text!r} (expected NTHETAxNZ, e.g. 72x24)') from None
    if nt < 8 or nz < 2:
        raise BearingError(f'grid {text} too coarse (at least 8x2)')
    if nt * nz > MAX_GRID_CELLS:
        raise BearingError(f'grid {text} has {nt * nz} cells, more than the limit of {MAX_GRID_CELLS} '
                           f'(e.g. {int(np.sqrt(MAX_GRID_CELLS * 3))}x{int(np.sqrt(MAX_GRID_CELLS / 3))})')
    return nt, nz
