"""The OpenFOAM case of one orifice's injection zone, from the project's bearing file.

Geometry (see the package docstring for the axes): the film of thickness ``h``
(the clearance less the journal's displacement towards the orifice, constant
over the segment as in the seed's CFD) under a half orifice bore of diameter
``d`` whose length is the pocket's (``pocket_volume / (pi d^2 / 4)``, or ``d``
when the bearing file gives no pocket).  blockMesh builds it from 16 hexahedral
blocks: a half O-grid around the orifice axis (the bore and the film below it),
a ring from the bore's edge out to a half square of side ``2 b``, and five
blocks to the segment's edges.  Cells are graded towards the bore's edge (where
the jet turns into the film, the seed's "curtain"), towards both walls through
the film and towards the film up the bore.

Boundary conditions and numerics are the seed's Table 1 (``SEED_TABLE1``):
fixed pressure and 288 K at the inlet, 100 kPa and 290 K at the outlet,
laminar flow (``CaseSpec.reynolds_numbers`` shows why), rhoSimpleFoam with
SIMPLE, Gauss linear / upwind / linear corrected, the listed relaxation factors
and residual targets.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..geometry import Bearing, BearingError
from .foam import Raw, dictionary

#: The seed's Table 1 and section 3.2.3 (pressures Pa absolute, temperatures K).
SEED_TABLE1 = {
    'inlet_temperature': 288.0,
    'outlet_pressure': 100e3,
    'outlet_temperature': 290.0,
    'relaxation': {'fields': {'p': 0.1, 'rho': 0.7}, 'equations': {'U': 0.9, 'h': 0.7}},
    'residuals': {'p': 1e-4, 'U': 1e-6, 'h': 1e-6},
    'cells': 145600,
}
#: Universal gas constant, J/(mol K).
R_UNIVERSAL = 8.314462618
#: Specific heat of air at constant pressure (J/(kg K)) and Prandtl number.
CP_AIR = 1005.0
PRANDTL_AIR = 0.71
#: Default cell count of ``case`` (a mesh of the study in docs/cfd.md).
DEFAULT_CELLS = 4000
#: The mesh's proportions (multiples of the orifice radius r0) and gradings.
INNER_HALF_SIDE = 0.5       # inner square of the O-grid, x r0
RING_HALF_SIDE = 3.0        # outer half square around the orifice, x r0
GRADING_RING = 4.0          # ring cells: outer / inner (at the bore's edge)
GRADING_OUTER = 6.0         # outer blocks: far / near the orifice
GRADING_FILM = 3.0          # film: mid-film / wall cell
GRADING_BORE = 5.0          # bore: inlet end / film end


class CaseError(ValueError):
    """A case that cannot be built; the message names the problem."""


@dataclass(frozen=True)
class Counts:
    """Cells along the mesh's edges: n1 along 45 deg of the bore's edge (90 deg
    take 2 n1), nr1 from the O-grid's square to the bore's edge, nr2 across the
    ring, nx and nz from the ring to the cyclic and outlet edges, ny through
    the film, nb up the bore."""

    n1: int
    nr1: int
    nr2: int
    nx: int
    nz: int
    ny: int
    nb: int

    @classmethod
    def scaled(cls, f: float) -> 'Counts':
        r = lambda base, low=2: max(low, int(round(base * f)))  # noqa: E731
        return cls(n1=r(3), nr1=r(3), nr2=r(6), nx=r(6), nz=r(6), ny=r(4, 4), nb=r(5, 3))

    @property
    def planform(self) -> int:
        n1 = self.n1
        disk = 2 * n1 * n1 + 4 * n1 * self.nr1
        return disk + 4 * n1 * self.nr2 + 2 * self.nx * n1 + 2 * n1 * self.nz + 2 * self.nx * self.nz

    @property
    def disk(self) -> int:
        return 2 * self.n1 * self.n1 + 4 * self.n1 * self.nr1

    @property
    def cells(self) -> int:
        return self.planform * self.ny + self.disk * self.nb

    @classmethod
    def for_cells(cls, n: int) -> 'Counts':
        """The counts whose total is nearest ``n`` (cells grow about as f^3)."""
        if not (isinstance(n, int) and 500 <= n <= 5_000_000):
            raise CaseError(f'--cells must be an integer in 500..5000000, got {n!r}')
        best = None
        for f in np.geomspace(0.3, 40, 600):
            c = cls.scaled(float(f))
            if best is None or abs(c.cells - n) < abs(best.cells - n):
                best = c
        return best


@dataclass(frozen=True)
class CaseSpec:
    """One CFD operating point: SI units, pressures absolute.  ``film_thickness``
    is h at the orifice (m); ``bore_length`` the orifice bore modelled (m)."""

    radius: float
    length: float
    clearance: float
    film_thickness: float
    orifice: int
    orifice_angle_deg: float
    orifice_diameter: float
    bore_length: float
    inlet_pressure: float
    speed_rpm: float
    eccentricity: tuple[float, float]
    viscosity: float
    gas_constant: float
    inlet_temperature: float = SEED_TABLE1['inlet_temperature']
    outlet_pressure: float = SEED_TABLE1['outlet_pressure']
    outlet_temperature: float = SEED_TABLE1['outlet_temperature']
    counts: Counts = field(default_factory=lambda: Counts.for_cells(DEFAULT_CELLS))
    bearing_source: str = ''

    @classmethod
    def from_bearing(cls, bearing: Bearing, pressure: float, speed_rpm: float = 0.0,
                     eccentricity=(0.0, 0.0), cells: int = DEFAULT_CELLS, orifice: int = 1) -> 'CaseSpec':
        b = bearing
        if not b.orifices:
            raise CaseError(f'{b.source or "the bearing"} has no orifices')
        if not 1 <= orifice <= len(b.orifices):
            raise CaseError(f'--orifice must be 1..{len(b.orifices)}, got {orifice}')
        o = b.orifices[orifice - 1]
        if not math.isclose(o.axial_position, b.length / 2, rel_tol=0, abs_tol=1e-9):
            raise CaseError(f'orifice {orifice} is at z = {o.axial_position} m, not at mid-length '
                            f'{b.length / 2} m: the case uses the mid-plane as a symmetry plane')
        angles = sorted(x.angle_deg % 360 for x in b.orifices)
        spacing = np.diff(angles + [angles[0] + 360])
        if not np.allclose(spacing, 360 / len(angles), atol=1e-6):
            raise CaseError('the orifices are not evenly spaced: the case needs its periodic (cyclic) segment')
        if not (np.isfinite(pressure) and pressure > SEED_TABLE1['outlet_pressure']):
            raise CaseError(f'--pressure must be an absolute pressure above the outlet\'s '
                            f'{SEED_TABLE1["outlet_pressure"]:.0f} Pa, got {pressure!r}')
        if not (np.isfinite(speed_rpm) and 0 <= speed_rpm <= 100000):
            raise CaseError(f'--speed must be 0..100000 rpm, got {speed_rpm!r}')
        ex, ey = (float(v) for v in eccentricity)
        if not (np.isfinite(ex) and np.isfinite(ey)) or math.hypot(ex, ey) >= b.clearance:
            raise CaseError(f'--eccentricity ({ex}, {ey}) m is not inside the clearance {b.clearance} m')
        a = math.radians(o.angle_deg)
        h = b.clearance - (ex * math.cos(a) + ey * math.sin(a))
        area = math.pi * o.diameter ** 2 / 4
        bore = o.pocket_volume / area if o.pocket_volume > 0 else o.diameter
        n_orifices = len(b.orifices)
        if n_orifices != 4:
            raise CaseError(f'the case is a quarter bearing: it needs 4 orifices, the bearing has {n_orifices}')
        return cls(radius=b.radius, length=b.length, clearance=b.clearance, film_thickness=h,
                   orifice=orifice, orifice_angle_deg=o.angle_deg, orifice_diameter=o.diameter,
                   bore_length=bore, inlet_pressure=float(pressure), speed_rpm=float(speed_rpm),
                   eccentricity=(ex, ey), viscosity=b.viscosity, gas_constant=b.gas_constant,
                   counts=Counts.for_cells(cells), bearing_source=b.source)

    # -- derived geometry, m ------------------------------------------------------------
    @property
    def half_width(self) -> float:
        """Half the segment's circumferential length: pi R / 4 (a quarter of the bearing)."""
        return math.pi * self.radius / 4

    @property
    def half_length(self) -> float:
        return self.length / 2

    @property
    def surface_speed(self) -> float:
        """Omega R (m/s)."""
        return self.speed_rpm * math.pi / 30 * self.radius

    @property
    def symmetry_factor(self) -> int:
        """The case models half the segment (z >= 0): forces and flows of the whole
        quarter bearing are twice the case's."""
        return 2

    def reynolds_numbers(self, mass_flow: float) -> dict:
        """Reynolds numbers for a quarter-bearing mass flow (kg/s): in the bore
        (4 m / (pi d mu)) and in the film where the jet enters it (m / (pi d mu):
        per unit curtain circumference, on the film thickness), and the Couette
        number rho Omega R h / mu at the inlet density."""
        mu, d = self.viscosity, self.orifice_diameter
        rho = self.inlet_pressure / (self.gas_constant * self.inlet_temperature)
        return {'bore': 4 * mass_flow / (math.pi * d * mu), 'film_at_curtain': mass_flow / (math.pi * d * mu),
                'couette': rho * self.surface_speed * self.film_thickness / mu}

    def to_dict(self) -> dict:
        d = asdict(self)
        d['counts'] = asdict(self.counts)
        d['cells'] = self.counts.cells
        d['symmetry_factor'] = self.symmetry_factor
        return d

    @classmethod
    def from_dict(cls, d: dict) -> 'CaseSpec':
        d = {k: v for k, v in d.items() if k in cls.__dataclass_fields__}
        d['counts'] = Counts(**d['counts'])
        d['eccentricity'] = tuple(d['eccentricity'])
        return cls(**d)


