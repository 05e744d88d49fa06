"""The journal's equilibrium under a static load (Eq. 14 with the film force of
Eqs. 17-18 balancing the load), on the zeroth-order MRE of hgb_model.film.reynolds
(ROS-free).  A part of hgb_model.film.reynolds.Reynolds; what it needs of it is
hgb_model.film.problem.FilmProblem."""
from __future__ import annotations


from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .geometry import Vector, PAPER_LOAD, BearingError
from .solution import StaticSolution


if TYPE_CHECKING:                     # what this part uses of its host, checked by mypy
    from .problem import FilmProblem as _Host
else:
    _Host = object


class Equilibrium(_Host):
    """Journal position under load for a Reynolds problem: a part of a class that is
    a :class:`~hgb_model.film.problem.FilmProblem` (what it uses of it)."""

    def equilibrium(self, load: Vector = PAPER_LOAD, eps0: Vector | None = None, P0: np.ndarray | None = None, tol: float = 1e-8) -> StaticSolution:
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
        fscale = max(wmag, 1e-6 * np.sum(self.area))
        if P0 is not None:
            # a warm start (a nearby operating point's equilibrium): the coupled Newton from it directly
            sol = self._coupled(self._static(self.state(P0, eps), eps, True, 0, np.nan), load_nd, fscale, tol)
            if sol is not None:
                return sol
        if P0 is None and self.src and self.model == 'paper':
            # the coupled Newton starts from the compressible model's field directly
            start = self._static(self._start(eps), eps, True, 0, np.nan)
        else:
            start = self.solve(eps, P0)
        sol = self._coupled(start, load_nd, fscale, tol)
        if sol is None:
            sol = self._nested(start, load_nd, fscale, tol)
        return sol

    def _coupled(self, start: StaticSolution, load_nd, fscale, tol, max_iter: int = 30):
        n = self.N
        Fm = np.asarray(self.force_matrix())
        rscale = self._row_scales()
        P, eps = start.state.copy(), start.eps.copy()
        total = start.iterations

        def scaled(P: np.ndarray, eps: Vector, jac: bool = True):
            R, J, dRe, *_ = self.assemble(P, eps, jacobian=jac)
            f = self.force_nd(P) + load_nd
            return np.r_[R / rscale, f / fscale], J, dRe

        r, J, dRe = scaled(P, eps)
        for _ in range(max_iter):
            if np.max(np.abs(r)) < tol:
                sol = self._static(P, eps, True, total, float(np.max(np.abs(r[:n]))))
                return sol
            dP, de = self.bordered_step(J, dRe, Fm, -r[:n] * rscale, -r[n:] * fscale)
            total += 1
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

    @staticmethod
    def bordered_step(J, dRe, Fm, rhs_p, rhs_f):
        """The Newton step of the bordered system ``[[J, dRe], [Fm, 0]] [dP; de] = [rhs_p;
        rhs_f]`` by its Schur complement: one sparse LU of J (N x N) for the three right-hand
        sides ``[rhs_p, dRe]``, then the 2 x 2 system ``(Fm J^-1 dRe) de = Fm J^-1 rhs_p -
        rhs_f`` (the same solution as the bordered LU, whose dense force rows cost it three
        times the fill)."""
        X = spla.splu(sp.csc_matrix(J), permc_spec='MMD_AT_PLUS_A').solve(
            np.column_stack([rhs_p, np.asarray(dRe, float)]))
        x, Xe = X[:, 0], X[:, 1:]
        de = np.linalg.solve(Fm @ Xe, Fm @ x - rhs_f)
        return x - Xe @ de, de

    def _nested(self, sol: StaticSolution, load_nd, fscale, tol, max_iter: int = 40) -> StaticSolution:
        Fm = self.force_matrix()
        eps = sol.eps.copy()
        total = sol.iterations
        for _ in range(max_iter):
            fres = sol.force / self.force_scale + load_nd
            if np.max(np.abs(fres)) < tol * fscale and sol.converged:
                sol.iterations = total
                return sol
            a = self.assemble(sol.state, sol.eps)
            J, dRe = a.J, a.dR_deps
            assert J is not None and dRe is not None            # assembled with the Jacobian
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
                    trial = self.solve(e_new, sol.state)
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
