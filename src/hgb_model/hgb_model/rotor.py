"""The flexible rotor: Timoshenko beam finite elements, rigid discs, linear bearings,
and the rotor-bearing eigenvalue problem (seed, section 3, Eqs. 1-4) (ROS-free).

Degrees of freedom, 4 a node, node k (from 1 at the disc end) at 4(k-1)...:
``u`` (x, m), ``v`` (y, m), ``phi_x = du/dz`` and ``phi_y = dv/dz`` (rad), so the
x-z and y-z bending planes each use the planar Timoshenko element with
(w, dw/dz).  The rotor spins at Omega about +z (from +x towards +y).

Equation of motion (Eq. 4): ``M q'' + (C + Omega G) q' + K q = 0`` with M the
translational and rotary inertia of shaft and discs (Eqs. 1-2), G the gyroscopic
matrix (skew: G[phi_x, phi_y] = +I_p), K the shaft's bending stiffness plus the
bearings' K, C the bearings' D (Eq. 3: bearing force ``f = -K q - D q'`` on the
shaft at its node, K = [[kxx, kxy], [kyx, kyy]]).

A gas bearing's K(w) and D(w) depend on the whirl frequency; each mode's
eigenvalue is then found with the coefficients evaluated at that mode's own
damped frequency |Im lambda| / 2 pi, iterated to a fixed point (``modes``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.linalg as sla
from hgb_sensors.modal import EigenvalueMode, whirl

from .files import read_yaml

TWO_PI = 2 * np.pi


class RotorError(ValueError):
    """Bad rotor data; the message names the problem."""


@dataclass(frozen=True)
class Element:
    """A shaft element: length, outer and inner diameter (m)."""

    length: float
    outer_diameter: float
    inner_diameter: float = 0.0

    @property
    def area(self) -> float:
        return np.pi / 4 * (self.outer_diameter ** 2 - self.inner_diameter ** 2)

    @property
    def inertia(self) -> float:
        """Second moment of area about a diameter (m^4)."""
        return np.pi / 64 * (self.outer_diameter ** 4 - self.inner_diameter ** 4)


@dataclass(frozen=True)
class Disc:
    """A rigid disc at a node: mass (kg), polar and diametral inertia (kg m^2)."""

    node: int
    mass: float
    Ip: float
    Id: float


@dataclass
class BearingSupport:
    """A bearing at a node.  ``coefficients(speed_rpm, whirl_hz) -> (K, D)`` (2x2,
    N/m and N s/m); constant, speed-dependent or a gas bearing model."""

    node: int
    coefficients: Callable[[float, float], tuple[np.ndarray, np.ndarray]]
    frequency_dependent: bool = False
    kind: str = 'linear'
    #: optional cheap approximation of ``coefficients`` (e.g. a spline over whirl frequency)
    approx: Callable[[float, float], tuple[np.ndarray, np.ndarray]] | None = None
    #: optional impedance Z(speed_rpm, s) at complex s (1/s), complex 2x2, force -Z e;
    #: with it, modes are exact at any damping (RotorModel.modes)
    impedance: Callable[[float, complex], np.ndarray] | None = None


def constant_bearing(kxx, kxy, kyx, kyy, cxx=0.0, cxy=0.0, cyx=0.0, cyy=0.0):
    K = np.array([[kxx, kxy], [kyx, kyy]], float)
    D = np.array([[cxx, cxy], [cyx, cyy]], float)
    return lambda speed_rpm, whirl_hz: (K, D)


@dataclass
class Rotor:
    """Shaft elements from node 1, discs and bearings; SI units."""

    E: float
    G: float
    rho: float
    elements: list[Element]
    discs: list[Disc] = field(default_factory=list)
    bearings: list[BearingSupport] = field(default_factory=list)
    source: str = ''

    def __post_init__(self):
        for name in ('E', 'G', 'rho'):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise RotorError(f'material {name} must be positive, got {v!r}')
        if not self.elements:
            raise RotorError('the shaft needs at least one element')
        for k, e in enumerate(self.elements, start=1):
            if not (e.length > 0 and e.outer_diameter > 0 and 0 <= e.inner_diameter < e.outer_diameter):
                raise RotorError(f'shaft element {k}: need length > 0 and 0 <= inner < outer diameter, '
                                 f'got {e}')
        for d in self.discs:
            self._check_node(d.node, 'disc')
            if not (d.mass >= 0 and d.Ip >= 0 and d.Id >= 0):
                raise RotorError(f'disc at node {d.node}: mass and inertias must be >= 0')
        for b in self.bearings:
            self._check_node(b.node, 'bearing')

    def _check_node(self, node, what):
        if not (isinstance(node, (int, np.integer)) and 1 <= node <= self.n_nodes):
            raise RotorError(f'{what} at unknown node {node!r} (the shaft has nodes 1..{self.n_nodes})')

    @property
    def n_nodes(self) -> int:
        return len(self.elements) + 1

    @property
    def n_dof(self) -> int:
        return 4 * self.n_nodes

    @property
    def node_positions(self) -> np.ndarray:
        return np.r_[0.0, np.cumsum([e.length for e in self.elements])]

    @property
    def shaft_mass(self) -> float:
        return float(sum(self.rho * e.area * e.length for e in self.elements))

    @property
    def nu(self) -> float:
        return self.E / (2 * self.G) - 1

    # --- element matrices ----------------------------------------------------------
    def shear_factor(self, e: Element) -> float:
        """Timoshenko shear coefficient of a (hollow) circular section (Hutchinson/Cowper form)."""
        nu = self.nu
        m = e.inner_diameter / e.outer_diameter
        m2 = m * m
        return 6 * (1 + nu) * (1 + m2) ** 2 / ((7 + 6 * nu) * (1 + m2) ** 2 + (20 + 12 * nu) * m2)

    def element_matrices(self, e: Element, timoshenko: bool = True):
        """Planar (w, dw/dz) matrices of one element: stiffness, translational mass,
        rotary inertia (all 4x4); the gyroscopic matrix is built from the rotary one."""
        L, E, I, A, rho = e.length, self.E, e.inertia, e.area, self.rho
        phi = 12 * E * I / (self.shear_factor(e) * self.G * A * L ** 2) if timoshenko else 0.0
        k = E * I / ((1 + phi) * L ** 3)
        K = k * np.array([[12, 6 * L, -12, 6 * L],
                          [6 * L, (4 + phi) * L ** 2, -6 * L, (2 - phi) * L ** 2],
                          [-12, -6 * L, 12, -6 * L],
                          [6 * L, (2 - phi) * L ** 2, -6 * L, (4 + phi) * L ** 2]])
        m1 = 13 / 35 + 7 * phi / 10 + phi ** 2 / 3
        m2 = (11 / 210 + 11 * phi / 120 + phi ** 2 / 24) * L
        m3 = 9 / 70 + 3 * phi / 10 + phi ** 2 / 6
        m4 = -(13 / 420 + 3 * phi / 40 + phi ** 2 / 24) * L
        m5 = (1 / 105 + phi / 60 + phi ** 2 / 120) * L ** 2
        m6 = -(1 / 140 + phi / 60 + phi ** 2 / 120) * L ** 2
        MT = rho * A * L / (1 + phi) ** 2 * np.array([[m1, m2, m3, m4], [m2, m5, -m4, m6],
                                                      [m3, -m4, m1, -m2], [m4, m6, -m2, m5]])
        r1 = 6 / 5
        r2 = (1 / 10 - phi / 2) * L
        r3 = (2 / 15 + phi / 6 + phi ** 2 / 3) * L ** 2
        r4 = (-1 / 30 - phi / 6 + phi ** 2 / 6) * L ** 2
        MR = rho * I / ((1 + phi) ** 2 * L) * np.array([[r1, r2, -r1, r2], [r2, r3, -r2, r4],
                                                        [-r1, -r2, r1, -r2], [r2, r4, -r2, r3]])
        return K, MT, MR

    # --- global matrices ---------------------------------------------------------------
    def matrices(self, timoshenko: bool = True, rotary_inertia: bool = True):
        """Global M, K (shaft only) and G (gyroscopic, per unit spin speed rad/s).
        ``timoshenko=False, rotary_inertia=False``: the Euler-Bernoulli beam."""
        n = self.n_dof
        M, K, G = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
        for j, e in enumerate(self.elements):
            Ke, MT, MR = self.element_matrices(e, timoshenko)
            base = 4 * j
            xs = [base + 0, base + 2, base + 4, base + 6]      # u1, phi_x1, u2, phi_x2
            ys = [base + 1, base + 3, base + 5, base + 7]      # v1, phi_y1, v2, phi_y2
            for idx in (xs, ys):
                K[np.ix_(idx, idx)] += Ke
                M[np.ix_(idx, idx)] += MT + (MR if rotary_inertia else 0.0)
            # rotary polar inertia 2 rho I couples the planes: G[x, y] = +2 MR, G[y, x] = -2 MR
            G[np.ix_(xs, ys)] += 2 * MR
            G[np.ix_(ys, xs)] -= 2 * MR
        for d in self.discs:
            b = 4 * (d.node - 1)
            M[b, b] += d.mass
            M[b + 1, b + 1] += d.mass
            M[b + 2, b + 2] += d.Id
            M[b + 3, b + 3] += d.Id
            G[b + 2, b + 3] += d.Ip
            G[b + 3, b + 2] -= d.Ip
        return M, K, G

    def bearing_matrices(self, speed_rpm: float, whirl_hz, approx: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Bearing K and D assembled at their nodes, at one whirl frequency (Hz);
        ``approx``: use the bearings' cheap approximations where they have one."""
        n = self.n_dof
        Kb, Cb = np.zeros((n, n)), np.zeros((n, n))
        for b in self.bearings:
            fn = b.approx if approx and b.approx is not None else b.coefficients
            Kc, Dc = fn(speed_rpm, float(whirl_hz))
            s = slice(4 * (b.node - 1), 4 * (b.node - 1) + 2)
            Kb[s, s] += Kc
            Cb[s, s] += Dc
        return Kb, Cb

    # --- file ------------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, d: dict, source: str = '', gas_bearing=None) -> 'Rotor':
        """From the rotor-file mapping (contract in docs/rotor.md).  ``gas_bearing``:
        a callable (speed_rpm, whirl_hz) -> (K, D) for bearings of ``type: gas``; its
        ``approx`` method, if it has one, is the cheap first stage of the eigenvalue
        iteration."""
        where = source or 'rotor'
        if not isinstance(d, dict):
            raise RotorError(f'{where}: expected a mapping with material, shaft, discs, bearings')
        for key in ('material', 'shaft'):
            if key not in d:
                raise RotorError(f'{where}: missing field {key}')
        mat = d['material']
        try:
            E, G, rho = float(mat['E']), float(mat['G']), float(mat['rho'])
        except (KeyError, TypeError, ValueError):
            raise RotorError(f'{where}: material needs numeric E, G, rho') from None
        elements = []
        for k, e in enumerate(d['shaft'] or [], start=1):
            try:
                elements.append(Element(float(e['length']), float(e['outer_diameter']),
                                        float(e.get('inner_diameter', 0.0))))
            except (KeyError, TypeError, ValueError) as exc:
                raise RotorError(f'{where}: shaft element {k} needs numeric length, outer_diameter '
                                 f'(missing or bad: {exc})') from None
        discs = []
        for k, x in enumerate(d.get('discs') or [], start=1):
            try:
                discs.append(Disc(int(x['node']), float(x['mass']), float(x['Ip']), float(x['Id'])))
            except (KeyError, TypeError, ValueError) as exc:
                raise RotorError(f'{where}: disc {k} needs node, mass, Ip, Id ({exc})') from None
        bearings = []
        for k, x in enumerate(d.get('bearings') or [], start=1):
            if 'node' not in x:
                raise RotorError(f'{where}: bearing {k} needs a node')
            node = x['node']
            if not isinstance(node, int):
                raise RotorError(f'{where}: bearing {k} node must be an integer, got {node!r}')
            if x.get('type') == 'gas':
                if gas_bearing is None:
                    raise RotorError(f'{where}: bearing {k} is a gas bearing; no gas bearing model given')
                bearings.append(BearingSupport(node, gas_bearing, True, 'gas',
                                               approx=getattr(gas_bearing, 'approx', None),
                                               impedance=getattr(gas_bearing, 'impedance', None)))
                continue
            try:
                vals = [float(x[n]) for n in ('kxx', 'kxy', 'kyx', 'kyy')]
                vals += [float(x.get(n, 0.0)) for n in ('cxx', 'cxy', 'cyx', 'cyy')]
            except KeyError as exc:
                raise RotorError(f'{where}: bearing {k} lacks {exc.args[0]}') from None
            except (TypeError, ValueError):
                raise RotorError(f'{where}: bearing {k} coefficients must be numbers') from None
            bearings.append(BearingSupport(node, constant_bearing(*vals)))
        return cls(E, G, rho, elements, discs, bearings, source)

    @classmethod
    def from_file(cls, path=None, gas_bearing=None) -> 'Rotor':
        """Read a rotor YAML; None: the rig's rotor shipped with hgb_model."""
        data, source = load_yaml(path, 'rig_rotor.yaml')
        return cls.from_dict(data, source, gas_bearing)