# -- the blockMesh mesh ----------------------------------------------------------------------

def _planform(spec: CaseSpec) -> dict[str, tuple[float, float]]:
    """Named points (x, z) of the planform (m)."""
    r = spec.orifice_diameter / 2
    a, b = INNER_HALF_SIDE * r, RING_HALF_SIDE * r
    X, Z = spec.half_width, spec.half_length
    if b >= min(X, Z):
        raise CaseError(f'the orifice (d = {spec.orifice_diameter} m) is too large for the segment')
    c = math.cos(math.pi / 4)
    return {'P0': (-a, 0), 'P1': (a, 0), 'P2': (a, a), 'P3': (-a, a),
            'C0': (-r, 0), 'C1': (r, 0), 'C2': (r * c, r * c), 'C3': (-r * c, r * c),
            'B0': (-b, 0), 'B1': (b, 0), 'B2': (b, b), 'B3': (-b, b),
            'E0': (-X, 0), 'E1': (X, 0), 'E2': (X, b), 'E3': (-X, b),
            'E4': (-X, Z), 'E5': (-b, Z), 'E6': (b, Z), 'E7': (X, Z)}


def _blocks(n: Counts) -> list[tuple[str, tuple[str, str, str, str], tuple[int, int], tuple[float, float], bool]]:
    """(name, planform quad q0..q3, cells along q0->q1 and q0->q3, their gradings,
    in the bore too).  q0->q1 runs along +z, q0->q3 along +x (checked in
    :func:`block_mesh_dict`): with y up, each block is right-handed."""
    gr, go = GRADING_RING, GRADING_OUTER
    return [
        ('square', ('P0', 'P3', 'P2', 'P1'), (n.n1, 2 * n.n1), (1, 1), True),
        ('diskLeft', ('C0', 'C3', 'P3', 'P0'), (n.n1, n.nr1), (1, 1), True),
        ('diskTop', ('P3', 'C3', 'C2', 'P2'), (n.nr1, 2 * n.n1), (1, 1), True),
        ('diskRight', ('P1', 'P2', 'C2', 'C1'), (n.n1, n.nr1), (1, 1), True),
        ('ringLeft', ('B0', 'B3', 'C3', 'C0'), (n.n1, n.nr2), (1, 1 / gr), False),
        ('ringTop', ('C3', 'B3', 'B2', 'C2'), (n.nr2, 2 * n.n1), (gr, 1), False),
        ('ringRight', ('C1', 'C2', 'B2', 'B1'), (n.n1, n.nr2), (1, gr), False),
        ('left', ('E0', 'E3', 'B3', 'B0'), (n.n1, n.nx), (1, 1 / go), False),
        ('right', ('B1', 'B2', 'E2', 'E1'), (n.n1, n.nx), (1, go), False),
        ('top', ('B3', 'E5', 'E6', 'B2'), (n.nz, 2 * n.n1), (go, 1), False),
        ('topLeft', ('E3', 'E4', 'E5', 'B3'), (n.nz, n.nx), (go, 1 / go), False),
        ('topRight', ('B2', 'E6', 'E7', 'E2'), (n.nz, n.nx), (go, go), False),
    ]


