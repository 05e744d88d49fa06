"""Modal conventions shared by the model (hgb_model) and the identification
(hgb_identification), so that what they compare is defined once.

For an eigenvalue lambda (1/s) with Im lambda > 0: natural frequency
|lambda| / 2 pi, damped frequency Im lambda / 2 pi (Hz), damping factor
-Re lambda / |lambda|.  Whirl: for a response q = shape e^{lambda t}, the disc's
z = x + i y has forward amplitude |u + i v| / 2 and backward |u - i v| / 2, with
u, v the shape's x and y amplitudes; forward (with the spin, +x towards +y) when
the forward part dominates.
"""
from __future__ import annotations

from numpy.typing import ArrayLike

import numpy as np

TWO_PI = 2 * np.pi


class EigenvalueMode:
    """Mixin: modal parameters of an ``eigenvalue`` attribute (complex, 1/s)."""

    eigenvalue: complex

    @property
    def frequency_hz(self) -> float:
        return abs(self.eigenvalue) / TWO_PI

    @property
    def damped_frequency_hz(self) -> float:
        return self.eigenvalue.imag / TWO_PI

    @property
    def damping_factor(self) -> float:
        return -self.eigenvalue.real / abs(self.eigenvalue)


def whirl_sense(u: ArrayLike, v: ArrayLike) -> float:
    """(forward - backward) / (forward + backward) power of x and y amplitudes (complex,
    scalars or arrays of nodes): +1 circular forward, -1 circular backward, 0 planar."""
    u, v = np.asarray(u), np.asarray(v)
    fwd = np.sum(np.abs(u + 1j * v) ** 2)
    bwd = np.sum(np.abs(u - 1j * v) ** 2)
    return float((fwd - bwd) / (fwd + bwd)) if fwd + bwd > 0 else 0.0


def whirl(u: ArrayLike, v: ArrayLike) -> str:
    """'forward' or 'backward' from x and y amplitudes (complex, scalars or arrays of nodes)."""
    return 'forward' if whirl_sense(u, v) >= 0 else 'backward'
