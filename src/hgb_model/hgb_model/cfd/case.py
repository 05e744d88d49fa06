"""The OpenFOAM case of one orifice's injection zone, from the project's bearing file.

Geometry (see the package docstring for the axes): the film of thickness ``h``
(the clearance less the journal's displacement towards the orifice, constant
over the segment as in the paper's CFD) under a half orifice bore of diameter
``d`` whose length is the pocket's (``pocket_volume / (pi d^2 / 4)``), but at
least ``d / 2``: the inlet's fixed pressure then sits a radius or more above the
entrance to the film, where the gas in the bore is nearly at rest.  The mesh is :mod:`.mesh`'s: graded
towards the bore's edge (where the jet turns into the film, the paper's
"curtain"), towards both walls through the film and towards the film up the bore.

Boundary conditions and numerics are the paper's Table 1 (``SEED_TABLE1``):
fixed pressure and 288 K at the inlet, 100 kPa and 290 K at the outlet,
the turbulence model of :mod:`.turbulence` (low-Reynolds k-epsilon by default; or
laminar), rhoSimpleFoam with
SIMPLE, Gauss linear / upwind / linear corrected, the listed relaxation factors
and residual targets.
"""
from __future__ import annotations

import json
import math
import shutil
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from hgb_model.film import Bearing, BearingError

from . import turbulence as tm
from .foam import Raw, dictionary
from .mesh import CaseError, Counts, block_mesh_dict

#: The paper's Table 1 and section 3.2.3 (pressures Pa absolute, temperatures K).
SEED_TABLE1 = {
    'inlet_temperature': 288.0,
    'outlet_pressure': 100e3,
    'outlet_temperature': 290.0,
    'relaxation': {'fields': {'p': 0.1, 'rho': 0.7}, 'equations': {'U': 0.9, 'h': 0.7, 'k': 0.5, 'epsilon': 0.7}},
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
    turbulence: str = tm.DEFAULT

    @classmethod
    def from_bearing(cls, bearing: Bearing, pressure: float, speed_rpm: float = 0.0,
                     eccentricity=(0.0, 0.0), cells: int = DEFAULT_CELLS, orifice: int = 1,
                     turbulence: str = tm.DEFAULT) -> 'CaseSpec':
        b = bearing
        tm.check(turbulence)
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
        bore = max(o.pocket_volume / area, o.diameter / 2)     # the inlet at least a radius above the film
        n_orifices = len(b.orifices)
        if n_orifices != 4:
            raise CaseError(f'the case is a quarter bearing: it needs 4 orifices, the bearing has {n_orifices}')
        return cls(radius=b.radius, length=b.length, clearance=b.clearance, film_thickness=h,
                   orifice=orifice, orifice_angle_deg=o.angle_deg, orifice_diameter=o.diameter,
                   bore_length=bore, inlet_pressure=float(pressure), speed_rpm=float(speed_rpm),
                   eccentricity=(ex, ey), viscosity=b.viscosity, gas_constant=b.gas_constant,
                   counts=Counts.for_cells(cells), bearing_source=b.source, turbulence=turbulence)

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

    def flow_estimate(self) -> float:
        """The quarter bearing's mass flow (kg/s) that a choked curtain of the film's
        entrance (area pi d h, C_d 0.9) passes: the scale of the inlet's turbulence."""
        k = 1.4
        crit = (2 / (k + 1)) ** ((k + 1) / (2 * (k - 1)))
        return (0.9 * math.pi * self.orifice_diameter * self.film_thickness * self.inlet_pressure
                * math.sqrt(k / (self.gas_constant * self.inlet_temperature)) * crit)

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
        d.setdefault('turbulence', 'laminar')          # cases written before the option were laminar
        return cls(**d)


# -- fields, physics and numerics ------------------------------------------------------------

def _field(name: str, cls: str, dims: str, internal: str, patches: dict) -> str:
    body = {'dimensions': Raw(dims), 'internalField': Raw(internal), 'boundaryField': patches}
    return dictionary(name, '0', body, cls=cls)


def fields(spec: CaseSpec) -> dict[str, str]:
    """0/p, 0/T, 0/U: the paper's boundary conditions."""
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
    m = spec.flow_estimate()
    rho = p_in / (spec.gas_constant * T_in)
    area = math.pi * spec.orifice_diameter ** 2 / 4
    turb = tm.fields(spec.turbulence, spec.orifice_diameter, spec.reynolds_numbers(m)['bore'], m / (rho * area),
                     _field)
    return {'0/p': p, '0/T': T, '0/U': U, **turb}


def constant(spec: CaseSpec) -> dict[str, str]:
    """Air as a perfect gas, constant viscosity (the bearing file's); the turbulence model."""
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
                                                        tm.properties(spec.turbulence))}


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