ARCS = (('C0', 'C3', 157.5), ('C3', 'C2', 90.0), ('C2', 'C1', 22.5))


def block_mesh_dict(spec: CaseSpec) -> str:
    """system/blockMeshDict: vertices, blocks, arc edges and the seven patches."""
    pts = _planform(spec)
    h, top = spec.film_thickness, spec.film_thickness + spec.bore_length
    levels = (0.0, h, top)
    blocks = _blocks(spec.counts)
    bore_names = sorted({p for _, q, _, _, bore in blocks if bore for p in q})
    vid: dict[tuple[str, int], int] = {}
    verts = []
    for lev in range(3):
        for name, (x, z) in pts.items():
            if lev == 2 and name not in bore_names:
                continue
            vid[(name, lev)] = len(verts)
            verts.append((x, levels[lev], z))
    lines = ['convertToMeters 1;', '', 'vertices', '(']
    lines += [f'    ({x:.9e} {y:.9e} {z:.9e})' for x, y, z in verts]
    lines += [');', '', 'blocks', '(']
    film_grading = f'((0.5 0.5 {GRADING_FILM}) (0.5 0.5 {1 / GRADING_FILM:.9g}))'
    for name, q, (c1, c2), (g1, g2), bore in blocks:
        (x0, z0), (x1, z1), (x3, z3) = pts[q[0]], pts[q[1]], pts[q[3]]
        # q0->q1 along +z, q0->q3 along +x: (d1 x d2) . e_y = d1z d2x - d1x d2z > 0
        if (z1 - z0) * (x3 - x0) - (x1 - x0) * (z3 - z0) <= 0:
            raise AssertionError(f'block {name} is not right-handed')
        for lo, hi, n3, g3 in ((0, 1, spec.counts.ny, film_grading), (1, 2, spec.counts.nb, GRADING_BORE)):
            if lo == 1 and not bore:
                continue
            ids = [vid[(p, lo)] for p in q] + [vid[(p, hi)] for p in q]
            lines.append(f'    hex ({" ".join(map(str, ids))}) {name}{"Bore" if lo else ""} ({c1} {c2} {n3}) '
                         f'simpleGrading ({g1:.9g} {g2:.9g} {g3})')
    lines += [');', '', 'edges', '(']
    r = spec.orifice_diameter / 2
    for lev in range(3):
        for p0, p1, deg in ARCS:
            phi = math.radians(deg)
            lines.append(f'    arc {vid[(p0, lev)]} {vid[(p1, lev)]} '
                         f'({r * math.cos(phi):.9e} {levels[lev]:.9e} {r * math.sin(phi):.9e})')
    lines += [');', '', 'boundary', '(']
    for name, typ, faces, extra in _patches(spec, blocks, vid):
        lines += [f'    {name}', '    {', f'        type {typ};']
        lines += [f'        {k} {v};' for k, v in extra.items()]
        lines += ['        faces', '        (']
        lines += [f'            ({" ".join(map(str, f))})' for f in faces]
        lines += ['        );', '    }']
    lines += [');', '', 'mergePatchPairs', '(', ');']
    return dictionary('blockMeshDict', 'system', '\n'.join(lines) + '\n')


