"""The case's film force and mass flows (from OpenFOAM's function objects), the
MRE's for the same segment and operating point, and the discharge coefficient
that makes the MRE's restrictor pass the CFD's flow.

Frames: the case's x is the circumferential direction e_theta at the orifice's
angle, its y the radial direction e_r (the journal surface is y = 0, the film
lies outside it).  A force (Fx, Fy) on the case's journal wall is
Fx e_theta + Fy e_r in the bearing frame.  The case is half the segment
(symmetry plane): forces and flows are doubled, the axial components cancel.

The MRE's segment force is its pressure (less the outlet's) over the quarter
bearing (+-45 deg about the orifice, full length), on the curved journal, with
all four orifices fed at the case's inlet pressure; its gas at the inlet's
temperature and its ambient at the case's outlet pressure, so that both models
see the same boundary conditions; the curtain alone (no throttle), since the
case's inlet is the bore's top.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from hgb_model.film import Bearing, BearingModel

from .case import CaseError, CaseSpec, read_spec
from .run import function_object_rows, read_run

#: MRE grid for the segment comparisons (n_theta x n_z over the whole bearing).
MRE_GRID = (96, 32)
_NUM = r'[-+]?\d*\.?\d+(?:[eE][-+]?\d+)?'


def _last_row(case: Path, name: str, file: str) -> list[float]:
    rows = function_object_rows(case, name, file)
    if not rows:
        raise CaseError(f'{case / "postProcessing" / name}: the run wrote no {file}')
    return rows[-1]


def cfd_values(case: str | Path) -> dict:
    """Force (N, bearing frame x, y) and mass flows (kg/s) of the quarter bearing."""
    case = Path(case)
    spec = read_spec(case)
    force = _last_row(case, 'journalForce', 'force.dat')        # time, total xyz, pressure xyz, viscous xyz
    fx, fy = force[1], force[2]
    a = math.radians(spec.orifice_angle_deg)
    e_r, e_t = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    k = spec.symmetry_factor
    F = k * (fx * e_t + fy * e_r)
    m_in = -k * _last_row(case, 'inletFlow', 'surfaceFieldValue.dat')[1]
    m_out = k * _last_row(case, 'outletFlow', 'surfaceFieldValue.dat')[1]
    return {'force_n': [float(F[0]), float(F[1])], 'radial_force_n': float(-k * fy),
            'pressure_force_n': float(-k * force[5]), 'shear_force_n': float(k * force[7]),
            'mass_flow_in': float(m_in), 'mass_flow_out': float(m_out)}


def mre_bearing(spec: CaseSpec, bearing: Bearing) -> Bearing:
    """The bearing file's bearing with the case's gas temperature and ambient, and
    the curtain alone: the case's inlet is the bore's top, downstream of any
    throttle (``Orifice.throttle_area``), at the pressure the curtain is fed at."""
    return bearing.with_(ambient_pressure=spec.outlet_pressure, temperature=spec.inlet_temperature,
                         supply_pressure=max(bearing.supply_pressure, spec.inlet_pressure)).with_orifices(
                             throttle_area=0.0)


def mre_values(spec: CaseSpec, bearing: Bearing, discharge_coefficient: float | None = None) -> dict:
    """The MRE's force on the same segment (N, bearing frame) and the orifice's mass flow (kg/s)."""
    b = mre_bearing(spec, bearing)
    if discharge_coefficient is not None:
        b = b.with_(discharge_coefficient=float(discharge_coefficient))
    rey = BearingModel(b, MRE_GRID).reynolds(spec.speed_rpm, np.full(len(b.orifices), spec.inlet_pressure))
    sol = rey.solve(np.asarray(spec.eccentricity) / b.clearance)
    F = rey.sector_force(sol.P, spec.orifice_angle_deg)
    a = math.radians(spec.orifice_angle_deg)
    return {'force_n': [float(F[0]), float(F[1])],
            'radial_force_n': float(-(F[0] * math.cos(a) + F[1] * math.sin(a))),
            'mass_flow': float(sol.mass_flow_injected[spec.orifice - 1]),
            'pocket_pressure': float(sol.pocket_pressure[spec.orifice - 1]),
            'discharge_coefficient': b.discharge_coefficient, 'injection_model': b.injection_model}


def fitted_discharge_coefficient(spec: CaseSpec, bearing: Bearing, mass_flow: float,
                                 bounds=(1e-3, 20.0)) -> tuple[float | None, str]:
    """C_d at which the MRE's orifice restrictor passes ``mass_flow`` (kg/s), and
    a note; None where no C_d in ``bounds`` does (the film alone limits the flow
    below or above it)."""
    if bearing.injection_model != 'orifice':
        bearing = bearing.with_(injection_model='orifice')
    f = lambda cd: mre_values(spec, bearing, cd)['mass_flow'] - mass_flow  # noqa: E731
    lo, hi = f(bounds[0]), f(bounds[1])
    if lo > 0:
        return None, f'the MRE passes more than the CFD even at C_d = {bounds[0]}'
    if hi < 0:
        return None, (f'the MRE passes less than the CFD even at C_d = {bounds[1]}: its film alone '
                      f'restricts the flow more than the CFD\'s')
    return float(brentq(f, *bounds, xtol=1e-5, rtol=1e-6)), ''


def force_report(case: str | Path, bearing: Bearing) -> dict:
    """``hgb-cfd force --json``: the contract's keys, then the details."""
    spec = read_spec(case)
    run = read_run(case)
    cfd = cfd_values(case)
    mre = mre_values(spec, bearing)
    cd, why = fitted_discharge_coefficient(spec, bearing, cfd['mass_flow_in'])
    imbalance = (cfd['mass_flow_in'] - cfd['mass_flow_out']) / cfd['mass_flow_in'] if cfd['mass_flow_in'] else math.nan
    return {'force_n': cfd['force_n'], 'mass_flow_in': cfd['mass_flow_in'], 'mass_flow_out': cfd['mass_flow_out'],
            'converged': bool(run['converged']), 'iterations': int(run['iterations']),
            'mre_force_n': mre['force_n'], 'mre_mass_flow': mre['mass_flow'],
            'segment': 'quarter bearing around one orifice (+-45 deg, full length); the case is its half',
            'radial_force_n': cfd['radial_force_n'], 'mre_radial_force_n': mre['radial_force_n'],
            'shear_force_n': cfd['shear_force_n'], 'mass_flow_imbalance': imbalance,
            'mre_discharge_coefficient': mre['discharge_coefficient'], 'mre_injection_model': mre['injection_model'],
            'mre_pocket_pressure': mre['pocket_pressure'],
            'fitted_discharge_coefficient': cd, 'fit_note': why,
            'inlet_pressure': spec.inlet_pressure, 'speed_rpm': spec.speed_rpm, 'cells': spec.counts.cells,
            'film_thickness': spec.film_thickness, 'temperature_range': run['temperature_range'],
            'reynolds_numbers': spec.reynolds_numbers(cfd['mass_flow_in']),
            'turbulence': run.get('turbulence', 'laminar'), 'turbulence_range': run.get('turbulence_range', {}),
            'y_plus': run.get('y_plus', {})}


