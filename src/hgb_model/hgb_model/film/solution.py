"""The film problem's named results (ROS-free): the zeroth-order solution, one
assembly of the residual and its derivatives, a throttle node's terms."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp


@dataclass
class StaticSolution:
    """Zeroth-order solution (Eq. 14): pressure P = p / p_a on the grid and journal position."""

    P: np.ndarray
    eps: np.ndarray              # e / C
    converged: bool
    iterations: int
    residual: float
    force: np.ndarray            # film force on the journal (N)
    mass_flow_injected: np.ndarray = field(default_factory=lambda: np.zeros(0))   # per orifice (kg/s)
    mass_flow_out: float = 0.0   # out of both ends (kg/s)
    pocket_pressure: np.ndarray = field(default_factory=lambda: np.zeros(0))   # per orifice (Pa, absolute)
    warnings: list = field(default_factory=list)     # where a feed law is outside its physics
    state: np.ndarray = field(default_factory=lambda: np.zeros(0))   # P and the throttled pockets' P_m


class Assembly(NamedTuple):
    """The residual of the film problem and its derivatives at one state
    (:meth:`~hgb_model.film.reynolds.Reynolds.assemble`; nondimensional, N unknowns)."""

    R: np.ndarray                    # residual, N
    J: sp.csc_matrix | None          # dR/dx, N x N (None without the Jacobian)
    dR_deps: np.ndarray | None       # dR/d(e/C), N x 2
    flows: np.ndarray                # per-orifice mass flow injected (kg/s)
    outflow: float                   # mass flow out of both ends (kg/s)


class NodeTerms(NamedTuple):
    """A throttle node's terms at one state (:meth:`~hgb_model.film.pockets.Pockets.node_terms`;
    nondimensional, the source in the MRE's units)."""

    orifice: int                     # k, 0-based
    cells: np.ndarray                # the film cells of its curtain
    source: np.ndarray               # the curtain's source into them
    source_P: np.ndarray             # its derivative in their pressures
    source_H: np.ndarray             # ... in their film thickness
    source_Pm: np.ndarray            # ... in the node's pressure
    residual: float                  # the node's balance: curtain out - throttle in
    residual_Pm: float               # its derivative in the node's pressure (floored, see Pockets)
    throttle_flow: float             # the throttle's flow from the supply