def _patches(spec, blocks, vid):
    """(name, type, faces as vertex quads, extra entries) of the seven patches."""
    pts = _planform(spec)
    X, Z = spec.half_width, spec.half_length
    side = {'inlet': [], 'outlet': [], 'symmetryPlane': [], 'cyc1': [], 'cyc2': [],
            'fixedWall': [], 'movingWall': []}
    arcs = {frozenset(a[:2]) for a in ARCS}
    for _, q, _, _, bore in blocks:
        side['movingWall'].append([vid[(p, 0)] for p in q])
        if bore:
            side['inlet'].append([vid[(p, 2)] for p in q])
        else:
            side['fixedWall'].append([vid[(p, 1)] for p in q])
        for i in range(4):
            p0, p1 = q[i], q[(i + 1) % 4]
            (x0, z0), (x1, z1) = pts[p0], pts[p1]
            spans = [(0, 1)] + ([(1, 2)] if bore else [])
            if z0 == 0 and z1 == 0:
                name = 'symmetryPlane'
            elif math.isclose(z0, Z) and math.isclose(z1, Z):
                name = 'outlet'
            elif math.isclose(x0, -X) and math.isclose(x1, -X):
                name = 'cyc1'
            elif math.isclose(x0, X) and math.isclose(x1, X):
                name = 'cyc2'
            elif frozenset((p0, p1)) in arcs and bore:
                name, spans = 'fixedWall', [(1, 2)]          # the bore's wall
            else:
                continue
            for lo, hi in spans:
                side[name].append([vid[(p0, lo)], vid[(p1, lo)], vid[(p1, hi)], vid[(p0, hi)]])
    sep = f'({2 * X:.9e} 0 0)'
    extra = {'cyc1': {'neighbourPatch': 'cyc2', 'transform': 'translational', 'separationVector': sep},
             'cyc2': {'neighbourPatch': 'cyc1', 'transform': 'translational',
                      'separationVector': f'({-2 * X:.9e} 0 0)'}}
    types = {'inlet': 'patch', 'outlet': 'patch', 'symmetryPlane': 'symmetryPlane', 'cyc1': 'cyclic',
             'cyc2': 'cyclic', 'fixedWall': 'wall', 'movingWall': 'wall'}
    return [(k, types[k], v, extra.get(k, {})) for k, v in side.items()]


