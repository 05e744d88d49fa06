"""The hybrid gas journal bearing: the modified Reynolds equation (MRE) of the seed,
section 3.1, Eqs. 5-19, solved by finite volumes (ROS-free).

Conventions (docs/model.md derives them)
----------------------------------------
* theta: angle on the bearing from +x (horizontal) towards +y (vertical, up), which is
  also the spin direction; z: axial, 0..L.  The unwrapped film is x = R theta.
* e = (e_x, e_y): displacement of the *journal* centre from the bearing centre (m).
  Film thickness (Eq. 10, with the journal's displacement):
  ``h = C - e_x cos(theta) - e_y sin(theta)``.
* Film force on the journal (Eqs. 17-18, with the sign that makes it the force on
  the journal): ``F = -int int (p - p_a) (cos theta, sin theta) R dtheta dz``.
  A journal pushed towards +x sees a restoring force towards -x.
* K_ij = -dF_i/de_j and D_ij = -dF_i/d(de_j/dt), so the film acts on the journal
  as ``f = -K e - D de/dt``; the impedance is ``Z(omega) = K + i omega D`` (Eq. 19
  with the minus sign of the force).

Equation (Eq. 7 with injection, Eq. 9 corrected by mass conservation)
---------------------------------------------------------------------
Isothermal ideal gas, rho = p / (R_g T).  Mass balance of a film element::

    div(p h^3 grad p) = 6 mu U d(p h)/dx + 12 mu d(p h)/dt - 12 mu R_g T m''

with m'' the injected mass flux per unit area (kg/(m^2 s)); the paper's
Hagen-Poiseuille injection velocity V_inj gives m'' = p V_inj / (R_g T), i.e. the
term ``12 mu p V_inj`` (the paper's ``12 (p / mu) V_inj`` has a spurious 1/mu).
Scaled with P = p / p_a, H = h / C, Z = z / R and the bearing number
``Lambda = 6 mu Omega R^2 / (p_a C^2)``, the mass flux is
``q = -P H^3 grad P + Lambda P H e_theta`` and each finite volume c satisfies::

    sum_faces q.n dl  +  sigma A_c d(P H)/dt  -  S_c  =  0,
    sigma = 12 mu R^2 / (p_a C^2)  (s),   S_c = 12 mu R_g T mdot_c / (p_a^2 C^3)

with mdot_c the mass flow (kg/s) injected into the cell.  The Poiseuille flux
uses ``P dP = d(P^2) / 2`` (exact on a face), the Couette flux a central
interpolation of P; P = 1 at both ends (Eq. 16), periodic in theta.

Feed models (mass flow mdot of one orifice into film pressure p, feed p_s)
-------------------------------------------------------------------------
``paper``        Eq. 8: incompressible Hagen-Poiseuille flow in the feed pipe of
                 length l and diameter d, at the film density:
                 mdot = (p / R_g T) pi d^4 (p_s - p) / (128 mu l);  S = beta P (P_s - P),
                 beta = 3 pi d^4 / (32 C^3 l).  Distributed over the orifice's cells
                 with the weights of the parabolic profile (r0^2 - r^2).
``compressible`` isothermal compressible laminar pipe flow:
                 mdot = pi d^4 (p_s^2 - p^2) / (256 mu R_g T l);  S = beta (P_s^2 - P^2) / 2.
``orifice``      inherent/orifice restrictor, isentropic nozzle with discharge
                 coefficient C_d through A = min(pi d^2 / 4, pi d h), choked below the
                 critical pressure ratio.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from hgb_injection.strategy import N_ORIFICES, StrategyError, check_pressures, resolve

from .files import read_yaml

G = 9.80665
#: The rig's static load on the gas bearing: 4 kg of shaft and disc (seed, section 4.4), N.
RIG_LOAD = (0.0, -4.0 * G)
INJECTION_MODELS = ('paper', 'compressible', 'orifice')


class BearingError(ValueError):
    """Bad bearing data or operating point; the message names the problem."""


@dataclass(frozen=True)
class Orifice:
    """An injection orifice: angle (deg, from +x towards +y), axial position of its
    centre (m from the z = 0 end), diameter (m), feed pipe length (m)."""

    angle_deg: float
    axial_position: float
    diameter: float
    feed_length: float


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
    source: str = ''

    def __post_init__(self):
        for name in ('radius', 'length', 'clearance', 'viscosity', 'ambient_pressure', 'supply_pressure',
                     'temperature', 'gas_constant', 'discharge_coefficient', 'heat_capacity_ratio'):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise BearingError(f'bearing {name} must be a positive number, got {v!r}')
        if self.supply_pressure < self.ambient_pressure:
            raise BearingError('bearing supply_pressure is below ambient_pressure (both absolute Pa)')
        if self.clearance >= self.radius:
            raise BearingError('bearing clearance must be much smaller than its radius')
        for k, o in enumerate(self.orifices, start=1):
            for name in ('diameter', 'feed_length'):
                v = getattr(o, name)
                if not (np.isfinite(v) and v > 0):
                    raise BearingError(f'orifice {k} {name} must be positive, got {v!r}')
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
        required = ('radius', 'length', 'clearance', 'viscosity', 'ambient_pressure', 'supply_pressure')
        missing = [k for k in required if k not in d]
        if missing:
            raise BearingError(f'{source or "bearing"}: missing field(s) ' + ', '.join(missing))
        known = set(required) | {'orifices', 'temperature', 'gas_constant', 'discharge_coefficient',
                                 'heat_capacity_ratio'}
        unknown = sorted(set(d) - known)
        if unknown:
            raise BearingError(f'{source or "bearing"}: unknown field(s) ' + ', '.join(unknown))
        orifices = []
        listed = d.get('orifices') or []
        if not isinstance(listed, list):
            raise BearingError(f'{source or "bearing"}: orifices must be a list of mappings '
                               f'(angle_deg, axial_position, diameter, feed_length), got {type(listed).__name__}')
        for k, o in enumerate(listed, start=1):
            try:
                orifices.append(Orifice(float(o['angle_deg']), float(o['axial_position']),
                                        float(o['diameter']), float(o['feed_length'])))
            except (KeyError, TypeError, ValueError) as exc:
                raise BearingError(f'{source or "bearing"}: orifice {k} needs numeric angle_deg, '
                                   f'axial_position, diameter, feed_length ({exc})') from None
        kw = {}
        for k in known - {'orifices'}:
            if k in d:
                try:
                    kw[k] = float(d[k])
                except (TypeError, ValueError):
                    raise BearingError(f'{source or "bearing"}: {k} must be a number, got {d[k]!r}') from None
        return cls(orifices=tuple(orifices), source=source, **kw)

    @classmethod
    def from_file(cls, path: str | Path | None = None) -> 'Bearing':
        """Read a bearing YAML file; None: the rig's bearing shipped with hgb_model."""
        data, source = read_yaml(path, 'rig_bearing.yaml', BearingError)
        return cls.from_dict(data, source)

    def with_(self, **changes) -> 'Bearing':
        return replace(self, **changes)


