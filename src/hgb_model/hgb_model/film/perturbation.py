"""The first-order (perturbation) MRE of the paper's Eq. 15, corrected: the film's
impedance at any complex frequency s, the stiffness and damping coefficients K, D
at real whirl frequencies, and the nonlinear time integration that checks them
(ROS-free).  A part of hgb_model.film.reynolds.Reynolds; what it needs of it is
hgb_model.film.problem.FilmProblem.

For small journal motions e_j(t) = e^{s t} about a zeroth-order solution (P0, H0),
``dH/de_j = -(cos theta, sin theta)_j`` and the cell balance (reynolds.py) gives

    (dR/dx + s sigma (diag(A H0) + V_p)) x_j = -(dR/de_j + s sigma A P0 dH/de_j),
    Z(s) = -dF/de = -(p_a R^2 / C) dF_nd/dx . x_j       (N/m, 2 x 2)

with x the film pressures and the throttled pockets' (hgb_model.film.pockets), so the
film acts on the journal as ``f = -Z(s) e``.  On the imaginary axis
``Z(i w) = K(w) + i w D(w)`` (Eq. 19 with the minus sign of the force).  The
pockets V_p store gas at the orifices' film pressure or at their own, between
throttle and curtain: no
effect at s = 0, a lag of the pocket pressure behind the film's motion at
s != 0 (pneumatic hammer: D falls, and may turn negative, as the supply rises).
Evaluated at complex s = lambda, Z makes a rotor eigenvalue exact for any
damping (hgb_model.rotor.modes.RotorModel.modes).
"""
from __future__ import annotations

from .geometry import Vector
from .solution import StaticSolution

from typing import Callable, Sequence

from typing import TYPE_CHECKING

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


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
class ReducedImpedance:
    """Z(s) = -c F (J + s S)^-1 (-(dR + s G)) of a projected film (N/m; from
    :meth:`FilmDynamics.reduced`): its matrices, reduced, and c = p_a R^2 / C."""

    J: np.ndarray
    S: np.ndarray
    dR: np.ndarray
    G: np.ndarray
    F: np.ndarray
    scale: float

    def __call__(self, s: complex) -> np.ndarray:
        return -(self.F @ np.linalg.solve(self.J + s * self.S, -(self.dR + s * self.G))) * self.scale

    def coefficients(self, whirl_hz: float) -> tuple[np.ndarray, np.ndarray]:
        """K (N/m) and D (N s/m) at a whirl frequency (Hz); at 0, D = dZ/ds there."""
        w = 2 * np.pi * float(whirl_hz)
        if w == 0:
            x0 = np.linalg.solve(self.J, -self.dR)
            return -(self.F @ x0) * self.scale, -(self.F @ np.linalg.solve(self.J, -self.G - self.S @ x0)) * self.scale
        Z = self(1j * w)
        return Z.real.copy(), Z.imag / w


#: iterative refinement on a nearby LU (:meth:`FilmDynamics._solve_near`): for s within
#: this fraction of |s0|, at most this many steps, until a correction is below this of x
REFINE_SPAN = 0.05
REFINE_STEPS = 8
REFINE_TOL = 1e-14


def _lu(A):
    return spla.splu(A.tocsc(), permc_spec='MMD_AT_PLUS_A')


if TYPE_CHECKING:                     # what this part uses of its host, checked by mypy
    from .problem import FilmProblem as _Host
else:
    _Host = object


