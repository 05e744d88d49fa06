"""A Jacobian for scipy.optimize.least_squares that costs one model evaluation per
iteration instead of one per parameter (ROS-free): finite differences at the
start, then Broyden's rank-one update from the residuals least_squares has just
evaluated (J += (dr - J dx) dx^T / dx^T dx, the least change that maps the last step
onto its residual change), refreshed by finite differences every ``refresh``
updates.  The study's refits use it (a refit of three parameters: about 15
evaluations instead of 30-90); ``calibrate`` keeps full finite differences by default.
"""
from __future__ import annotations

from typing import Callable

import numpy as np


class BroydenJacobian:
    """Wraps residuals ``fun(x)``: use :meth:`fun` and :meth:`jac` as least_squares' fun
    and jac.  Deterministic: the same calls give the same Jacobians."""

    def __init__(self, fun: Callable[[np.ndarray], np.ndarray], step: float = 1e-3, refresh: int = 6):
        self._fun, self.step, self.refresh = fun, step, refresh
        self._seen: dict[bytes, np.ndarray] = {}
        self.J: np.ndarray | None = None
        self.x: np.ndarray | None = None
        self.r: np.ndarray | None = None
        self.updates = 0
        self.evaluations = 0

    def fun(self, x: np.ndarray) -> np.ndarray:
        key = np.asarray(x, float).tobytes()
        if key not in self._seen:
            self.evaluations += 1
            if len(self._seen) > 64:
                self._seen.pop(next(iter(self._seen)))
            self._seen[key] = np.asarray(self._fun(np.asarray(x, float)), float)
        return self._seen[key]

    def _finite(self, x: np.ndarray, r: np.ndarray) -> np.ndarray:
        J = np.empty((r.size, x.size))
        for j in range(x.size):
            h = self.step * max(1.0, abs(x[j]))
            xj = x.copy()
            xj[j] += h
            J[:, j] = (self.fun(xj) - r) / h
        self.updates = 0
        return J

    def jac(self, x: np.ndarray, *args) -> np.ndarray:
        x = np.asarray(x, float)
        r = self.fun(x)
        if self.J is None or self.updates >= self.refresh:
            self.J = self._finite(x, r)
        else:
            dx = x - self.x
            if dx @ dx > 0:
                self.J = self.J + np.outer(r - self.r - self.J @ dx, dx) / (dx @ dx)
                self.updates += 1
        self.x, self.r = x.copy(), r.copy()
        return self.J


__all__ = ['BroydenJacobian']