def feed_pressures(bearing: Bearing, strategy: str | None = None, pressures=None) -> np.ndarray:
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
    def build(cls, bearing: Bearing, n_theta: int, n_z: int, fed=None, refine: float = 6.0) -> 'Grid':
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
        G = s[:, None] ** 2 * V - V ** 3 / 3                   # antiderivative of s^2 - v^2
        per_cell = np.diff(G, axis=1)                          # (strip, z cell)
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


# --- solution objects ---------------------------------------------------------------

@dataclass
class Coefficients:
    """Bearing coefficients at one whirl frequency: K (N/m) and D (N s/m), 2x2."""

    whirl_frequency_hz: float
    K: np.ndarray
    D: np.ndarray

    @property
    def impedance(self) -> np.ndarray:
        return self.K + 1j * 2 * np.pi * self.whirl_frequency_hz * self.D


@dataclass
class StaticSolution:
    """Zeroth-order solution (Eq. 14): pressure P = p / p_a on the grid and journal position."""

    P: np.ndarray
    eps: np.ndarray              # e / C
    converged: bool
    iterations: int
    residual: float
    force: np.ndarray            # film force on the journal (N)
    mass_flow_injected: np.ndarray = field(default_factory=lambda: np.zeros(0))   # per orifice (kg/s)
    mass_flow_out: float = 0.0   # out of both ends (kg/s)


# --- the solver -----------------------------------------------------------------------

