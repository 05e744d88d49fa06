"""The gas volumes of the feed (ROS-free): where each orifice's pocket sits, and the
pocket pressure node of a throttled orifice.  Used by hgb_model.film.reynolds.

Two arrangements, as the rig's orifice may have them:

* **No throttle** (the restriction is the curtain or the bore, hgb_model.film.feeds):
  the pocket is the bore below the pin, open to the film.  It is one pressure node
  at the orifice-weighted film pressure P_k = sum_c w_kc P_c and stores
  ``(V_k / (n R^2 C)) dP_k/dt`` (times sigma), taken from the cells with the same
  weights: the term ``sigma V_k / n w_k w_k^T dP/dt``.  An orifice that is not fed
  stores its ``dead_volume`` the same way (the bore below a closed pin, a plugged
  line): the gas it holds is distinct from the fed pocket's.

* **A throttle in series** (``Orifice.throttle_area``, the piezo pin's annular
  gap): the pocket lies between the throttle and the curtain, the classic
  arrangement of pneumatic hammer.  Its pressure P_m,k is an unknown of its own,
  after the film's n cells, with the balance::

      sigma (V_k / (n R^2 C)) dP_m,k/dt = S_t(P_s, P_m,k) - sum_c w_kc S_c(P_m,k, P_c, H_c)

  S_t the throttle's flow from the feed, S_c the curtain's into film cell c
  (both nondimensional as in hgb_model.film.feeds).  At steady state the throttle's
  flow is the curtain's; in motion the pocket's pressure lags the film, and the
  curtain's flow with it.

The throttled pocket's gas is replaced every 0.1-0.2 ms by its throughflow, so its
temperature T = T_s (1 + theta) is a state of its own (:meth:`Pockets.augment`): a
well-mixed pocket with adiabatic walls, fed at the supply's T_s through the throttle
and emptied at T through the curtain (whose flow goes as p / sqrt(T)).  Its mass
m = p V / (R_g T) and its energy (c_v m T = p V / (k - 1)) balance as::

    d(p V / (R_g T)) / dt = mdot_in - mdot_out
    V / (k R_g) dp/dt = T_s mdot_in - T mdot_out

At steady state T = T_s.  Linearised, theta obeys tau_r dtheta/dt + theta =
tau_r (k - 1) / k dp'/dt / p_0 with the residence time tau_r = m_0 / mdot_0, and the
pocket stores as ``V / (n_eff R_g T) dp/dt`` with 1 / n_eff(s) = 1/k + ((k - 1)/(2k)) /
(1 + s tau_r): adiabatic well above 1 / (2 pi tau_r), about 1.17 below it.

The volumes without throughflow (a dead volume, the bore of an unthrottled
orifice) keep one polytropic index n, the bearing's ``pocket_polytropic_index``: p /
rho^n constant stores ``V / (n R_g T) dp/dt``; :func:`conduction_index` gives a closed
bore's, set by conduction to its wall.

The film's rows get ``-w_kc S_c`` (a source); the node's residual is outflow minus
inflow, like the cells'.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.optimize import brentq
from scipy.special import jve

from .solution import NodeTerms


class Pockets:
    """Feed volumes and throttle nodes of one Reynolds problem.

    ``src``: the fed orifices as (k, cells, weights, P_s); ``feed_law(k)`` their
    restrictor laws.  ``nodes`` lists the throttled fed orifices (orifice model),
    whose pocket pressures are unknowns n .. n + len(nodes) - 1.
    """

    def __init__(self, bearing, grid, src, feed_law, model: str):
        self.b, self.n = bearing, grid.n
        self.feed_law = feed_law
        self.nodes = [(k, cells, w, Ps) for k, cells, w, Ps in src
                      if model == 'orifice' and bearing.orifices[k].throttle_area > 0]
        self.node_of = {k: i for i, (k, *_) in enumerate(self.nodes)}
        # each node's flow scale (its throttle's flow into ambient): the floor of its
        # self-derivative below (a fixed number per node, out of the assembly)
        self.flow_scale = np.array([feed_law(k).scale(Ps) for k, *_, Ps in self.nodes])
        self.m = len(self.nodes)
        self.N = self.n + self.m
        # gas stored per unit dP/dt: V / (R_g T) dp/dt at the throttle node (its temperature
        # is a state, :meth:`augment`), V / (n R_g T) elsewhere, n the polytropic index
        scale = 1.0 / (bearing.radius ** 2 * bearing.clearance)
        #: each throttle node's isothermal capacity V / (R_g T), nondimensional (times sigma)
        self.capacity = np.zeros(self.m)
        fed = {k for k, *_ in src}
        rows: list = []
        cols: list = []
        vals: list = []
        for k, ((cells, w), o) in enumerate(zip(grid.weights, bearing.orifices)):
            V = o.pocket_volume if k in fed else o.dead_volume
            if V <= 0:
                continue
            if k in self.node_of:
                i = self.n + self.node_of[k]
                self.capacity[self.node_of[k]] = V * scale
                rows.append([i])
                cols.append([i])
                vals.append([V * scale])
            else:
                rows.append(np.repeat(cells, cells.size))
                cols.append(np.tile(cells, cells.size))
                vals.append(np.outer(w, w).ravel() * V * scale / bearing.pocket_polytropic_index)
        cat = (lambda x: np.concatenate(x)) if rows else (lambda x: np.zeros(0))
        #: gas stored per unit dP/dt by the pockets (nondimensional, times sigma), N x N
        self.storage = sp.csc_matrix((cat(vals), (cat(rows).astype(int), cat(cols).astype(int))),
                                     shape=(self.N, self.N))

    def start(self, P: np.ndarray, H: np.ndarray) -> np.ndarray:
        """Node pressures where the throttle's flow meets the curtain's into a film
        at P, H (Brent's method between the film's lowest and the feed's pressure:
        the throttle's flow falls and the curtain's rises with P_m)."""
        Pm = np.zeros(self.m)
        for i, (k, cells, w, Ps) in enumerate(self.nodes):
            law = self.feed_law(k)
            lo, hi = min(float(np.min(P[cells])), Ps), Ps
            gap = lambda pm: law.throttle(Ps, pm)[0] - float(w @ law.curtain(P[cells], H[cells], pm)[0])  # noqa: E731, B023
            Pm[i] = brentq(gap, lo, hi, xtol=1e-13) if gap(lo) * gap(hi) < 0 else (lo if abs(gap(lo)) < abs(gap(hi)) else hi)
        return Pm

    def node_terms(self, P: np.ndarray, H: np.ndarray, Pm: np.ndarray) -> list[NodeTerms]:
        """The nodes' curtain flows and derivatives (s units), one :class:`NodeTerms` a node."""
        out = []
        for i, (k, cells, w, Ps) in enumerate(self.nodes):
            law = self.feed_law(k)
            s, s_P, s_H, s_Pm = law.curtain(P[cells], H[cells], Pm[i])
            st, st_Pm = law.throttle(Ps, Pm[i])
            # d(residual)/dP_m >= 0; it vanishes when the throttle chokes forward and the
            # curtain in reverse (the pocket then sees neither), a singular Newton matrix:
            # a floor of 1e-3 of the orifice's flow per p_a steers Newton out (the residual is exact)
            dnode = max(float(np.sum(w * s_Pm)) - st_Pm, 1e-3 * self.flow_scale[i])
            out.append(NodeTerms(k, cells, w * s, w * s_P, w * s_H, w * s_Pm, float(np.sum(w * s)) - st, dnode, st))
        return out

    def jacobian(self, J_film: sp.csc_matrix, terms: list[NodeTerms]):
        """The full Jacobian, N x N: the film block with the film-node and node rows."""
        if not self.m:
            return J_film
        n, N = self.n, self.N
        rows: list = []
        cols: list = []
        vals: list = []
        for i, t in enumerate(terms):
            rows += [t.cells, np.full(t.cells.size, n + i), [n + i]]
            cols += [np.full(t.cells.size, n + i), t.cells, [n + i]]
            vals += [-t.source_Pm, t.source_P, [t.residual_Pm]]
        cat = np.concatenate
        # the film block padded with empty columns (CSC: the column pointer repeats)
        film = sp.csc_matrix((J_film.data, J_film.indices, np.r_[J_film.indptr, np.full(N - n, J_film.nnz)]),
                             shape=(N, N))
        return film + sp.csc_matrix((cat(vals), (cat(rows), cat(cols))), shape=(N, N))

    def augment(self, J, S, terms: list[NodeTerms], Pm: np.ndarray, sigma: float):
        """The perturbation's J and S (N x N, S times sigma) with each throttle node's
        temperature theta_i = T' / T_s after them, (N + m) x (N + m) (the module's energy
        balance, linearised about T = T_s): the node's mass row stores C (dp' - p_0 dtheta),
        the curtain's flow falls as theta / 2 in the node's and its cells' rows, and
        theta's row is mdot_0 theta + C p_0 dtheta/dt - C (k - 1) / k dp'/dt = 0."""
        if not self.m:
            return J, S
        n, N, m = self.n, self.N, self.m
        kappa = self.b.heat_capacity_ratio
        jr: list = []
        jc: list = []
        jv_: list = []
        sr: list = []
        sc: list = []
        sv: list = []
        for i, t in enumerate(terms):
            node, th, c = n + i, N + i, sigma * self.capacity[i]
            jr += [t.cells, [node], [th]]
            jc += [np.full(t.cells.size, th), [th], [th]]
            jv_ += [0.5 * t.source, [-0.5 * float(np.sum(t.source))], [t.throttle_flow]]
            sr += [[node], [th], [th]]
            sc += [[th], [th], [node]]
            sv += [[-c * Pm[i]], [c * Pm[i]], [-c * (kappa - 1) / kappa]]
        cat = np.concatenate
        pad = lambda A: sp.block_diag([A, sp.csc_matrix((m, m))], format='csc')  # noqa: E731
        Ja = pad(J) + sp.csc_matrix((cat(jv_), (cat(jr), cat(jc))), shape=(N + m, N + m))
        Sa = pad(S) + sp.csc_matrix((cat(sv), (cat(sr), cat(sc))), shape=(N + m, N + m))
        return Ja.tocsc(), Sa.tocsc()


