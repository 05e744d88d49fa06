"""The case's turbulence model: laminar, or a RANS model of compressible OpenFOAM
v1912 with its fields, boundary conditions, schemes and solver settings.

The default is the paper's model, ``kEpsilon``: its Table 1 lists relaxation factors
for k (0.5) and epsilon (0.7).  The bore's flow is turbulent (Reynolds number
2600-7700, 400-800 kPa) and the jet enters the 24 µm film at up to Mach 0.9; the
curtain, which sets C_d, is a gap at Reynolds number m / (pi d mu) 500-1600, laminar to
transitional, so C_d depends on the model (docs/cfd.md compares them).  Near the walls the first cells sit at y+ of 0.3-7 on the journal and
0.3-44 on the bearing surface and bore (mean 2.4 and 5.3; 3948 cells, 8 bar; ``run``
reports it per patch): mostly in the viscous sublayer, where v1912's
``nutkWallFunction`` sets the wall's turbulent viscosity to zero (y+ below its
y+_lam of 11.5: the laminar sublayer), and the log law takes over only in the few
cells beyond.  The low-Reynolds ``LaunderSharmaKE`` (damping functions, walls k =
epsilon~ = 0) would resolve the sublayer in full, but its steady SIMPLE does not
converge here: on the default mesh it froze at residuals of 4e-6 (Ux) from iteration
5000 on, on 1550 cells it oscillated at 1e-4 (Uy), where ``kEpsilon`` meets Table 1's
targets in 2000-2500 iterations (docs/cfd.md).  ``realizableKE``, ``RNGkEpsilon`` and
``kOmegaSST`` (which resolves the wall with omega) are offered for comparison, and
``kOmegaSSTLM``, Langtry and Menter's transition model on k-omega SST (intermittency
and the transition onset's momentum-thickness Reynolds number as two more fields): the
curtain's gap Reynolds number, 500-1600, is laminar to transitional.

How much eddy viscosity a model puts inside the film (``gap_eddy_viscosity``): the
ratio nu_t / nu of the converged cells in the film and at the curtain (within two
orifice radii of its axis), against the bore's.

Inlet turbulence (the bore, where the gas enters from the supply): intensity
``I = 0.16 Re^(-1/8)`` of fully developed pipe flow, 5 % at the bore's Re ~ 7700,
and the mixing length 0.07 d of a pipe of the orifice's diameter d.
"""
from __future__ import annotations

import math

import numpy as np

from .foam import Raw

#: RAS models of compressible OpenFOAM v1912 that the case sets up: whether each
#: resolves the wall (low Reynolds: no wall functions) and its second variable.
MODELS = {'laminar': None,
          'LaunderSharmaKE': {'low_re': True, 'second': 'epsilon'},
          'kEpsilon': {'low_re': False, 'second': 'epsilon'},
          'realizableKE': {'low_re': False, 'second': 'epsilon'},
          'RNGkEpsilon': {'low_re': False, 'second': 'epsilon'},
          'kOmegaSST': {'low_re': True, 'second': 'omega'},
          'kOmegaSSTLM': {'low_re': True, 'second': 'omega', 'transition': True}}
DEFAULT = 'kEpsilon'
#: The paper's Table 1 relaxation factors of the turbulence equations (omega as epsilon;
#: the transition model's two fields, which Table 1 does not have, as omega).
RELAXATION = {'k': 0.5, 'epsilon': 0.7, 'omega': 0.7, 'ReThetat': 0.7, 'gammaInt': 0.7}
#: The transition fields at the inlet: intermittency 1 (the supply's flow is turbulent)
#: and Re_theta_t from the inlet's intensity by Langtry and Menter's correlation.
INLET_INTERMITTENCY = 1.0
#: The curtain: film cells within this many orifice radii of the orifice's axis.
CURTAIN_RADII = 2.0
#: Inlet turbulence: intensity of fully developed pipe flow at the bore's Reynolds
#: number (``inlet_intensity``) and the mixing length as a fraction of the bore's diameter.
MIXING_LENGTH_FACTOR = 0.07
C_MU = 0.09
PRANDTL_TURBULENT = 0.85