class Reynolds:
    """The MRE on a grid at one speed and set of feed pressures.

    Parameters: ``bearing``, ``grid``, ``speed_rpm``, ``feed`` per-orifice feed
    pressures (Pa, absolute; <= ambient: not fed), ``injection_model``.
    """

    def __init__(self, bearing: Bearing, grid: Grid, speed_rpm: float, feed=None,
                 injection_model: str = 'paper'):
        if injection_model not in INJECTION_MODELS:
            raise BearingError(f'unknown injection model {injection_model!r} (known: {", ".join(INJECTION_MODELS)})')
        if not np.isfinite(speed_rpm):
            raise BearingError('speed is not a finite number')
        if speed_rpm < 0:
            raise BearingError(f'speed {speed_rpm:g} rpm is negative (speeds are >= 0; the spin direction is +z)')
        self.b, self.g = bearing, grid
        self.speed_rpm = float(speed_rpm)
        self.model = injection_model
        pa = bearing.ambient_pressure
        self.feed = np.full(len(bearing.orifices), pa) if feed is None else np.asarray(feed, float)
        if self.feed.size != len(bearing.orifices):
            raise BearingError(f'{self.feed.size} feed pressures for {len(bearing.orifices)} orifices')
        if self.speed_rpm == 0 and not np.any(self.feed > pa):
            raise BearingError('no load capacity at 0 rpm with no orifice fed: the film is neither '
                               'aerodynamic (no speed) nor aerostatic (no feed); give a speed > 0 or a strategy')
        self.Lam = bearing.bearing_number(self.speed_rpm)
        self.sigma = 12 * bearing.viscosity * bearing.radius ** 2 / (pa * bearing.clearance ** 2)
        # scales: force = p_a R^2 * (nondimensional), mass flow = p_a^2 C^3 / (12 mu R_g T) * S
        self.force_scale = pa * bearing.radius ** 2
        self.mass_scale = pa ** 2 * bearing.clearance ** 3 / (12 * bearing.viscosity * bearing.gas_constant
                                                              * bearing.temperature)
        self._setup_geometry()

    # geometry that does not depend on the solution
    def _setup_geometry(self):
        g = self.g
        nt, nz = g.n_theta, g.n_z
        th, dth = g.theta, g.dtheta
        dz = g.dz
        c = np.arange(g.n).reshape(nz, nt)
        # theta faces: between cell (iz, i) and (iz, i+1), periodic; face angle theta_faces[i+1]
        self.ta = c.ravel()
        self.tb = np.roll(c, -1, axis=1).ravel()
        self.t_theta = np.tile(g.theta_faces[1:], nz)
        dist = np.tile(0.5 * (dth + np.roll(dth, -1)), nz)
        self.t_dist = dist
        self.t_len = np.repeat(dz, nt)
        # linear interpolation weights to the face
        wa = np.roll(dth, -1) / (dth + np.roll(dth, -1))
        self.t_wa = np.tile(wa, nz)
        self.t_wb = 1 - self.t_wa
        # z faces: interior between (iz, i) and (iz+1, i)
        self.za = c[:-1].ravel()
        self.zb = c[1:].ravel()
        self.z_dist = np.repeat(0.5 * (dz[:-1] + dz[1:]), nt)
        self.z_len = np.tile(dth, nz - 1)
        self.z_theta = np.tile(th, nz - 1)
        # boundary faces at z = 0 and z = L (P = 1)
        self.ba = np.r_[c[0], c[-1]]
        self.b_dist = np.r_[np.full(nt, dz[0] / 2), np.full(nt, dz[-1] / 2)]
        self.b_len = np.r_[dth, dth]
        self.b_theta = np.r_[th, th]
        self.cell_theta = np.tile(th, nz)
        self.area = g.area()
        self.cos, self.sin = np.cos(self.cell_theta), np.sin(self.cell_theta)
        # the Jacobian's sparsity pattern is fixed: map each entry to its CSC slot once
        n = g.n
        rows = np.concatenate([self.ta, self.ta, self.tb, self.tb, self.za, self.za, self.zb, self.zb,
                               self.ba, np.arange(n)])
        cols = np.concatenate([self.ta, self.tb, self.ta, self.tb, self.za, self.zb, self.za, self.zb,
                               self.ba, np.arange(n)])
        key, self._slot = np.unique(cols.astype(np.int64) * n + rows, return_inverse=True)
        self._nnz = key.size
        self._indices = (key % n).astype(np.int32)
        self._indptr = np.searchsorted(key // n, np.arange(n + 1)).astype(np.int32)
        self._trig = [tuple(f(a) for a in (self.t_theta, self.z_theta, self.b_theta, self.cell_theta))
                      for f in (np.cos, np.sin)]
        # injection: per orifice, cells and weights, beta
        b = self.b
        C, pa = b.clearance, b.ambient_pressure
        self.src = []
        for (cells, w), o, pf in zip(g.weights, b.orifices, self.feed):
            if pf <= pa * (1 + 1e-12):
                continue                      # valve closed: no flow
            beta = 3 * np.pi * o.diameter ** 4 / (32 * C ** 3 * o.feed_length)
            self.src.append((cells, w, beta, pf / pa, o))

    def _scatter(self, Ft, Fz, Fb) -> np.ndarray:
        """Net outflow per cell from face fluxes (theta faces, interior z faces, end faces)."""
        n = self.g.n
        return (np.bincount(self.ta, Ft, n) - np.bincount(self.tb, Ft, n) + np.bincount(self.za, Fz, n)
                - np.bincount(self.zb, Fz, n) + np.bincount(self.ba, Fb, n))

    def film(self, eps, theta) -> np.ndarray:
        """H = h / C at angles theta for eps = e / C (journal displacement)."""
        return 1.0 - eps[0] * np.cos(theta) - eps[1] * np.sin(theta)

    # --- injection source S_c(P, H) and its derivatives ---------------------------
    def _source(self, P, H):
        """Per-cell source S (nondimensional), dS/dP, dS/dH and per-orifice mass flows (kg/s)."""
        n = self.g.n
        S, dP, dH = np.zeros(n), np.zeros(n), np.zeros(n)
        flows = np.zeros(len(self.b.orifices))
        b = self.b
        for cells, w, beta, Ps, o in self.src:
            p, h = P[cells], H[cells]
            if self.model == 'paper':
                s, sp_, sh = beta * p * (Ps - p), beta * (Ps - 2 * p), 0 * p
            elif self.model == 'compressible':
                s, sp_, sh = 0.5 * beta * (Ps ** 2 - p ** 2), -beta * p, 0 * p
            else:
                s, sp_, sh = self._orifice_source(p, h, Ps, o)
            S[cells] += w * s
            dP[cells] += w * sp_
            dH[cells] += w * sh
            k = b.orifices.index(o)
            flows[k] = float(np.sum(w * s)) * self.mass_scale
        return S, dP, dH, flows

    def _orifice_source(self, P, H, Ps, o: Orifice):
        """Isentropic orifice with discharge coefficient, choked flow, area min(pi d^2/4, pi d h);
        nondimensional source and derivatives.  Reverse flow (film above feed) is
        treated symmetrically; a linear law near zero pressure difference keeps the
        flow differentiable."""
        b = self.b
        k = b.heat_capacity_ratio
        RT = b.gas_constant * b.temperature
        C, pa, d = b.clearance, b.ambient_pressure, o.diameter
        rc = (2 / (k + 1)) ** (k / (k - 1))
        coef = np.sqrt(2 * k / ((k - 1) * RT))

        def phi(r):
            r = np.clip(r, rc, 1.0)
            val = np.sqrt(np.maximum(r ** (2 / k) - r ** ((k + 1) / k), 0.0))
            return val

        def dphi(r):
            inside = (r > rc) & (r < 1)
            rr = np.clip(r, rc, 1.0)
            v = np.sqrt(np.maximum(rr ** (2 / k) - rr ** ((k + 1) / k), 1e-300))
            dv = ((2 / k) * rr ** (2 / k - 1) - ((k + 1) / k) * rr ** (1 / k)) / (2 * v)
            return np.where(inside, dv, 0.0)

        r_lin = 0.995
        area_o = np.pi * d ** 2 / 4
        area_c = np.pi * d * H * C
        use_c = area_c < area_o
        A = np.where(use_c, area_c, area_o)
        dA_dH = np.where(use_c, np.pi * d * C, 0.0)
        scale = 12 * b.viscosity * RT / (pa ** 2 * C ** 3)
        fwd = P <= Ps
        up = np.where(fwd, Ps, P) * pa          # upstream pressure (Pa)
        r = np.where(fwd, P / Ps, Ps / P)       # downstream / upstream
        sign = np.where(fwd, 1.0, -1.0)
        # mdot = sign * Cd A up coef phi(r); near r = 1 a straight line to 0 (same value at r_lin)
        lin = r > r_lin
        phi_lin = phi(np.array(r_lin)) * (1 - r) / (1 - r_lin)
        ph = np.where(lin, phi_lin, phi(r))
        dph_dr = np.where(lin, -phi(np.array(r_lin)) / (1 - r_lin), dphi(r))
        m = sign * b.discharge_coefficient * A * up * coef * ph
        # derivatives wrt P (film pressure, nondimensional)
        # forward: up = Ps pa const, r = P / Ps -> dm/dP = Cd A Ps pa coef dph/dr / Ps
        # reverse: up = P pa, r = Ps / P -> dm/dP = -Cd A coef pa (ph + P dph/dr * (-Ps / P^2))
        dm_fwd = b.discharge_coefficient * A * pa * coef * dph_dr
        dm_rev = -b.discharge_coefficient * A * pa * coef * (ph - dph_dr * Ps / np.maximum(P, 1e-300))
        dm_dP = np.where(fwd, dm_fwd, dm_rev)
        dm_dH = m / A * dA_dH
        return scale * m, scale * dm_dP, scale * dm_dH

    # --- residual and Jacobians ---------------------------------------------------
    def assemble(self, P, eps, jacobian: bool = True):
        """Residual R (outflow - source per cell) and its derivatives:
        J = dR/dP (sparse), dR/deps (n x 2), with the per-orifice mass flows (kg/s)."""
        Lam = self.Lam
        (ct, cz, cb, cc), (st, sz, sb, sc) = self._trig
        ex, ey = eps
        Ht, Hz, Hb, Hc = 1 - ex * ct - ey * st, 1 - ex * cz - ey * sz, 1 - ex * cb - ey * sb, 1 - ex * cc - ey * sc
        Pa_, Pb_ = P[self.ta], P[self.tb]
        # theta faces: q = -H^3 (Pb^2 - Pa^2) / (2 dist) + Lam H (wa Pa + wb Pb), times face length
        Pf = self.t_wa * Pa_ + self.t_wb * Pb_
        Ft = self.t_len * (-Ht ** 3 * (Pb_ ** 2 - Pa_ ** 2) / (2 * self.t_dist) + Lam * Ht * Pf)
        Za, Zb = P[self.za], P[self.zb]
        Fz = self.z_len * (-Hz ** 3 * (Zb ** 2 - Za ** 2) / (2 * self.z_dist))
        Pbnd = P[self.ba]
        Fb = self.b_len * (-Hb ** 3 * (1.0 - Pbnd ** 2) / (2 * self.b_dist))     # outward through the end
        n = self.g.n
        R = self._scatter(Ft, Fz, Fb)
        S, dS_dP, dS_dH, flows = self._source(P, Hc)
        R -= S
        self._last_outflow = float(np.sum(Fb)) * self.mass_scale
        if not jacobian:
            return R, None, None, flows
        # dF/dP on theta faces
        dFt_a = self.t_len * (Ht ** 3 * Pa_ / self.t_dist + Lam * Ht * self.t_wa)
        dFt_b = self.t_len * (-Ht ** 3 * Pb_ / self.t_dist + Lam * Ht * self.t_wb)
        dFz_a = self.z_len * (Hz ** 3 * Za / self.z_dist)
        dFz_b = self.z_len * (-Hz ** 3 * Zb / self.z_dist)
        dFb = self.b_len * (Hb ** 3 * Pbnd / self.b_dist)
        vals = np.concatenate([dFt_a, dFt_b, -dFt_a, -dFt_b, dFz_a, dFz_b, -dFz_a, -dFz_b, dFb, -dS_dP])
        J = sp.csc_matrix((np.bincount(self._slot, vals, self._nnz), self._indices, self._indptr), shape=(n, n))
        # dF/dH times dH/deps (dH/deps_x = -cos, dH/deps_y = -sin)
        dFt_H = self.t_len * (-3 * Ht ** 2 * (Pb_ ** 2 - Pa_ ** 2) / (2 * self.t_dist) + Lam * Pf)
        dFz_H = self.z_len * (-3 * Hz ** 2 * (Zb ** 2 - Za ** 2) / (2 * self.z_dist))
        dFb_H = self.b_len * (-3 * Hb ** 2 * (1.0 - Pbnd ** 2) / (2 * self.b_dist))
        dR_deps = np.zeros((n, 2))
        for j, trig in enumerate(self._trig):
            col = self._scatter(dFt_H * -trig[0], dFz_H * -trig[1], dFb_H * -trig[2])
            col -= dS_dH * -trig[3]
            dR_deps[:, j] = col
        return R, J, dR_deps, flows

    def force_nd(self, P) -> np.ndarray:
        """Film force on the journal / (p_a R^2), Eqs. 17-18 with the journal's sign."""
        q = (P - 1.0) * self.area
        return -np.array([q @ self.cos, q @ self.sin])

    def force_matrix(self) -> np.ndarray:
        """d(force_nd)/dP, 2 x n."""
        return -np.vstack([self.area * self.cos, self.area * self.sin])

    # --- zeroth order (Eq. 14) ------------------------------------------------------
    def solve(self, eps, P0=None, tol: float = 1e-10, max_iter: int = 60) -> StaticSolution:
        """Newton's method with a sparse direct solve (SuperLU) at a fixed journal position.

        Globalised by backtracking on the residual.  Without a start, the paper's
        feed model starts from the compressible model's solution: the paper's source
        grows with film pressure (its density factor) below half the feed pressure,
        which sends Newton's method from P = 1 the wrong way.
        """
        eps = np.asarray(eps, float)
        if np.hypot(*eps) >= 1.0:
            raise BearingError(f'eccentricity ratio {np.hypot(*eps):.3f} >= 1: the journal touches the bearing')
        if P0 is None:
            P0 = self._start(eps, tol, max_iter)
        P, converged, it, res = self._newton(eps, np.array(P0, float), tol, max_iter)
        return self._static(P, eps, converged, it, res)

    def _start(self, eps, tol: float = 1e-10, max_iter: int = 60) -> np.ndarray:
        """Newton's starting pressure: ambient, or for the paper's feed model the
        compressible model's solution (see :meth:`solve`)."""
        P0 = np.ones(self.g.n)
        if self.src and self.model == 'paper':
            self.model = 'compressible'
            try:
                P0 = self._newton(eps, P0, tol, max_iter)[0]
            finally:
                self.model = 'paper'
        return P0

    def _newton(self, eps, P, tol, max_iter):
        R, J, _, _ = self.assemble(P, eps)
        scale = self._residual_scale()
        res = np.max(np.abs(R)) / scale
        converged, it = res < tol, 0
        while not converged and it < max_iter:
            it += 1
            dP = spla.splu(J, permc_spec='MMD_AT_PLUS_A').solve(-R)
            res0 = np.max(np.abs(R))
            step = 1.0
            for _ in range(12):
                Pn = P + step * dP
                if np.all(Pn > 0):
                    Rn, Jn, _, _ = self.assemble(Pn, eps)
                    if np.max(np.abs(Rn)) < res0:
                        break
                step *= 0.5
            else:
                if not np.all(Pn > 0):
                    break
            P, R, J = Pn, Rn, Jn
            res = np.max(np.abs(R)) / scale
            converged = res < tol or (step == 1.0 and np.max(np.abs(dP)) < 1e-13 * np.max(P))
        return P, converged, it, res

    def _residual_scale(self) -> float:
        s = np.max(self.area) * max(1.0, self.Lam)
        for _, _, beta, Ps, _ in self.src:
            s = max(s, beta * Ps ** 2 * 1e-3)
        return s

    def _static(self, P, eps, converged, it, res) -> StaticSolution:
        R, _, _, flows = self.assemble(P, eps, jacobian=False)
        return StaticSolution(P=P, eps=np.asarray(eps, float), converged=converged, iterations=it, residual=res,
                              force=self.force_nd(P) * self.force_scale, mass_flow_injected=flows,
                              mass_flow_out=self._last_outflow)

    def equilibrium(self, load=RIG_LOAD, eps0=None, P0=None, tol: float = 1e-8) -> StaticSolution:
        """Journal position where the film force balances the static load (N) on the journal.

        Newton's method on pressure and position together (the bordered system
        ``[[dR/dP, dR/deps], [dF/dP, 0]]``, one sparse LU an iteration), globalised
        by backtracking on the scaled residual; should it stall, a nested Newton
        on the position alone (each step a converged pressure solve) takes over.
        """
        load_nd = np.asarray(load, float) / self.force_scale
        wmag = np.hypot(*load_nd)
        if eps0 is None:
            eps0 = np.zeros(2) if wmag == 0 else 0.1 * load_nd / wmag
        eps = np.array(eps0, float)
        if P0 is None and self.src and self.model == 'paper':
            # the coupled Newton starts from the compressible model's field directly
            start = self._static(self._start(eps), eps, True, 0, np.nan)
        else:
            start = self.solve(eps, P0)
        fscale = max(wmag, 1e-6 * np.sum(self.area))
        sol = self._coupled(start, load_nd, fscale, tol)
        if sol is None:
            sol = self._nested(start, load_nd, fscale, tol)
        return sol

    def _coupled(self, start: StaticSolution, load_nd, fscale, tol, max_iter: int = 30):
        n = self.g.n
        Fm = sp.csc_matrix(self.force_matrix())
        rscale = self._residual_scale()
        P, eps = start.P.copy(), start.eps.copy()
        total = start.iterations

        def scaled(P, eps, jac=True):
            R, J, dRe, _ = self.assemble(P, eps, jacobian=jac)
            f = self.force_nd(P) + load_nd
            return np.r_[R / rscale, f / fscale], J, dRe

        r, J, dRe = scaled(P, eps)
        for _ in range(max_iter):
            if np.max(np.abs(r)) < tol:
                sol = self._static(P, eps, True, total, float(np.max(np.abs(r[:n]))))
                return sol
            A = sp.bmat([[J, sp.csc_matrix(dRe)], [Fm, None]], format='csc')
            d = spla.splu(A, permc_spec='MMD_AT_PLUS_A').solve(-np.r_[r[:n] * rscale, r[n:] * fscale])
            total += 1
            dP, de = d[:n], d[n:]
            step = min(1.0, 0.25 / max(np.hypot(*de), 1e-300))
            m0 = np.linalg.norm(r)
            for _ in range(20):
                Pn, en = P + step * dP, eps + step * de
                if np.hypot(*en) < 0.97 and np.all(Pn > 0):
                    rn, Jn, dRn = scaled(Pn, en)
                    if np.linalg.norm(rn) < m0:
                        break
                step *= 0.5
            else:
                return None
            P, eps, r, J, dRe = Pn, en, rn, Jn, dRn
        return None

    def _nested(self, sol: StaticSolution, load_nd, fscale, tol, max_iter: int = 40) -> StaticSolution:
        Fm = self.force_matrix()
        eps = sol.eps.copy()
        total = sol.iterations
        for _ in range(max_iter):
            fres = sol.force / self.force_scale + load_nd
            if np.max(np.abs(fres)) < tol * fscale and sol.converged:
                sol.iterations = total
                return sol
            _, J, dRe, _ = self.assemble(sol.P, sol.eps)
            dFde = Fm @ spla.splu(J, permc_spec='MMD_AT_PLUS_A').solve(-dRe)
            try:
                de = np.linalg.solve(dFde, -fres)
            except np.linalg.LinAlgError:
                de = -fres / max(np.max(np.abs(np.diag(dFde))), 1e-12)
            step = min(1.0, 0.3 / max(np.hypot(*de), 1e-300))
            f0 = np.hypot(*fres)
            for _ in range(30):
                e_new = eps + step * de
                if np.hypot(*e_new) < 0.97:
                    trial = self.solve(e_new, sol.P)
                    total += trial.iterations
                    if trial.converged and np.hypot(*(trial.force / self.force_scale + load_nd)) < f0:
                        break
                step *= 0.5
            else:
                if f0 < 1e-6 * fscale and sol.converged:     # at the solver's round-off
                    sol.iterations = total
                    return sol
                raise BearingError('no equilibrium found inside the clearance: the load is too large for the '
                                   f'bearing at {self.speed_rpm:.0f} rpm and these feed pressures')
            eps, sol = e_new, trial
        sol.converged = False
        sol.iterations = total
        return sol

    # --- first order (Eq. 15 corrected) -------------------------------------------
    def coefficients(self, sol: StaticSolution, whirl_hz) -> list[Coefficients]:
        """K and D at each whirl frequency (Hz) about a zeroth-order solution.

        For unit perturbations of e_x, e_y at e^{i w t}:
        (dR/dP + i w sigma A H0) P_j = -(dR/de_j + i w sigma A P0 dH/de_j), then
        K + i w D = -dF/de = -(p_a R^2 / C) dF_nd/dP . P_j.
        """
        P0, eps = sol.P, sol.eps
        _, J, dRe, _ = self.assemble(P0, eps)
        H0 = self.film(eps, self.cell_theta)
        dH = np.vstack([-self.cos, -self.sin]).T
        Fm = self.force_matrix()
        out = []
        for f in np.atleast_1d(whirl_hz):
            w = 2 * np.pi * float(f)
            if w == 0:
                Pj = spla.splu(J, permc_spec='MMD_AT_PLUS_A').solve(-dRe)
            else:
                A = (J + sp.diags(1j * w * self.sigma * self.area * H0)).tocsc()
                rhs = -(dRe + 1j * w * self.sigma * (self.area * P0)[:, None] * dH)
                Pj = spla.splu(A, permc_spec='MMD_AT_PLUS_A').solve(rhs.astype(complex))
            Z = -(Fm @ Pj) * self.force_scale / self.b.clearance
            K = Z.real.copy()
            D = Z.imag / w if w != 0 else self._damping_limit(P0, eps, J, dRe, H0, dH, Fm)
            out.append(Coefficients(float(f), K, D))
        return out

    def _damping_limit(self, P0, eps, J, dRe, H0, dH, Fm) -> np.ndarray:
        """D at w -> 0: the derivative of Im Z at w = 0 (first order in i w of the
        perturbation equations): J P1 = -(sigma A H0 P0' + sigma A P0 dH), P0' = J^-1(-dRe)."""
        lu = spla.splu(J, permc_spec='MMD_AT_PLUS_A')
        Pq = lu.solve(-dRe)
        P1 = lu.solve(-(self.sigma * (self.area * H0)[:, None] * Pq
                        + self.sigma * (self.area * P0)[:, None] * dH))
        return -(Fm @ P1) * self.force_scale / self.b.clearance

    # --- unsteady (an independent check of D) ---------------------------------------
    def transient(self, eps_of_t, t_end: float, dt: float, sol0: StaticSolution | None = None):
        """Time integration of the nonlinear MRE (second-order backward differences,
        the first step backward Euler) for a prescribed journal motion eps(t) (e / C);
        returns the times (s) and film forces (N).  An independent check of D."""
        eps = np.asarray(eps_of_t(0.0), float)
        P = (sol0.P if sol0 is not None else self.solve(eps).P).copy()
        m_prev = None                                   # P H one step back
        m_now = P * self.film(eps, self.cell_theta)
        times, forces = [0.0], [self.force_nd(P) * self.force_scale]
        steps = int(round(t_end / dt))
        for k in range(1, steps + 1):
            t = k * dt
            eps_n = np.asarray(eps_of_t(t), float)
            H = self.film(eps_n, self.cell_theta)
            if m_prev is None:
                a0, hist = 1.0 / dt, m_now / dt
            else:
                a0, hist = 1.5 / dt, (2.0 * m_now - 0.5 * m_prev) / dt
            Pn = P.copy()
            for _ in range(30):
                R, J, _, _ = self.assemble(Pn, eps_n)
                R = R + self.sigma * self.area * (a0 * Pn * H - hist)
                J = (J + sp.diags(self.sigma * self.area * a0 * H)).tocsc()
                d = spla.splu(J, permc_spec='MMD_AT_PLUS_A').solve(-R)
                Pn += d
                if np.max(np.abs(d)) < 1e-13:
                    break
            m_prev, m_now = m_now, Pn * H
            P = Pn
            times.append(t)
            forces.append(self.force_nd(P) * self.force_scale)
        return np.array(times), np.array(forces)

    def sector_force(self, P, centre_deg: float, half_width_deg: float = 45.0) -> np.ndarray:
        """Film force on the journal from the sector centre +- half width (N): x, y."""
        d = (np.rad2deg(self.cell_theta) - centre_deg + 180) % 360 - 180
        m = np.abs(d) < half_width_deg
        q = (P - 1.0) * self.area * m
        return -np.array([q @ self.cos, q @ self.sin]) * self.force_scale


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
            'coefficients': [{'whirl_frequency_hz': c.whirl_frequency_hz, 'K': c.K.tolist(), 'D': c.D.tolist()}
                             for c in self.coefficients],
            'grid': f'{self.grid[0]}x{self.grid[1]}', 'converged': bool(self.converged),
        }