#: the frequency (Hz) and pressure (Pa) at which :func:`conduction_index` gives the
#: shipped closed volumes' index: the rig's first modes, the unfed bores' 2.6-4.8 bar
THERMAL_REFERENCE_HZ = 130.0
THERMAL_REFERENCE_PA = 3.5e5


def conduction_index(bore_diameter: float, pressure: float, frequency_hz: float = THERMAL_REFERENCE_HZ,
                     temperature: float = 293.15, gas_constant: float = 287.06, kappa: float = 1.4,
                     conductivity: float = 0.0257) -> float:
    """The polytropic index of gas in a closed cylindrical bore (diameter, m) whose wall
    holds its temperature, oscillating at a frequency (Hz) about a pressure (Pa): the
    thermal relaxation of a tube (Zwikker and Kosten), 1 / n = [1 + (k - 1) G(z)] / k,
    G = 2 J1(z) / (z J0(z)), z = r sqrt(-i w / alpha), alpha = lambda / (rho c_p) the
    gas's diffusivity (conductivity lambda in W/(m K)); the real part of 1 / n (the
    storage; the imaginary part, a small loss, is left out).  1 isothermal (narrow,
    slow), k adiabatic (wide, fast)."""
    rho = pressure / (gas_constant * temperature)
    cp = kappa * gas_constant / (kappa - 1)
    alpha = conductivity / (rho * cp)
    z = bore_diameter / 2 * np.sqrt(-1j * 2 * np.pi * frequency_hz / alpha)
    G = 2 * jve(1, z) / (z * jve(0, z))            # the scaled Bessel functions: no overflow at large z
    return float(1.0 / np.real((1 + (kappa - 1) * G) / kappa))
