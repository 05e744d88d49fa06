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

n is the bearing's ``pocket_polytropic_index``: the gas of a volume V at pressure p
holds m = p V / (R_g T) when isothermal (n = 1); compressed as p / rho^n = const it
stores dm/dt = V / (n R_g T) dp/dt, n = k when adiabatic.  One constant n is an
approximation (docs/model.md, "Polytropic index n"): a closed bore's conduction time
at 2.6-4.8 bar is 20-38 ms, and a fed pocket's gas is replaced every 0.15-0.17 ms, so
throughflow sets its index (a well-mixed energy balance: about 1.17 for 3 mm^3 at
130 Hz); the shipped 1.4 is the adiabatic bound.

The film's rows get ``-w_kc S_c`` (a source); the node's residual is outflow minus
inflow, like the cells'.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.optimize import brentq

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
        # gas stored per unit dP/dt: V / (n R_g T) dp/dt, n the polytropic index
        scale = 1.0 / (bearing.radius ** 2 * bearing.clearance * bearing.pocket_polytropic_index)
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
                rows.append([i])
                cols.append([i])
                vals.append([V * scale])
            else:
                rows.append(np.repeat(cells, cells.size))
                cols.append(np.tile(cells, cells.size))
                vals.append(np.outer(w, w).ravel() * V * scale)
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
            gap = lambda pm: law.throttle(Ps, pm)[0] - float(w @ law.curtain(P[cells], H[cells], pm)[0])  # noqa: E731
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