DEFAULT_GRID = (72, 24)


class BearingModel:
    """The bearing at any operating point, with the mesh built once and the
    coefficients cached over (speed, feed pressures, whirl frequency, load)."""

    def __init__(self, bearing: Bearing, grid=DEFAULT_GRID, injection_model: str = 'paper'):
        if isinstance(grid, str):
            grid = parse_grid(grid)
        if injection_model not in INJECTION_MODELS:
            raise BearingError(f'unknown injection model {injection_model!r} (known: {", ".join(INJECTION_MODELS)})')
        self.bearing = bearing
        self.grid_shape = tuple(grid)
        self._grids: dict = {}
        self.grid = self.grid_for(None)
        self.injection_model = injection_model
        self._cache: dict = {}
        self._warm: dict = {}
        self._reynolds: dict = {}                # (speed, feed) -> Reynolds: its set-up is reused

    @classmethod
    def from_file(cls, path=None, grid=DEFAULT_GRID, injection_model='paper') -> 'BearingModel':
        return cls(Bearing.from_file(path), grid, injection_model)

    def grid_for(self, feed) -> Grid:
        """The mesh for a set of feed pressures: refined around the fed orifices."""
        pa = self.bearing.ambient_pressure
        fed = tuple(True for _ in self.bearing.orifices) if feed is None else \
            tuple(bool(p > pa * (1 + 1e-12)) for p in feed)
        if fed not in self._grids:
            self._grids[fed] = Grid.build(self.bearing, *self.grid_shape, fed=fed)
        return self._grids[fed]

    def reynolds(self, speed_rpm: float, feed=None) -> Reynolds:
        return Reynolds(self.bearing, self.grid_for(feed), speed_rpm, feed, self.injection_model)

    def operating_point(self, speed_rpm: float, feed=None, whirl_hz=(0.0,), load=RIG_LOAD,
                        eccentricity=None, strategy: str | None = None) -> OperatingPoint:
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
        rkey = key[:2]
        if rkey not in self._reynolds:
            self._reynolds[rkey] = self.reynolds(speed_rpm, feed)
        rey = self._reynolds[rkey]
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
                warm = self._warm.get(tuple(np.round(feed, 3)))
                sol = rey.equilibrium(load, *(warm or (None, None)))
                if sol.converged:
                    self._warm[tuple(np.round(feed, 3))] = (sol.eps, sol.P)
            self._cache[key] = sol
        todo = [f for f in whirl_hz if (key, float(f)) not in self._cache]
        if todo:
            for c in rey.coefficients(sol, todo):
                self._cache[(key, c.whirl_frequency_hz)] = c
        coefs = [self._cache[(key, float(f))] for f in whirl_hz]
        op = OperatingPoint(speed_rpm=float(speed_rpm), bearing_number=rey.Lam, eccentricity=sol.eps * b.clearance,
                            force=sol.force, coefficients=coefs, mass_flow_injected=sol.mass_flow_injected,
                            mass_flow_out=sol.mass_flow_out, converged=sol.converged, iterations=sol.iterations,
                            grid=self.grid_shape, feed=feed, clearance=b.clearance, solution=sol)
        return op