# -- fields, physics and numerics ------------------------------------------------------------

def _field(name: str, cls: str, dims: str, internal: str, patches: dict) -> str:
    body = {'dimensions': Raw(dims), 'internalField': Raw(internal), 'boundaryField': patches}
    return dictionary(name, '0', body, cls=cls)


def fields(spec: CaseSpec) -> dict[str, str]:
    """0/p, 0/T, 0/U: the seed's boundary conditions."""
    cyc = {'cyc1': {'type': 'cyclic'}, 'cyc2': {'type': 'cyclic'}, 'symmetryPlane': {'type': 'symmetryPlane'}}
    p_in, p_out = spec.inlet_pressure, spec.outlet_pressure
    T_in, T_out = spec.inlet_temperature, spec.outlet_temperature
    u = f'uniform ({spec.surface_speed:.9g} 0 0)'
    p = _field('p', 'volScalarField', '[1 -1 -2 0 0 0 0]', f'uniform {p_out:.9g}', {
        'inlet': {'type': 'fixedValue', 'value': Raw(f'uniform {p_in:.9g}')},
        'outlet': {'type': 'fixedValue', 'value': Raw(f'uniform {p_out:.9g}')},
        'fixedWall': {'type': 'zeroGradient'}, 'movingWall': {'type': 'zeroGradient'}, **cyc})
    T = _field('T', 'volScalarField', '[0 0 0 1 0 0 0]', f'uniform {T_in:.9g}', {
        'inlet': {'type': 'fixedValue', 'value': Raw(f'uniform {T_in:.9g}')},
        'outlet': {'type': 'inletOutlet', 'inletValue': Raw(f'uniform {T_out:.9g}'),
                   'value': Raw(f'uniform {T_out:.9g}')},
        'fixedWall': {'type': 'zeroGradient'}, 'movingWall': {'type': 'zeroGradient'}, **cyc})
    U = _field('U', 'volVectorField', '[0 1 -1 0 0 0 0]', 'uniform (0 0 0)', {
        'inlet': {'type': 'pressureInletOutletVelocity', 'value': Raw('uniform (0 0 0)')},
        'outlet': {'type': 'pressureInletOutletVelocity', 'value': Raw('uniform (0 0 0)')},
        'fixedWall': {'type': 'noSlip'}, 'movingWall': {'type': 'fixedValue', 'value': Raw(u)}, **cyc})
    return {'0/p': p, '0/T': T, '0/U': U}