def check(model: str) -> str:
    if model not in MODELS:
        from .mesh import CaseError
        raise CaseError(f'--turbulence {model!r}: one of {", ".join(MODELS)}')
    return model


def transition_reynolds(intensity: float) -> float:
    """Langtry and Menter's (2009) free-stream correlation of the transition onset's
    momentum-thickness Reynolds number with the turbulence intensity (a fraction),
    at zero pressure gradient: 1173.51 - 589.428 Tu + 0.2196 / Tu^2 for Tu <= 1.3 %,
    331.5 (Tu - 0.5658)^-0.671 above (Tu in %)."""
    tu = max(100.0 * intensity, 0.027)
    if tu <= 1.3:
        return 1173.51 - 589.428 * tu + 0.2196 / tu ** 2
    return 331.50 * (tu - 0.5658) ** -0.671


def gap_eddy_viscosity(nut, rho, viscosity: float, y, r, volume, film_thickness: float, orifice_radius: float
                       ) -> dict:
    """nu_t / nu of the cells (kinematic eddy viscosity ``nut`` m^2/s, density ``rho``
    kg/m^3, dynamic viscosity ``viscosity`` Pa s; cell centres' height ``y`` above the
    journal and distance ``r`` from the orifice's axis, m; cell volumes m^3), per
    region: ``film`` (y below the film thickness), ``curtain`` (the film within
    :data:`CURTAIN_RADII` orifice radii of the axis) and ``bore``; each
    ``{max, mean, cells}`` (the mean weighted by volume)."""
    ratio = np.asarray(nut) * np.asarray(rho) / viscosity
    film = np.asarray(y) < film_thickness
    regions = {'film': film, 'curtain': film & (np.asarray(r) < CURTAIN_RADII * orifice_radius), 'bore': ~film}
    out = {}
    for name, m in regions.items():
        if m.any():
            out[name] = {'max': float(ratio[m].max()), 'mean': float(np.average(ratio[m], weights=np.asarray(volume)[m])),
                         'cells': int(m.sum())}
    return out


def inlet_intensity(reynolds_bore: float) -> float:
    """Turbulence intensity of fully developed pipe flow, 0.16 Re^(-1/8)."""
    return 0.16 * max(reynolds_bore, 1.0) ** -0.125


def y_plus(wall_shear: float, density: float, viscosity: float, first_cell: float) -> float:
    """y+ of the first cell centre off a wall: u_tau y / nu, u_tau = sqrt(tau_w / rho)."""
    return math.sqrt(abs(wall_shear) / density) * first_cell * density / viscosity


def properties(model: str) -> dict:
    if model == 'laminar':
        return {'simulationType': 'laminar'}
    return {'simulationType': 'RAS', 'RAS': {'RASModel': model, 'turbulence': 'on', 'printCoeffs': 'off'}}


