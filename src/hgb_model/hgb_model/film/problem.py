"""What the film problem's parts need of it (ROS-free): the :class:`FilmProblem`
protocol that :class:`~hgb_model.film.reynolds.Reynolds` provides and its two
parts, the equilibrium (:mod:`.equilibrium`) and the perturbation
(:mod:`.perturbation`), use.  Nondimensional unless a unit is given."""
from __future__ import annotations


from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
import scipy.sparse as sp

from .geometry import Vector, Bearing, Grid
from .solution import Assembly, StaticSolution

if TYPE_CHECKING:
    from .pockets import Pockets


@runtime_checkable
class FilmProblem(Protocol):
    """The MRE on a grid at one speed and feed: its unknowns, geometry, scales and
    the residual's assembly."""

    b: Bearing                   # the bearing
    g: Grid                      # the finite-volume mesh
    N: int                       # unknowns: the film's cells, then the throttle nodes
    speed_rpm: float
    model: str                   # the feed law (hgb_model.film.feeds)
    src: list                    # the fed orifices: (k, cells, weights, P_s)
    sigma: float                 # the squeeze number's scale 12 mu R^2 / (p_a C^2) (s)
    force_scale: float           # p_a R^2 (N)
    area: np.ndarray             # cell areas
    cell_theta: np.ndarray       # cell centre angles (rad)
    cos: np.ndarray
    sin: np.ndarray
    pockets: Pockets             # the throttle nodes' volumes and the fed pockets' energy balances

    def assemble(self, x: np.ndarray, eps: Vector, jacobian: bool = True) -> Assembly: ...

    def solve(self, eps: Vector, P0: np.ndarray | None = None, tol: float = 1e-10, max_iter: int = 60) -> StaticSolution: ...

    def film(self, eps: Vector, theta: np.ndarray) -> np.ndarray: ...

    def state(self, x: np.ndarray, eps: Vector) -> np.ndarray: ...

    def storage(self, H: np.ndarray) -> sp.spmatrix: ...

    def force_nd(self, P: np.ndarray) -> np.ndarray: ...

    def force_matrix(self) -> np.ndarray: ...

    def _start(self, eps, tol: float = 1e-10, max_iter: int = 60) -> np.ndarray: ...

    def _static(self, x, eps, converged, it, res) -> StaticSolution: ...

    def _row_scales(self) -> np.ndarray: ...
