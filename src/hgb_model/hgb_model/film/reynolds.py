"""The zeroth-order modified Reynolds equation (MRE) of the paper, section 3.1,
Eqs. 5-14 and 16-18, on the finite-volume mesh: film pressure and journal
equilibrium (ROS-free).  The perturbation (Eq. 15, K and D, impedance at complex
frequency) and the time integration live in hgb_model.film.perturbation, the journal's
equilibrium under load in hgb_model.film.equilibrium, the feed's pockets in
hgb_model.film.pockets.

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

    sum_faces q.n dl  +  sigma (A_c H + v_c) dP/dt + sigma A_c P dH/dt  -  S_c  =  0,
    sigma = 12 mu R^2 / (p_a C^2)  (s),   S_c = 12 mu R_g T mdot_c / (p_a^2 C^3)

with mdot_c the mass flow (kg/s) the feed restrictors (hgb_model.film.feeds) inject
into the cell.  Each orifice k's pocket (the gas between restrictor and film,
volume V_k, hgb_model.film.pockets) is open to the film at the orifice-weighted film
pressure (the term ``sigma (V w w^T dP/dt)_c``, written v_c dP/dt below), or,
behind a throttle, a pressure node of its own between throttle and curtain: the
unknowns are then the n film pressures and one pocket pressure per throttled fed
orifice.  The Poiseuille flux uses
``P dP = d(P^2) / 2`` (exact on a face), the Couette flux a central
interpolation of P; P = 1 at both ends (Eq. 16), periodic in theta.

Film force on the journal (Eqs. 17-18, with the sign that makes it the force on
the journal): ``F = -int int (p - p_a) (cos theta, sin theta) R dtheta dz``, where
over a fed orifice's bore (area pi d^2 / 4) p is the pressure upstream of its
curtain (:meth:`Reynolds._force_terms`).
"""
from __future__ import annotations


import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .feeds import make_feed
from .geometry import Vector, Bearing, BearingError, Grid, check_injection_model
from .equilibrium import Equilibrium
from .perturbation import FilmDynamics
from .pockets import Pockets
from .solution import Assembly, StaticSolution