def fields(model: str, diameter: float, reynolds_bore: float, velocity_scale: float, field) -> dict[str, str]:
    """0/k, 0/epsilon (or omega), 0/nut, 0/alphat for a RAS model (none for laminar).
    ``field(name, cls, dims, internal, patches)`` writes one (the case's helper);
    ``velocity_scale`` (m/s) sets the initial k and epsilon."""
    info = MODELS[model]
    if info is None:
        return {}
    I = inlet_intensity(reynolds_bore)
    length = MIXING_LENGTH_FACTOR * diameter
    k0 = 1.5 * (I * velocity_scale) ** 2
    eps0 = C_MU ** 0.75 * k0 ** 1.5 / length
    cyc = {'cyc1': {'type': 'cyclic'}, 'cyc2': {'type': 'cyclic'}, 'symmetryPlane': {'type': 'symmetryPlane'}}
    low = info['low_re']
    walls_k = {'type': 'fixedValue', 'value': Raw('uniform 1e-14')} if low else \
        {'type': 'kqRWallFunction', 'value': Raw(f'uniform {k0:.6g}')}
    k = field('k', 'volScalarField', '[0 2 -2 0 0 0 0]', f'uniform {k0:.6g}', {
        'inlet': {'type': 'turbulentIntensityKineticEnergyInlet', 'intensity': round(I, 4),
                  'value': Raw(f'uniform {k0:.6g}')},
        'outlet': {'type': 'inletOutlet', 'inletValue': Raw(f'uniform {k0:.6g}'), 'value': Raw(f'uniform {k0:.6g}')},
        'fixedWall': walls_k, 'movingWall': walls_k, **cyc})
    out = {'0/k': k}
    if info['second'] == 'epsilon':
        walls = {'type': 'fixedValue', 'value': Raw('uniform 1e-14')} if low else \
            {'type': 'epsilonWallFunction', 'value': Raw(f'uniform {eps0:.6g}')}
        out['0/epsilon'] = field('epsilon', 'volScalarField', '[0 2 -3 0 0 0 0]', f'uniform {eps0:.6g}',
                                 _patches('turbulentMixingLengthDissipationRateInlet', length, eps0, walls, cyc))
    else:
        om0 = eps0 / (C_MU * k0)
        walls = {'type': 'omegaWallFunction', 'value': Raw(f'uniform {om0:.6g}')}
        out['0/omega'] = field('omega', 'volScalarField', '[0 0 -1 0 0 0 0]', f'uniform {om0:.6g}',
                               _patches('turbulentMixingLengthFrequencyInlet', length, om0, walls, cyc))
    nut_wall = {'type': 'nutLowReWallFunction' if low else 'nutkWallFunction', 'value': Raw('uniform 0')}
    out['0/nut'] = field('nut', 'volScalarField', '[0 2 -1 0 0 0 0]', 'uniform 0', {
        'inlet': {'type': 'calculated', 'value': Raw('uniform 0')},
        'outlet': {'type': 'calculated', 'value': Raw('uniform 0')},
        'fixedWall': nut_wall, 'movingWall': nut_wall, **cyc})
    at_wall = {'type': 'compressible::alphatWallFunction', 'Prt': PRANDTL_TURBULENT, 'value': Raw('uniform 0')}
    out['0/alphat'] = field('alphat', 'volScalarField', '[1 -1 -1 0 0 0 0]', 'uniform 0', {
        'inlet': {'type': 'calculated', 'value': Raw('uniform 0')},
        'outlet': {'type': 'calculated', 'value': Raw('uniform 0')},
        'fixedWall': at_wall, 'movingWall': at_wall, **cyc})
    if info.get('transition'):
        for name, value in (('ReThetat', transition_reynolds(I)), ('gammaInt', INLET_INTERMITTENCY)):
            v = Raw(f'uniform {value:.6g}')
            out[f'0/{name}'] = field(name, 'volScalarField', '[0 0 0 0 0 0 0]', f'uniform {value:.6g}', {
                'inlet': {'type': 'fixedValue', 'value': v},
                'outlet': {'type': 'inletOutlet', 'inletValue': v, 'value': v},
                'fixedWall': {'type': 'zeroGradient'}, 'movingWall': {'type': 'zeroGradient'}, **cyc})
    return out


def _patches(inlet_type: str, length: float, value: float, walls: dict, cyc: dict) -> dict:
    """The second variable's boundary conditions: the mixing length at the inlet,
    inflow value at the outlet, the walls' and the periodic/symmetry patches'."""
    v = Raw(f'uniform {value:.6g}')
    return {'inlet': {'type': inlet_type, 'mixingLength': length, 'value': v},
            'outlet': {'type': 'inletOutlet', 'inletValue': v, 'value': v},
            'fixedWall': walls, 'movingWall': walls, **cyc}


def variables(model: str) -> list[str]:
    """The turbulence fields the solver solves for (residual targets apply to them)."""
    info = MODELS[model]
    if info is None:
        return []
    return ['k', info['second']] + (['ReThetat', 'gammaInt'] if info.get('transition') else [])


def bounded_variables(model: str) -> list[str]:
    """The fields that must be positive everywhere in a RAS solution (k and epsilon or
    omega; the intermittency may reach 0)."""
    return variables(model)[:2]