def load_yaml(path, default_name: str):
    """(parsed rotor file, source name); errors as RotorError."""
    return read_yaml(path, default_name, RotorError)


# --- modal analysis --------------------------------------------------------------------

@dataclass
class Mode(EigenvalueMode):
    """One mode (one of a conjugate pair): eigenvalue (1/s), its displacement shape,
    whirl; frequencies and damping factor as defined in hgb_sensors.modal."""

    eigenvalue: complex
    shape: np.ndarray
    whirl: str
    iterations: int = 0

    def to_dict(self) -> dict:
        return {'frequency_hz': self.frequency_hz, 'damped_frequency_hz': self.damped_frequency_hz,
                'damping_factor': self.damping_factor, 'whirl': self.whirl,
                'real_part': self.eigenvalue.real}


def whirl_direction(shape: np.ndarray) -> str:
    """Forward or backward (hgb_sensors.modal.whirl) from the translational amplitudes
    u, v of all nodes."""
    return whirl(shape[0::4], shape[1::4])


def state_matrix(M, C, K, Minv=None) -> np.ndarray:
    n = M.shape[0]
    Minv = np.linalg.inv(M) if Minv is None else Minv
    A = np.zeros((2 * n, 2 * n), np.result_type(C, K))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Minv @ K
    A[n:, n:] = -Minv @ C
    return A


