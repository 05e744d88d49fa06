"""Discretisation error of the CFD case: the grid convergence index of Celik et al.
(2008), "Procedure for estimation and reporting of uncertainty due to discretization
in CFD applications", J. Fluids Eng. 130, 078001 (the ASME V&V 20 procedure), and
the three-mesh study that feeds it (``hgb-cfd mesh-study``).

With three meshes, fine (1) to coarse (3), representative cell sizes h_i = (V / N_i)^(1/3)
and refinement ratios ``r21 = h2 / h1``, ``r32 = h3 / h2``, the observed order p solves

    p = |ln|e32 / e21| + q(p)| / ln r21,   q(p) = ln((r21^p - s) / (r32^p - s)),

``e21 = phi2 - phi1``, ``e32 = phi3 - phi2``, ``s = sign(e32 / e21)``; then the
extrapolated value ``phi_ext = (r21^p phi1 - phi2) / (r21^p - 1)``, the relative
errors ``e_a = |(phi1 - phi2) / phi1|``, ``e_ext = |(phi_ext - phi1) / phi_ext|`` and the
fine mesh's ``GCI = 1.25 e_a / (r21^p - 1)``.  Oscillatory convergence (s < 0) is
reported as such: its p and GCI are of the amplitude only.
"""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

from .mesh import CaseError, Counts


def celik(phi: tuple[float, float, float], cells: tuple[int, int, int], dimensions: int = 3) -> dict:
    """The GCI of a quantity phi on three meshes of ``cells`` cells (fine first)."""
    (f1, f2, f3), (n1, n2, n3) = phi, cells
    if not n1 > n2 > n3:
        raise CaseError(f'the meshes must be ordered fine to coarse, got {cells} cells')
    r21, r32 = (n1 / n2) ** (1 / dimensions), (n2 / n3) ** (1 / dimensions)
    e21, e32 = f2 - f1, f3 - f2
    out = {'r21': r21, 'r32': r32, 'phi': [f1, f2, f3]}
    if e21 == 0 or e32 == 0:
        return {**out, 'order': None, 'extrapolated': f1, 'e_a21': abs(e21 / f1), 'e_ext21': 0.0, 'gci_fine': 0.0,
                'convergence': 'exact' if e21 == e32 == 0 else 'stalled'}
    s = math.copysign(1.0, e32 / e21)
    p = 2.0
    for _ in range(200):                      # fixed point of p (Celik's Eq. 3)
        q = math.log(abs((r21 ** p - s) / (r32 ** p - s)))
        p_new = abs(math.log(abs(e32 / e21)) + q) / math.log(r21)
        if abs(p_new - p) < 1e-12:
            p = p_new
            break
        p = p_new
    ext = (r21 ** p * f1 - f2) / (r21 ** p - 1)
    e_a = abs((f1 - f2) / f1)
    return {**out, 'order': p, 'extrapolated': ext, 'e_a21': e_a, 'e_ext21': abs((ext - f1) / ext),
            'gci_fine': 1.25 * e_a / (r21 ** p - 1), 'convergence': 'monotonic' if s > 0 else 'oscillatory'}


def mesh_study(spec, work: Path, ratio: float = 1.3, processes: int = 3, max_iterations: int = 20000,
               bearing=None) -> dict:
    """``spec`` on three meshes refined by ``ratio`` in every count (the coarsest the
    spec's), run side by side; the force's and the mass flow's GCI."""
    from .case import write_case
    from .results import solve_cases
    if not ratio >= 1.1:
        raise CaseError(f'--ratio must be >= 1.1 (Celik et al. ask 1.3), got {ratio}')
    base = Counts.factor_for(spec.counts)
    specs = [replace(spec, counts=Counts.scaled(base * ratio ** k)) for k in (2, 1, 0)]     # fine first
    cases = [work / f'mesh{k + 1}_{s.counts.cells}' for k, s in enumerate(specs)]
    for s, c in zip(specs, cases):
        write_case(s, c, max_iterations, force=True)
    done = solve_cases(cases, processes, max_iterations, bearing, lambda c: c.name)
    meshes = []
    for s, c, (res, rep) in zip(specs, cases, done):
        meshes.append({'cells': s.counts.cells, 'case': str(c), 'converged': res.converged,
                       'iterations': res.iterations, 'seconds': res.seconds, 'residuals': res.residuals,
                       'force_n': None if rep is None else rep['radial_force_n'],
                       'mass_flow_in': None if rep is None else rep['mass_flow_in'],
                       'c_d': None if rep is None else rep['fitted_discharge_coefficient']})
    cells = tuple(m['cells'] for m in meshes)
    out = {'meshes': meshes, 'turbulence': spec.turbulence, 'ratio': ratio}
    if all(m['force_n'] is not None for m in meshes):
        out['force'] = celik(tuple(m['force_n'] for m in meshes), cells)
        out['mass_flow'] = celik(tuple(m['mass_flow_in'] for m in meshes), cells)
    return out