def constant(spec: CaseSpec) -> dict[str, str]:
    """Air as a perfect gas, constant viscosity (the bearing file's), laminar."""
    thermo = {
        'thermoType': {'type': 'heRhoThermo', 'mixture': 'pureMixture', 'transport': 'const',
                       'thermo': 'hConst', 'equationOfState': 'perfectGas', 'specie': 'specie',
                       'energy': 'sensibleEnthalpy'},
        'mixture': {'specie': {'molWeight': 1e3 * R_UNIVERSAL / spec.gas_constant},
                    'thermodynamics': {'Cp': CP_AIR, 'Hf': 0},
                    'transport': {'mu': spec.viscosity, 'Pr': PRANDTL_AIR}},
    }
    return {'constant/thermophysicalProperties': dictionary('thermophysicalProperties', 'constant', thermo),
            'constant/turbulenceProperties': dictionary('turbulenceProperties', 'constant',
                                                        {'simulationType': 'laminar'})}


def control_dict(max_iterations: int, pref: float, write_interval: int | None = None) -> str:
    """system/controlDict: steady SIMPLE iterations, the journal's force and the
    patches' mass flows written every iteration by function objects."""
    write = write_interval or max_iterations
    flow = lambda patch: {'type': 'surfaceFieldValue', 'libs': Raw('("libfieldFunctionObjects.so")'),  # noqa: E731
                          'regionType': 'patch', 'name': patch, 'operation': 'sum', 'fields': Raw('(phi)'),
                          'writeFields': False, 'log': False, 'writeControl': 'timeStep', 'writeInterval': 1}
    body = {
        'application': 'rhoSimpleFoam', 'startFrom': 'latestTime', 'startTime': 0, 'stopAt': 'endTime',
        'endTime': max_iterations, 'deltaT': 1, 'writeControl': 'timeStep', 'writeInterval': write,
        'purgeWrite': 1, 'writeFormat': 'ascii', 'writePrecision': 10, 'writeCompression': 'off',
        'timeFormat': 'general', 'timePrecision': 8, 'runTimeModifiable': 'true',
        'functions': {
            'journalForce': {'type': 'forces', 'libs': Raw('("libforces.so")'), 'patches': Raw('(movingWall)'),
                             'rho': 'rho', 'p': 'p', 'U': 'U', 'pRef': pref, 'CofR': Raw('(0 0 0)'),
                             'log': False, 'writeControl': 'timeStep', 'writeInterval': 1},
            'inletFlow': flow('inlet'),
            'outletFlow': flow('outlet'),
        },
    }
    return dictionary('controlDict', 'system', body)


def fv_schemes() -> str:
    """Table 1: gradient Gauss linear, divergence Gauss upwind, Laplacian Gauss
    linear corrected (the viscous stress's explicit part is a Laplacian-like
    term, Gauss linear)."""
    body = {
        'ddtSchemes': {'default': 'steadyState'},
        'gradSchemes': {'default': Raw('Gauss linear')},
        'divSchemes': {'default': 'none',
                       'div(phi,U)': Raw('bounded Gauss upwind'),
                       'div(phi,h)': Raw('bounded Gauss upwind'),
                       'div(phi,K)': Raw('bounded Gauss upwind'),
                       'div(((rho*nuEff)*dev2(T(grad(U)))))': Raw('Gauss linear')},
        'laplacianSchemes': {'default': Raw('Gauss linear corrected')},
        'interpolationSchemes': {'default': 'linear'},
        'snGradSchemes': {'default': 'corrected'},
    }
    return dictionary('fvSchemes', 'system', body)