def solve_cases(cases, processes: int, max_iterations: int, bearing: Bearing, label=str) -> list:
    """Run the written ``cases`` ``processes`` at a time (each on one process: on these
    meshes that is faster than MPI within a case), with a line on stderr as each starts
    and ends (``label(case)`` names it); returns, per case in order, its RunResult and
    its force report (None where the solver failed)."""
    import sys
    import time
    from concurrent.futures import ThreadPoolExecutor

    from .run import run_case
    t0 = time.perf_counter()

    def one(case):
        print(f'  {label(case)}: started ({case})', file=sys.stderr, flush=True)
        res = run_case(case, 1, max_iterations)
        rep = force_report(case, bearing) if not res.failed else None
        print(f'  {label(case)}: {"converged" if res.converged else "NOT converged"} after {res.iterations} '
              f'iterations, {res.seconds:.0f} s ({time.perf_counter() - t0:.0f} s in all)', file=sys.stderr, flush=True)
        return res, rep
    with ThreadPoolExecutor(max_workers=max(int(processes), 1)) as pool:   # each thread waits on one solver
        return list(pool.map(one, cases))


def film_profile(case: str | Path) -> dict:
    """The film's mid-thickness pressure (Pa) and Mach number along the circumferential
    line through the orifice (the mid-plane's first row of cells), against the
    distance from the orifice's axis (m), and the depression past the curtain: the
    lowest pressure within 2 radii of the axis against the highest beyond it, out to
    4 radii (the paper's Fig. 13: the jet's acceleration, then its recovery)."""
    from .run import _latest_time, _tool, foam_env, internal_field
    case = Path(case)
    spec = read_spec(case)
    latest = _latest_time(case)
    if latest is None:
        raise CaseError(f'{case} has no solution')
    if not (latest / 'C').exists():
        _tool(case, ['postProcess', '-func', 'writeCellCentres', '-latestTime'], 'log.writeCellCentres', foam_env())
    C = _vectors(latest / 'C')
    p = internal_field(latest / 'p')
    T = internal_field(latest / 'T')
    U = _vectors(latest / 'U')
    h, r0 = spec.film_thickness, spec.orifice_diameter / 2
    film = np.nonzero(C[:, 1] < h)[0]
    # per column of the film (its cells' x, z), the cell nearest mid-film; per x, the
    # column nearest the symmetry plane: the line through the orifice's axis
    cols: dict = {}
    for k in film:
        key = (round(float(C[k, 0]), 9), round(float(C[k, 2]), 9))
        if key not in cols or abs(C[k, 1] - h / 2) < abs(C[cols[key], 1] - h / 2):
            cols[key] = k
    nearest: dict = {}                          # per x, the column nearest the symmetry plane
    for (x, z), k in cols.items():
        if x not in nearest or z < nearest[x][0]:
            nearest[x] = (z, k)
    line = [k for z, k in nearest.values() if z < max(0.3 * r0, 0.5 * np.sort([v[0] for v in nearest.values()])[-1])]
    dist = [float(abs(C[k, 0])) for k in line]
    pp = [float(p[k]) for k in line]
    mach = [float(np.linalg.norm(U[k]) / math.sqrt(1.4 * spec.gas_constant * T[k])) for k in line]
    order = np.argsort(dist)
    d, pr, ma = np.array(dist)[order], np.array(pp)[order], np.array(mach)[order]
    near = (d > r0) & (d <= 2 * r0)
    far = (d > 2 * r0) & (d <= 4 * r0)
    dep = None
    if near.any() and far.any():
        dep = {'lowest_pa': float(pr[near].min()), 'at_m': float(d[near][np.argmin(pr[near])]),
               'recovery_pa': float(pr[far].max()), 'recovery_at_m': float(d[far][np.argmax(pr[far])]),
               'max_mach': float(ma.max())}
    return {'distance_m': d.tolist(), 'pressure_pa': pr.tolist(), 'mach': ma.tolist(), 'depression': dep}


def _vectors(path: Path) -> np.ndarray:
    """A volVectorField's internal values, (n, 3)."""
    m = re.search(r'internalField\s+nonuniform\s+List<vector>\s*(\d+)\s*\((.*?)\)\s*;', path.read_text(), re.S)
    if not m:
        raise CaseError(f'{path}: no vector internalField')
    return np.array([v.split() for v in re.findall(r'\(([^()]*)\)', m.group(2))], float)
