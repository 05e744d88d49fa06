"""The flexible rotor: Timoshenko beam finite elements, rigid discs, linear bearings,
their matrices and the rotor file (the paper, section 3, Eqs. 1-3) (ROS-free).  The
eigenvalue problem (Eq. 4) lives in hgb_model.rotor.modes, the stability
threshold in hgb_model.rotor.stability.

Degrees of freedom, 4 a node, node k (from 1 at the disc end) at 4(k-1)...:
``u`` (x, m), ``v`` (y, m), ``phi_x = du/dz`` and ``phi_y = dv/dz`` (rad), so the
x-z and y-z bending planes each use the planar Timoshenko element with
(w, dw/dz).  The rotor spins at Omega about +z (from +x towards +y).

M is the translational and rotary inertia of shaft and discs (Eqs. 1-2), G the
gyroscopic matrix (skew: G[phi_x, phi_y] = +I_p), K the shaft's bending stiffness
plus the bearings' K, C the bearings' D (Eq. 3: bearing force ``f = -K q - D q'``
on the shaft at its node, K = [[kxx, kxy], [kyx, kyy]]).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from hgb_model.files import read_yaml
from hgb_core.errors import ModelError
from hgb_core.inputs import quote

#: The most shaft elements (and discs, bearings) a rotor file may list: the rig's has 17;
#: the full model's 4 x nodes degrees of freedom stay a dense eigenproblem of a few seconds.
MAX_ELEMENTS = 300



class RotorError(ModelError):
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

    E: float                     # Young's modulus (Pa)
    G_s: float                   # shear modulus (Pa; 'G' in the rotor file)
    rho: float                   # density (kg/m^3)
    elements: list[Element]
    discs: list[Disc] = field(default_factory=list)
    bearings: list[BearingSupport] = field(default_factory=list)
    source: str = ''

    def __post_init__(self):
        for name, v in (('E', self.E), ('G', self.G_s), ('rho', self.rho)):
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
        return self.E / (2 * self.G_s) - 1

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
        phi = 12 * E * I / (self.shear_factor(e) * self.G_s * A * L ** 2) if timoshenko else 0.0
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

    # --- file ------------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, d: dict, source: str = '', gas_bearing=None) -> 'Rotor':  # noqa: C901 - one pass over a file or a run whose branches are its cases, tested case by case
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
        for key, limit in (('shaft', MAX_ELEMENTS), ('discs', MAX_ELEMENTS), ('bearings', MAX_ELEMENTS)):
            listed = d.get(key) or []
            if not isinstance(listed, list):
                raise RotorError(f'{where}: {key} must be a list, got {quote(listed)}')
            if len(listed) > limit:
                raise RotorError(f'{where}: {len(listed)} {key} entries, more than the limit of {limit}')
        elements = []
        for k, e in enumerate(d['shaft'] or [], start=1):
            try:
                elements.append(Element(float(e['length']), float(e['outer_diameter']),
                                        float(e.get('inner_diameter', 0.0))))
            except (KeyError, TypeError, ValueError) as exc:
                raise RotorError(f'{where}: shaft element {k} needs numeric length, outer_diameter '
                                 f'(missing or bad: {quote(str(exc))})') from None
        discs = []
        for k, x in enumerate(d.get('discs') or [], start=1):
            try:
                discs.append(Disc(int(x['node']), float(x['mass']), float(x['Ip']), float(x['Id'])))
            except (KeyError, TypeError, ValueError) as exc:
                raise RotorError(f'{where}: disc {k} needs node, mass, Ip, Id ({quote(str(exc))})') from None
        bearings = []
        for k, x in enumerate(d.get('bearings') or [], start=1):
            if 'node' not in x:
                raise RotorError(f'{where}: bearing {k} needs a node')
            node = x['node']
            if isinstance(node, bool) or not isinstance(node, int):
                raise RotorError(f'{where}: bearing {k} node must be an integer, got {quote(node)}')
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