def fv_solution(spec: CaseSpec) -> str:
    """SIMPLE with Table 1's relaxation factors and residual targets."""
    t = SEED_TABLE1
    body = {
        'solvers': {
            # PCG: GAMG stalls at its 1000-sweep cap on these 1:1600 cells (measured)
            'p': {'solver': 'PCG', 'preconditioner': 'DIC', 'tolerance': 1e-10, 'relTol': 0.01, 'maxIter': 200},
            '"(U|h)"': {'solver': 'smoothSolver', 'smoother': 'symGaussSeidel', 'tolerance': 1e-12,
                        'relTol': 0.01},
        },
        'SIMPLE': {'nNonOrthogonalCorrectors': 0, 'consistent': 'no', 'transonic': 'no',
                   'pMinFactor': 0.5, 'pMaxFactor': 1.5,
                   'residualControl': {k: v for k, v in t['residuals'].items()}},
        'relaxationFactors': t['relaxation'],
    }
    return dictionary('fvSolution', 'system', body)


#: Bounds of the temperature limiter (K).  From a cold start the SIMPLE transient with
#: Table 1's factors drives h to negative temperatures within ten iterations on
#: this mesh (the first pressure correction overshoots in the bore); the limiter
#: clips T during that transient only: ``run`` checks that the converged field
#: lies strictly inside these bounds, and reports it.
T_LIMITS = (150.0, 600.0)


def fv_options() -> str:
    lo, hi = T_LIMITS
    return dictionary('fvOptions', 'system', {'limitT': {
        'type': 'limitTemperature', 'active': 'yes', 'selectionMode': 'all', 'min': lo, 'max': hi}})


def decompose_dict(processes: int) -> str:
    """Slabs along z (from the orifice to the outlet): the Debian package has no
    scotch library loaded by default."""
    return dictionary('decomposeParDict', 'system', {'numberOfSubdomains': processes, 'method': 'simple',
                                                     'coeffs': {'n': (1, 1, processes)}})


def write_case(spec: CaseSpec, out: str | Path, max_iterations: int = 20000) -> Path:
    """Write the case to ``out`` (created; an existing case there is replaced).
    ``case.json`` keeps the spec for ``run`` and ``force``."""
    out = Path(out)
    if out.exists() and not (out / 'case.json').exists() and any(out.iterdir()):
        raise CaseError(f'{out} exists and is not an hgb-cfd case: refusing to write into it')
    for sub in ('0', 'constant', 'system'):
        (out / sub).mkdir(parents=True, exist_ok=True)
    files = {'system/blockMeshDict': block_mesh_dict(spec), 'system/controlDict': control_dict(max_iterations, spec.outlet_pressure),
             'system/fvSchemes': fv_schemes(), 'system/fvSolution': fv_solution(spec),
             'system/fvOptions': fv_options(), 'system/decomposeParDict': decompose_dict(2), **fields(spec), **constant(spec)}
    for rel, text in files.items():
        (out / rel).write_text(text)
    (out / 'case.json').write_text(json.dumps(spec.to_dict(), indent=2) + '\n')
    (out / 'case.foam').write_text('')          # for ParaView
    return out


def read_spec(case: str | Path) -> CaseSpec:
    path = Path(case) / 'case.json'
    try:
        return CaseSpec.from_dict(json.loads(path.read_text()))
    except FileNotFoundError:
        raise CaseError(f'{case} is not an hgb-cfd case (no case.json): write one with `hgb-cfd case`') from None
    except (ValueError, KeyError, TypeError) as exc:
        raise CaseError(f'{path} is not readable: {exc}') from None


def from_bearing_file(path, **kw) -> CaseSpec:
    try:
        bearing = Bearing.from_file(path)
    except BearingError as exc:
        raise CaseError(str(exc)) from None
    return CaseSpec.from_bearing(bearing, **kw)