class Reynolds(FilmDynamics, Equilibrium):
    """The MRE on a grid at one speed and set of feed pressures.

    Parameters: ``bearing``, ``grid``, ``speed_rpm``, ``feed`` per-orifice feed
    pressures (Pa, absolute; <= ambient: not fed), ``injection_model`` (None: the
    bearing file's).
    """

    def __init__(self, bearing: Bearing, grid: Grid, speed_rpm: float, feed=None,
                 injection_model: str | None = None):
        injection_model = check_injection_model(injection_model or bearing.injection_model)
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
        # injection: per fed orifice, its index, cells, weights and feed pressure P_s
        b = self.b
        pa = b.ambient_pressure
        self.src = [(k, cells, w, pf / pa) for k, ((cells, w), pf) in enumerate(zip(g.weights, self.feed))
                    if pf > pa * (1 + 1e-12)]        # not fed: valve closed, no flow
        self._feeds: dict = {}
        for k, *_ in self.src:
            self.feed_law(k)                         # a law that cannot apply fails here
        # pocket volumes (every orifice's bore is there, fed or not) and throttle nodes
        self.pockets = Pockets(b, g, self.src, self.feed_law, self.model)
        self.N = self.pockets.N
        self._Fm, self._bore, self._bore_fixed = self._force_terms()

    def feed_law(self, k: int, model: str | None = None):
        """The restrictor law (hgb_model.film.feeds) of orifice k."""
        key = (model or self.model, k)
        if key not in self._feeds:
            self._feeds[key] = make_feed(key[0], self.b, self.b.orifices[k])
        return self._feeds[key]

    def storage(self, H: np.ndarray):
        """Gas stored per unit dP/dt (nondimensional, times sigma), sparse N x N:
        diag(A_c H) for the film plus the pockets (hgb_model.film.pockets)."""
        return sp.diags(np.r_[self.area * H, np.zeros(self.N - self.g.n)]) + self.pockets.storage

    def state(self, x: np.ndarray, eps: Vector) -> np.ndarray:
        """The unknowns from film pressures alone (the throttled pockets where their
        flows meet) or from a full state."""
        x = np.asarray(x, float)
        if x.size == self.N:
            return x
        return np.r_[x, self.pockets.start(x, self.film(np.asarray(eps, float), self.cell_theta))]

    def _source(self, P, H, Pm):
        """Per-cell source S (nondimensional), dS/dP, dS/dH, per-orifice mass flows
        (kg/s) and the throttle nodes' terms (hgb_model.film.pockets)."""
        n = self.g.n
        S, dP, dH = np.zeros(n), np.zeros(n), np.zeros(n)
        flows = np.zeros(len(self.b.orifices))
        for k, cells, w, Ps in self.src:
            if k not in self.pockets.node_of:
                s, sp_, sh = self.feed_law(k).flow(P[cells], H[cells], Ps)
                S[cells] += w * s
                dP[cells] += w * sp_
                dH[cells] += w * sh
                flows[k] = float(np.sum(w * s)) * self.mass_scale
        nodes = self.pockets.node_terms(P, H, Pm)
        for t in nodes:
            S[t.cells] += t.source
            dP[t.cells] += t.source_P
            dH[t.cells] += t.source_H
            flows[t.orifice] = t.throttle_flow * self.mass_scale   # from the supply, through the throttle
        return S, dP, dH, flows, nodes

    def pocket_pressures(self, x: np.ndarray) -> np.ndarray:
        """Per orifice, the pressure of its pocket (Pa, absolute): the throttled
        pocket's own, else the film pressure over its cells, weighted as its flow is."""
        n, node_of = self.g.n, self.pockets.node_of
        return np.array([x[n + node_of[k]] if k in node_of else float(w @ x[cells])
                         for k, (cells, w) in enumerate(self.g.weights)]) * self.b.ambient_pressure

    def _scatter(self, Ft, Fz, Fb) -> np.ndarray:
        """Net outflow per cell from face fluxes (theta faces, interior z faces, end faces)."""
        n = self.g.n
        return (np.bincount(self.ta, Ft, n) - np.bincount(self.tb, Ft, n) + np.bincount(self.za, Fz, n)
                - np.bincount(self.zb, Fz, n) + np.bincount(self.ba, Fb, n))

    def film(self, eps: Vector, theta: np.ndarray) -> np.ndarray:
        """H = h / C at angles theta for eps = e / C (journal displacement)."""
        return 1.0 - eps[0] * np.cos(theta) - eps[1] * np.sin(theta)

    # --- residual and Jacobians ---------------------------------------------------
    def assemble(self, x: np.ndarray, eps: Vector, jacobian: bool = True) -> Assembly:
        """Residual R (outflow - source per cell, then per throttle node) and its
        derivatives: J = dR/dx (sparse N x N), dR/deps (N x 2), with the per-orifice
        mass flows (kg/s) and the flow out of the ends.  x: the film pressures P, then
        the nodes' (:meth:`state`)."""
        x = self.state(x, eps)
        n = self.g.n
        P, Pm = x[:n], x[n:]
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
        R = self._scatter(Ft, Fz, Fb)
        S, dS_dP, dS_dH, flows, nodes = self._source(P, Hc, Pm)
        R = np.r_[R - S, [t.residual for t in nodes]]
        outflow = float(np.sum(Fb)) * self.mass_scale
        if not jacobian:
            return Assembly(R, None, None, flows, outflow)
        # dF/dP on theta faces
        dFt_a = self.t_len * (Ht ** 3 * Pa_ / self.t_dist + Lam * Ht * self.t_wa)
        dFt_b = self.t_len * (-Ht ** 3 * Pb_ / self.t_dist + Lam * Ht * self.t_wb)
        dFz_a = self.z_len * (Hz ** 3 * Za / self.z_dist)
        dFz_b = self.z_len * (-Hz ** 3 * Zb / self.z_dist)
        dFb = self.b_len * (Hb ** 3 * Pbnd / self.b_dist)
        vals = np.concatenate([dFt_a, dFt_b, -dFt_a, -dFt_b, dFz_a, dFz_b, -dFz_a, -dFz_b, dFb, -dS_dP])
        J = sp.csc_matrix((np.bincount(self._slot, vals, self._nnz), self._indices, self._indptr), shape=(n, n))
        J = self.pockets.jacobian(J, nodes)
        # dF/dH times dH/deps (dH/deps_x = -cos, dH/deps_y = -sin)
        dFt_H = self.t_len * (-3 * Ht ** 2 * (Pb_ ** 2 - Pa_ ** 2) / (2 * self.t_dist) + Lam * Pf)
        dFz_H = self.z_len * (-3 * Hz ** 2 * (Zb ** 2 - Za ** 2) / (2 * self.z_dist))
        dFb_H = self.b_len * (-3 * Hb ** 2 * (1.0 - Pbnd ** 2) / (2 * self.b_dist))
        dR_deps = np.zeros((self.N, 2))
        for j, trig in enumerate(self._trig):
            col = self._scatter(dFt_H * -trig[0], dFz_H * -trig[1], dFb_H * -trig[2])
            col -= dS_dH * -trig[3]
            dR_deps[:n, j] = col
            for i, node in enumerate(nodes):
                dR_deps[n + i, j] = node.source_H @ -trig[3][node.cells]
        return Assembly(R, J, dR_deps, flows, outflow)

    def force_nd(self, P: np.ndarray) -> np.ndarray:
        """Film force on the journal / (p_a R^2), Eqs. 17-18 with the journal's sign,
        with the bores' pressures (:meth:`force_matrix`); given film pressures alone
        (no throttle nodes' pressures), a throttled bore is taken at the film's."""
        n = self.g.n
        q = (P[:n] - 1.0) * self.area
        F = -np.array([q @ self.cos, q @ self.sin]) + self._bore @ P[:n] - self._bore_fixed
        if self.N > n:
            Pm = P[n:] if P.size == self.N else np.array([w @ P[cells] for _, cells, w, _ in self.pockets.nodes])
            F += self._Fm[:, n:] @ Pm
        return F

    def force_matrix(self) -> np.ndarray:
        """d(force_nd)/dx, 2 x N (:meth:`_force_terms`)."""
        return self._Fm

    def _force_terms(self):
        """d(force_nd)/dx (2 x N), the bores' share of its film columns (2 x n) and the
        constant part of the bores' force (2,).  Over an orifice's bore (area A =
        pi d^2 / 4) the journal sees the pressure upstream of the curtain, p_b, in place
        of the film's (which the cells carry with the orifice's weights w): the term
        ``-(P_b - w.P) A / R^2 (cos theta_k, sin theta_k)``, P_b the throttled pocket's
        pressure, or the feed's P_s when the curtain alone restricts (``orifice`` law,
        no throttle).  A bore that is not fed, or fed through a pipe law (``paper``,
        ``compressible``: the pipe restricts, the bore's exit is at the film's
        pressure), adds nothing."""
        n = self.g.n
        Fm = np.zeros((2, self.N))
        bore = np.zeros((2, n))
        fixed = np.zeros(2)
        for k, cells, w, Ps in self.src if self.model == 'orifice' else ():
            o = self.b.orifices[k]
            th = np.deg2rad(o.angle_deg)
            u = np.pi * o.diameter ** 2 / 4 / self.b.radius ** 2 * np.array([np.cos(th), np.sin(th)])
            bore[:, cells] += np.outer(u, w)
            if k in self.pockets.node_of:
                Fm[:, n + self.pockets.node_of[k]] -= u
            else:
                fixed += u * Ps
        Fm[:, :n] = -np.vstack([self.area * self.cos, self.area * self.sin]) + bore
        return Fm, bore, fixed

    # --- zeroth order (Eq. 14) ------------------------------------------------------
    def solve(self, eps: Vector, P0: np.ndarray | None = None, tol: float = 1e-10, max_iter: int = 60) -> StaticSolution:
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
        P, converged, it, res = self._newton(eps, P0, tol, max_iter)
        return self._static(P, eps, converged, it, res)

    def _start(self, eps, tol: float = 1e-10, max_iter: int = 60) -> np.ndarray:
        """Newton's starting pressure: ambient, or for the paper's feed model the
        compressible model's solution (see :meth:`solve`); throttle nodes start where
        their flows meet on that film (:meth:`state`)."""
        P0 = np.ones(self.g.n)
        if self.src and self.model == 'paper':
            self.model = 'compressible'
            try:
                P0 = self._newton(eps, P0, tol, max_iter)[0]
            finally:
                self.model = 'paper'
        return self.state(P0, eps)

    def _newton(self, eps, P, tol, max_iter):
        """Newton's method, backtracking on the largest scaled residual; with throttle
        nodes on its 2-norm (on the largest, Newton's steps from ambient shrink to
        nothing on fine grids)."""
        P = self.state(P, eps)
        R, J, *_ = self.assemble(P, eps)
        scale = self._row_scales()
        merit = (lambda r: np.linalg.norm(r / scale)) if self.pockets.m else (lambda r: np.max(np.abs(r)))
        res = np.max(np.abs(R / scale))
        converged, it = res < tol, 0
        while not converged and it < max_iter:
            it += 1
            dP = spla.splu(J, permc_spec='MMD_AT_PLUS_A').solve(-R)
            res0 = merit(R)
            step = 1.0
            for _ in range(12):
                Pn = P + step * dP
                if np.all(Pn > 0):
                    Rn, Jn, *_ = self.assemble(Pn, eps)
                    if merit(Rn) < res0:
                        break
                step *= 0.5
            else:
                if not np.all(Pn > 0):
                    break
            P, R, J = Pn, Rn, Jn
            res = np.max(np.abs(R / scale))
            converged = res < tol or (step == 1.0 and np.max(np.abs(dP)) < 1e-13 * np.max(P))
        return P, converged, it, res

    def _row_scales(self) -> np.ndarray:
        """Residual scale of each row: the film's cells one (:meth:`_residual_scale`),
        a throttle node its orifice's flow (its row balances the whole orifice's)."""
        return np.r_[np.full(self.g.n, self._residual_scale()), self.pockets.flow_scale]

    def _residual_scale(self) -> float:
        s = np.max(self.area) * max(1.0, self.Lam)
        for k, _, _, Ps in self.src:
            s = max(s, self.feed_law(k).scale(Ps) * 1e-3)
        return s

    def _static(self, x, eps, converged, it, res) -> StaticSolution:
        a = self.assemble(x, eps, jacobian=False)
        pockets = self.pocket_pressures(x)
        pa = self.b.ambient_pressure
        warnings = [w for k, _, _, Ps in self.src if (w := self.feed_law(k).warning(pockets[k] / pa, Ps))]
        return StaticSolution(P=x[:self.g.n], eps=np.asarray(eps, float), converged=converged, iterations=it,
                              residual=res, force=self.force_nd(x) * self.force_scale, mass_flow_injected=a.flows,
                              mass_flow_out=a.outflow, pocket_pressure=pockets, warnings=warnings,
                              state=x)

    def sector_force(self, P: np.ndarray, centre_deg: float, half_width_deg: float = 45.0) -> np.ndarray:
        """Film force on the journal from the sector centre +- half width (N): x, y."""
        d = (np.rad2deg(self.cell_theta) - centre_deg + 180) % 360 - 180
        m = np.abs(d) < half_width_deg
        q = (P[:self.g.n] - 1.0) * self.area * m
        return -np.array([q @ self.cos, q @ self.sin]) * self.force_scale