def fv_schemes(spec: CaseSpec | None = None) -> str:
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
                       **{f'div(phi,{v})': Raw('bounded Gauss upwind')
                          for v in tm.variables(spec.turbulence if spec else 'laminar')},
                       'div(((rho*nuEff)*dev2(T(grad(U)))))': Raw('Gauss linear')},
        'laplacianSchemes': {'default': Raw('Gauss linear corrected')},
        'interpolationSchemes': {'default': 'linear'},
        'snGradSchemes': {'default': 'corrected'},
        'wallDist': {'method': 'meshWave'},
    }
    return dictionary('fvSchemes', 'system', body)


def fv_solution(spec: CaseSpec) -> str:
    """SIMPLE with Table 1's relaxation factors and residual targets."""
    t = SEED_TABLE1
    turb = tm.variables(spec.turbulence)
    residuals = {**t['residuals'], **{v: t['residuals']['U'] for v in turb}}      # 1e-6, as U and h
    equations = {k: v for k, v in t['relaxation']['equations'].items() if k in ('U', 'h')}
    equations.update({v: tm.RELAXATION[v] for v in turb})
    body = {
        'solvers': {
            # PCG: GAMG stalls at its 1000-sweep cap on these 1:1600 cells (measured)
            'p': {'solver': 'PCG', 'preconditioner': 'DIC', 'tolerance': 1e-10, 'relTol': 0.01, 'maxIter': 200},
            '"(' + '|'.join(['U', 'h'] + turb) + ')"': {'solver': 'smoothSolver', 'smoother': 'symGaussSeidel', 'tolerance': 1e-12,
                        'relTol': 0.01},
        },
        'SIMPLE': {'nNonOrthogonalCorrectors': 0, 'consistent': 'no', 'transonic': 'no',
                   'pMinFactor': 0.5, 'pMaxFactor': 1.5,
                   'residualControl': residuals},
        'relaxationFactors': {'fields': t['relaxation']['fields'], 'equations': equations},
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


def write_case(spec: CaseSpec, out: str | Path, max_iterations: int = 20000, force: bool = False) -> Path:
    """Write the case to ``out`` (created).  A folder that is not empty is refused;
    with ``force`` an earlier case there is removed whole, its results with it, so a
    force or run report never mixes a new operating point with old results.
    ``case.json`` keeps the spec for ``run`` and ``force``."""
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        if not (out / 'case.json').exists():
            raise CaseError(f'{out} exists and is not an hgb-cfd case: refusing to write into it')
        if not force:
            raise CaseError(f'{out} holds a case already (with its results, if it ran): give --force to replace '
                            'it and remove its results')
        shutil.rmtree(out)
    for sub in ('0', 'constant', 'system'):
        (out / sub).mkdir(parents=True, exist_ok=True)
    files = {'system/blockMeshDict': block_mesh_dict(spec), 'system/controlDict': control_dict(max_iterations, spec.outlet_pressure),
             'system/fvSchemes': fv_schemes(spec), 'system/fvSolution': fv_solution(spec),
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