class FilmDynamics(_Host):
    """Perturbation and time integration of a Reynolds problem: a part of a class that
    is a :class:`~hgb_model.film.problem.FilmProblem` (what it uses of it)."""

    def _first_order(self, sol):
        """The perturbation's matrices about ``sol``, kept for the last solution (the
        complex-s iteration asks for Z at many s about one equilibrium): the state x0,
        J = dR/dx, dR/deps, H0, the squeeze term G, the force matrix and the storage S
        (times sigma), with the throttled pockets' temperatures after the pressures
        (hgb_model.film.pockets, :meth:`~hgb_model.film.pockets.Pockets.augment`)."""
        last = getattr(self, '_first_order_of', None)
        if last is not None and last[0] is sol:
            return last[1]
        x0, eps = sol.state, sol.eps
        _, J, dRe, *_ = self.assemble(x0, eps)
        assert J is not None and dRe is not None          # a Jacobian was asked for
        H0 = self.film(eps, self.cell_theta)
        n, N, m = self.g.n, self.N, self.pockets.m
        terms = self.pockets.node_terms(x0[:n], H0, x0[n:N])
        J, S = self.pockets.augment(J, (self.sigma * self.storage(H0)).tocsc(), terms, x0[n:N], self.sigma)
        # the squeeze term's right-hand side, A P0 dH/de (the pockets' rows: none)
        G = np.zeros((N + m, 2))
        G[:n] = (self.area * x0[:n])[:, None] * np.vstack([-self.cos, -self.sin]).T
        dRe = np.vstack([dRe, np.zeros((m, 2))])
        Fm = np.hstack([self.force_matrix(), np.zeros((2, m))])
        pieces = (x0, J, dRe, H0, G, Fm, S)
        self._first_order_of = (sol, pieces)
        return pieces

    def impedance(self, sol: StaticSolution, s_values: Sequence[complex]) -> list[np.ndarray]:
        """Z(s) (N/m, complex 2 x 2) at each complex frequency s (1/s) about ``sol``."""
        pieces = self._first_order(sol)
        out = []
        for s in np.atleast_1d(np.asarray(s_values, complex)):
            out.append(self._impedance(complex(s), *pieces))
        return out

    def _impedance(self, s, x0, J, dRe, H0, G, Fm, S):
        if s == 0:
            Pj = _lu(J).solve(-dRe)
        else:
            Pj = self._solve_near(s, J, S, -(dRe + s * self.sigma * G).astype(complex), H0)
        return -(Fm @ Pj) * self.force_scale / self.b.clearance

    def _solve_near(self, s: complex, J, S, rhs: np.ndarray, H0) -> np.ndarray:
        """``(J + s S) x = rhs``.  The fixed points ask for Z at a run of nearby s about one
        equilibrium: the LU at the first, s0, serves the next ones by iterative
        refinement, ``x <- x + LU(s0)^-1 (rhs - (J + s S) x)``, which contracts by about
        ``|s - s0| / |s0|`` a step; it is taken to round-off (a correction below
        :data:`REFINE_TOL` of x), else, or where s is not near s0, a new LU is the anchor.
        The result is the direct solve's to round-off (``test_speed_paths.py``)."""
        A = (J + s * S).tocsc()
        anchor = getattr(self, '_anchor', None)
        if anchor is not None and anchor[0] is H0 and abs(s - anchor[1]) <= REFINE_SPAN * abs(anchor[1]):
            lu = anchor[2]
            x = lu.solve(rhs)
            for _ in range(REFINE_STEPS):
                dx = lu.solve(rhs - A @ x)
                x += dx
                if np.max(np.abs(dx)) <= REFINE_TOL * np.max(np.abs(x)):
                    return x
        lu = _lu(A)
        self._anchor = (H0, s, lu)
        return lu.solve(rhs)

    def coefficients(self, sol: StaticSolution, whirl_hz: Sequence[float]) -> list[Coefficients]:
        """K and D at each whirl frequency (Hz): Z(i w) = K + i w D, w = 2 pi f;
        at f = 0, D is the limit dIm Z/dw (first order in s)."""
        pieces = self._first_order(sol)
        out = []
        for f in np.atleast_1d(whirl_hz):
            w = 2 * np.pi * float(f)
            Z = self._impedance(1j * w, *pieces)
            K = Z.real.copy()
            D = Z.imag / w if w != 0 else self._damping_limit(*pieces)
            out.append(Coefficients(float(f), K, D))
        return out

    def reduced(self, sol: StaticSolution, whirl_hz: Sequence[float], moments: int = 3) -> 'ReducedImpedance':
        """Z(s) about ``sol`` as a reduced model: the film's first-order equations projected
        (Galerkin) on the solutions at s = 2 pi i f for each expansion frequency f (Hz) and
        their first ``moments - 1`` derivatives in s, one LU per frequency.  It matches Z and
        those derivatives there (moment matching), and between them is far closer than a
        spline through Z (1e-5 relative or better over 0-2 kHz at 72x24, where an 11-point
        spline errs by 1e-3 to 1e-1); a cheap first stage, not a result."""
        x0, J, dRe, H0, G, Fm, S = self._first_order(sol)
        Gs = self.sigma * G
        cols = []
        for f in np.atleast_1d(np.asarray(whirl_hz, float)):
            s = 2j * np.pi * f
            lu = _lu(J + s * S if f else J)
            x = lu.solve(-(dRe + s * Gs).astype(complex) if f else -dRe)
            cols += [x.real, x.imag] if f else [x]
            for k in range(1, moments):               # A x^(k) = -k S x^(k-1) - [k = 1] G
                x = lu.solve((-k * (S @ x) - (Gs if k == 1 else 0.0)).astype(x.dtype))
                cols += [x.real, x.imag] if f else [x]
        X = np.hstack(cols)
        norms = np.linalg.norm(X, axis=0)
        # each column to unit length first: the s-derivatives are orders of magnitude
        # smaller than the solutions, and a rank cut on the raw R would drop them
        Q, R = np.linalg.qr(X / np.where(norms > 0, norms, 1.0))
        V = Q[:, np.abs(np.diag(R)) > 1e-12 * np.max(np.abs(np.diag(R)))]
        return ReducedImpedance(V.T @ (J @ V), V.T @ (S @ V), V.T @ dRe, V.T @ Gs, Fm @ V,
                                self.force_scale / self.b.clearance)

    def _damping_limit(self, x0, J, dRe, H0, G, Fm, S) -> np.ndarray:
        """D at w -> 0: the first order in s of the perturbation equations,
        J x1 = -(S x0' + sigma A P0 dH), x0' = J^-1 (-dRe), S = sigma (diag(A H0) + V_p)."""
        lu = _lu(J)
        Pq = lu.solve(-dRe)
        P1 = lu.solve(-(S @ Pq + self.sigma * G))
        return -(Fm @ P1) * self.force_scale / self.b.clearance

    def transient(self, eps_of_t: Callable[[float], Vector], t_end: float, dt: float, sol0: StaticSolution | None = None):
        """Time integration of the nonlinear MRE with its pocket volumes (second-order
        backward differences, the first step backward Euler) for a prescribed journal
        motion eps(t) (e / C); returns the times (s) and film forces (N).  An
        independent check of Z(i w): no linearisation, no frequency domain.  The
        throttled pockets carry their temperature ratio T / T_s (hgb_model.film.pockets),
        in the nonlinear balances: the node's mass C P_m / (T / T_s), its energy C P_m / k,
        the curtain's flow as 1 / sqrt(T / T_s)."""
        eps = np.asarray(eps_of_t(0.0), float)
        n, N, m = self.g.n, self.N, self.pockets.m
        y = np.r_[(sol0.state if sol0 is not None else self.solve(eps).state), np.ones(m)]
        c, kappa = self.pockets.capacity, self.b.heat_capacity_ratio

        def held(y: np.ndarray, H: np.ndarray):            # gas (and pocket energy) held, / sigma
            q = self.storage(H) @ y[:N]
            q[n:] /= y[N:]
            return np.r_[q, c * y[n:N] / kappa]

        def system(y: np.ndarray, eps_n, H, a0: float):
            R, J, *_ = self.assemble(y[:N], eps_n)
            J = J + self.sigma * a0 * self.storage(H)
            if not m:
                return R, J
            Th = y[N:]
            r = 1.0 / np.sqrt(Th)
            Re = np.zeros(m)
            rows: list = []
            cols: list = []
            vals: list = []
            for i, t in enumerate(self.pockets.node_terms(y[:n], H, y[n:N])):
                out = float(np.sum(t.source))
                R[t.cells] += t.source * (1 - r[i])
                R[n + i] += out * (r[i] - 1)
                Re[i] = out / r[i] - t.throttle_flow
                node, th, sa0c = n + i, N + i, self.sigma * a0 * c[i]
                rows += [t.cells, [node, node, th, th], np.full(t.cells.size, th)]
                cols += [np.full(t.cells.size, th), [node, th, th, node], t.cells]
                vals += [0.5 * t.source * r[i] ** 3,
                         [sa0c * (1 / Th[i] - 1), -0.5 * out * r[i] ** 3 - sa0c * y[node] / Th[i] ** 2,
                          0.5 * out * r[i], t.residual_Pm + sa0c / kappa], t.source_P / r[i]]
            cat = np.concatenate
            J = sp.block_diag([J, sp.csc_matrix((m, m))], format='csc') + sp.csc_matrix(
                (cat(vals), (cat(rows), cat(cols))), shape=(N + m, N + m))
            return np.r_[R, Re], J

        q_prev = None
        q_now = held(y, self.film(eps, self.cell_theta))
        times, forces = [0.0], [self.force_nd(y[:N]) * self.force_scale]
        steps = int(round(t_end / dt))
        for k in range(1, steps + 1):
            t = k * dt
            eps_n = np.asarray(eps_of_t(t), float)
            H = self.film(eps_n, self.cell_theta)
            if q_prev is None:
                a0, hist = 1.0 / dt, q_now / dt
            else:
                a0, hist = 1.5 / dt, (2.0 * q_now - 0.5 * q_prev) / dt
            yn = y.copy()
            for _ in range(30):
                R, J = system(yn, eps_n, H, a0)
                d = _lu(J).solve(-(R + self.sigma * (a0 * held(yn, H) - hist)))
                yn += d
                if np.max(np.abs(d)) < 1e-13:
                    break
            q_prev, q_now = q_now, held(yn, H)
            y = yn
            times.append(t)
            forces.append(self.force_nd(y[:N]) * self.force_scale)
        return np.array(times), np.array(forces)