def eigen(M, C, K, Minv=None):
    """All eigenvalues and displacement shapes of M q'' + C q' + K q = 0, from the
    first-order form x' = A x, A = [[0, I], [-M^-1 K, -M^-1 C]] (M is positive definite)."""
    n = M.shape[0]
    lam, vec = sla.eig(state_matrix(M, C, K, Minv), check_finite=False, overwrite_a=True)
    return lam, vec[:n]


def _pick(lam, vec, count=None):
    """One eigenvalue per conjugate pair (Im > 0, underdamped), ascending by |lambda|."""
    keep = np.isfinite(lam) & (lam.imag > 1e-6 * np.maximum(np.abs(lam), 1.0))
    lam, vec = lam[keep], vec[:, keep]
    order = np.argsort(np.abs(lam))
    lam, vec = lam[order], vec[:, order]
    if count is not None:
        lam, vec = lam[:count], vec[:, :count]
    return lam, vec


class RotorModel:
    """The rotor with its bearings at a speed: modes, Campbell diagram, stability.

    ``reduction=N`` projects the equations on N undamped modes of the non-rotating
    rotor (shaft and constant bearings), enriched with the static shapes of unit
    forces at the bearings and unit moments at the discs and with the
    gyroscopic response K^-1 G of the N modes: about 30 coordinates instead of
    4 x nodes for the 18-node rig, eigenvalues within ~1e-8 of the full model
    (benchmarks/bench_campbell_ross.py).  None: the full model.
    """

    def __init__(self, rotor: Rotor, timoshenko: bool = True, rotary_inertia: bool = True,
                 reduction: int | None = None):
        self.rotor = rotor
        M, Ks, G = rotor.matrices(timoshenko, rotary_inertia)
        self.basis = None
        if reduction is not None and 4 * reduction < M.shape[0]:
            self.basis = self._basis(M, Ks, G, int(reduction))
            Q = self.basis
            M, Ks, G = Q.T @ M @ Q, Q.T @ Ks @ Q, Q.T @ G @ Q
        self.M, self.Ks, self.G = M, Ks, G
        self.Minv = sla.cho_solve(sla.cho_factor(self.M), np.eye(self.M.shape[0]))

    def _basis(self, M, Ks, G, n_modes: int) -> np.ndarray:
        r = self.rotor
        Kref = Ks.copy()
        for b in r.bearings:
            if not b.frequency_dependent:
                Kc, _ = b.coefficients(0.0, 0.0)
                s = slice(4 * (b.node - 1), 4 * (b.node - 1) + 2)
                Kref[s, s] += (Kc + Kc.T) / 2
        Kref += (TWO_PI * 1.0) ** 2 * M                 # shift: free-free rotors stay invertible
        _, Phi = sla.eigh(Kref, M, subset_by_index=[0, n_modes - 1])
        dofs = [4 * (b.node - 1) + k for b in r.bearings for k in (0, 1)]
        dofs += [4 * (d.node - 1) + k for d in r.discs for k in (2, 3)]
        F = np.zeros((M.shape[0], len(dofs)))
        F[dofs, np.arange(len(dofs))] = 1.0
        static = np.linalg.solve(Kref, np.hstack([F, G @ Phi]))
        Q, _ = np.linalg.qr(np.hstack([Phi, static]))
        return Q

    def system(self, speed_rpm: float, whirl_hz=0.0, approx: bool = False):
        Kb, Cb = self.rotor.bearing_matrices(speed_rpm, whirl_hz, approx)
        if self.basis is not None:
            Q = self.basis
            Kb, Cb = Q.T @ Kb @ Q, Q.T @ Cb @ Q
        omega = speed_rpm * TWO_PI / 60
        return self.M, Cb + omega * self.G, self.Ks + Kb

    def system_at(self, speed_rpm: float, s: complex):
        """M, C, K with each bearing that has an impedance written as K_b = Z(s) - s D_b,
        D_b its damping at the whirl frequency |Im s| / 2 pi, so that the bearing term
        K_b + lambda D_b is Z(s) exactly at lambda = s (complex matrices)."""
        f = abs(s.imag) / TWO_PI
        n = self.rotor.n_dof
        Kb, Cb = np.zeros((n, n), complex), np.zeros((n, n))
        for b in self.rotor.bearings:
            Kc, Dc = b.coefficients(speed_rpm, f)
            if b.impedance is not None:
                Kc = b.impedance(speed_rpm, s) - s * Dc
            sl = slice(4 * (b.node - 1), 4 * (b.node - 1) + 2)
            Kb[sl, sl] += Kc
            Cb[sl, sl] += Dc
        if self.basis is not None:
            Q = self.basis
            Kb, Cb = Q.T @ Kb @ Q, Q.T @ Cb @ Q
        return self.M, Cb + speed_rpm * TWO_PI / 60 * self.G, self.Ks + Kb

    def _complex_stage(self, speed_rpm, target, tol_hz, max_iter):
        """The eigenvalue lambda of M l^2 + C l + K + Z(l) = 0 nearest ``target``: fixed
        point on s with the bearings' impedance at complex s (:meth:`system_at`);
        returns (lambda, shape, iterations)."""
        s = complex(target)
        for it in range(1, max_iter + 1):
            lam = sla.eigvals(state_matrix(*self.system_at(speed_rpm, s), self.Minv), check_finite=False,
                              overwrite_a=True)
            new = lam[int(np.argmin(np.abs(lam - s)))]
            done = abs(new - s) < TWO_PI * tol_hz
            s = new
            if done:
                break
        lam, vec = sla.eig(state_matrix(*self.system_at(speed_rpm, s), self.Minv), check_finite=False)
        k = int(np.argmin(np.abs(lam - s)))
        return lam[k], vec[:self.M.shape[0], k], it

    def full_shape(self, shape: np.ndarray) -> np.ndarray:
        return shape if self.basis is None else self.basis @ shape

    @property
    def frequency_dependent(self) -> bool:
        return any(b.frequency_dependent for b in self.rotor.bearings)

    def modes(self, speed_rpm: float, count: int | None = 8, tol_hz: float = 1e-6, max_iter: int = 50,
              exact: bool = True, complex_s: bool = True) -> list[Mode]:
        """Modes at a speed, ascending by natural frequency.

        With frequency-dependent bearings each mode r is a fixed point: solve the
        eigenvalue problem with the coefficients at f_r, take the eigenvalue nearest
        the previous lambda_r, set f_r = |Im lambda_r| / 2 pi, until f_r moves less
        than ``tol_hz``.  The iteration runs first on the bearings' cheap
        approximations (where they have one), then on the exact coefficients, so at
        convergence each mode's damped frequency is the whirl frequency its bearing
        coefficients were evaluated at.  ``Mode.iterations`` counts the exact steps.
        ``exact=False`` stops after the approximations (a scan; not for results).
        The damped frequency so found is exact where Re lambda = 0 only; with
        ``complex_s`` (default) a last stage evaluates the bearings that have an
        impedance at complex s = lambda (:meth:`_complex_stage`), so every eigenvalue
        is exact for any damping.
        """
        approx = any(b.approx is not None for b in self.rotor.bearings)
        extra = None if count is None else count + 4          # spare starts, should two merge
        lam, vec = _pick(*eigen(*self.system(speed_rpm, 0.0, approx), self.Minv), extra)
        if not self.frequency_dependent:
            out = []
            for j, l in enumerate(lam[:count]):
                shape = self.full_shape(vec[:, j])
                out.append(Mode(l, shape, whirl_direction(shape)))
            return out
        out: list[Mode] = []
        for j in range(lam.size):
            target, shape = lam[j], vec[:, j]
            stages = ((True, False) if exact else (True,)) if approx else (False,)
            for stage in stages:
                target, shape, it = self._fixed_point(speed_rpm, target, shape, stage, tol_hz, max_iter)
            if exact and complex_s and any(b.impedance is not None for b in self.rotor.bearings):
                target, shape, it_c = self._complex_stage(speed_rpm, target, tol_hz, max_iter)
                it += it_c
            if any(abs(m.eigenvalue - target) < 1e-7 * abs(target) for m in out):
                continue                                      # converged onto a mode already found
            shape = self.full_shape(shape)
            out.append(Mode(target, shape, whirl_direction(shape), it))
        out.sort(key=lambda m: abs(m.eigenvalue))
        return out[:count]

    def _fixed_point(self, speed_rpm, target, shape, approx, tol_hz, max_iter):
        """Solve g(f) = |Im lambda(f)| / 2 pi - f = 0 for one mode: fixed-point steps,
        accelerated by the secant method once two residuals are known.  Each step
        takes the eigenvalue nearest the mode's previous one (eigenvalues only; the
        shape is computed once at the end)."""
        f = abs(target.imag) / TWO_PI
        prev = None
        for it in range(1, max_iter + 1):
            lam = sla.eigvals(state_matrix(*self.system(speed_rpm, f, approx), self.Minv), check_finite=False,
                              overwrite_a=True)
            target = lam[int(np.argmin(np.abs(lam - target)))]
            g = abs(target.imag) / TWO_PI - f
            if abs(g) < tol_hz:
                break
            if prev is not None and g != prev[1]:
                f_new = f - g * (f - prev[0]) / (g - prev[1])
                if not (0.0 <= f_new <= 2 * (f + abs(g)) + 1.0):
                    f_new = f + g
            else:
                f_new = f + g
            prev = (f, g)
            f = f_new
        if approx:
            return target, shape, it
        lam, vec = sla.eig(state_matrix(*self.system(speed_rpm, f, approx), self.Minv), check_finite=False)
        k = int(np.argmin(np.abs(lam - target)))
        return lam[k], vec[:self.M.shape[0], k], it

    def unbalance_response(self, speed_rpm: float, node: int, unbalance_kgm: float, phase_rad: float = 0.0
                           ) -> np.ndarray:
        """Steady synchronous response to a rotating unbalance ``U = m e`` (kg m) at
        ``node``: the force ``U Omega^2 (cos(Omega t + phase), sin(Omega t + phase))``
        (forward, with the spin), the bearings at whirl frequency = spin frequency.
        Returns the complex amplitudes X of every DOF of the full rotor
        (``q(t) = Re(X e^{i Omega t})``; m, rad).  Solves
        ``(K - Omega^2 M + i Omega (C + Omega G)) X = F``."""
        omega = speed_rpm * TWO_PI / 60
        M, C, K = self.system(speed_rpm, omega / TWO_PI)
        F = np.zeros(self.rotor.n_dof, complex)
        i = 4 * (node - 1)
        F[i] = unbalance_kgm * omega ** 2 * np.exp(1j * phase_rad)
        F[i + 1] = -1j * F[i]
        Z = K - omega ** 2 * M + 1j * omega * C
        if self.basis is None:
            return np.linalg.solve(Z, F)
        return self.basis @ np.linalg.solve(Z, self.basis.T @ F)

    def campbell(self, speeds_rpm, count: int = 8, progress=None) -> list[list[Mode]]:
        res = []
        for i, s in enumerate(speeds_rpm):
            res.append(self.modes(float(s), count))
            if progress:
                progress(i + 1, len(speeds_rpm))
        return res

    def max_real_part(self, speed_rpm: float, count: int = 8, exact: bool = True) -> tuple[float, Mode]:
        """The largest real part (1/s) and its mode.  On the real-frequency fixed point:
        it vanishes where the complex-s one does (both are exact at Re lambda = 0), so
        the stability threshold is the same at a fraction of the cost."""
        ms = self.modes(speed_rpm, count, exact=exact, complex_s=False)
        m = max(ms, key=lambda m: m.eigenvalue.real)
        return m.eigenvalue.real, m

    def threshold_fast(self, lo_rpm: float, hi_rpm: float, count: int = 6, n_scan: int = 9,
                       xtol_rpm: float = 1.0, progress=None):
        """The same threshold as :meth:`threshold` on a fine grid, with few evaluations:
        a coarse scan of the largest real part on the bearings' approximations
        (``n_scan`` speeds), the first sign change checked and, if need be, moved on
        the exact coefficients, then Brent's method on the exact ones.  An unstable
        window narrower than the scan step can be missed (the fine sweep would find
        it).  Returns (speed or None, mode, scan speeds, scan real parts, evaluations)."""
        from scipy.optimize import brentq
        speeds = np.linspace(lo_rpm, hi_rpm, max(int(n_scan), 2))
        calls = [0]

        def exact(v):
            calls[0] += 1
            return self.max_real_part(float(v), count)[0]
        reals = []
        for i, v in enumerate(speeds):
            reals.append(self.max_real_part(float(v), count, exact=False)[0])
            calls[0] += 1
            if progress:
                progress(i + 1, len(speeds))
            if reals[-1] > 0:
                break
        reals = np.array(reals)
        k = len(reals) - 1
        if reals[k] <= 0:
            if exact(speeds[-1]) <= 0:
                return None, None, speeds[:len(reals)], reals, calls[0]
            k = len(speeds) - 1
        if k == 0:
            if exact(speeds[0]) > 0:
                return float(speeds[0]), self.max_real_part(float(speeds[0]), count)[1], speeds[:1], reals, calls[0]
            k = 1
        a, b = speeds[k - 1], speeds[k]
        fa, fb = exact(a), exact(b)
        while fa > 0 and k > 1:                    # the approximations put the crossing too high
            k -= 1
            b, fb = a, fa
            a = speeds[k - 1]
            fa = exact(a)
        if fa > 0:
            return float(a), self.max_real_part(float(a), count)[1], speeds[:len(reals)], reals, calls[0]
        while fb <= 0 and k < len(speeds) - 1:     # ... or too low
            k += 1
            a, fa = b, fb
            b = speeds[k]
            fb = exact(b)
        if fb <= 0:
            return None, None, speeds[:len(reals)], reals, calls[0]
        s = brentq(exact, a, b, xtol=xtol_rpm)
        return float(s), self.max_real_part(s + xtol_rpm, count)[1], speeds[:len(reals)], reals, calls[0]

    def threshold(self, speeds_rpm, count: int = 8, xtol_rpm: float = 1.0, progress=None):
        """Lowest speed where a mode's real part crosses zero: bracketed on the speed
        grid, then located by Brent's method.  Returns (speed or None, mode, real parts)."""
        from scipy.optimize import brentq
        speeds = np.asarray(speeds_rpm, float)
        reals, modes = [], []
        for i, s in enumerate(speeds):
            r, m = self.max_real_part(s, count)
            reals.append(r)
            modes.append(m)
            if progress:
                progress(i + 1, len(speeds))
        reals = np.array(reals)
        if reals[0] > 0:
            return float(speeds[0]), modes[0], reals
        idx = np.nonzero(reals > 0)[0]
        if idx.size == 0:
            return None, None, reals
        k = idx[0]
        s = brentq(lambda v: self.max_real_part(v, count)[0], speeds[k - 1], speeds[k], xtol=xtol_rpm)
        return float(s), self.max_real_part(s + xtol_rpm, count)[1], reals

