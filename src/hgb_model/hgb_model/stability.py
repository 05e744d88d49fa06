"""The stability threshold of the rotor-bearing system: the lowest speed where a
mode's real part crosses zero, by an exhaustive speed grid and Brent's method, or
by a coarse scan on the bearings' approximations and Brent's method on the exact
coefficients (ROS-free).  Mixed into hgb_model.rotor_model.RotorModel (needs its
``modes``)."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import brentq

if TYPE_CHECKING:
    from .rotor_model import Mode


class Stability:
    """Largest real part and threshold speed of a model with ``modes(speed, count, ...)``."""

    def max_real_part(self, speed_rpm: float, count: int = 8, exact: bool = True) -> tuple[float, 'Mode']:
        """The largest real part (1/s) and its mode.  On the real-frequency fixed point:
        it vanishes where the complex-s one does (both are exact at Re lambda = 0), so
        the stability threshold is the same at a fraction of the cost."""
        ms = self.modes(speed_rpm, count, exact=exact, complex_s=False)
        m = max(ms, key=lambda m: m.eigenvalue.real)
        return m.eigenvalue.real, m

    def threshold_fast(self, lo_rpm: float, hi_rpm: float, count: int = 6, n_scan: int = 9,
                       xtol_rpm: float = 1.0, progress=None):
        """The same threshold as :meth:`threshold` on a fine grid, with few evaluations:
        a coarse scan of the largest real part on the bearings' approximations
        (``n_scan`` speeds), the first sign change checked and, if need be, moved on
        the exact coefficients, then Brent's method on the exact ones.  An unstable
        window narrower than the scan step can be missed (the fine sweep would find
        it).  Returns (speed or None, mode, scan speeds, scan real parts, evaluations)."""
        speeds = np.linspace(lo_rpm, hi_rpm, max(int(n_scan), 2))
        calls = [0]

        def exact(v):
            calls[0] += 1
            return self.max_real_part(float(v), count)[0]
        reals = []
        for i, v in enumerate(speeds):
            reals.append(self.max_real_part(float(v), count, exact=False)[0])
            calls[0] += 1
            if progress:
                progress(i + 1, len(speeds))
            if reals[-1] > 0:
                break
        reals = np.array(reals)
        k = len(reals) - 1
        if reals[k] <= 0:
            if exact(speeds[-1]) <= 0:
                return None, None, speeds[:len(reals)], reals, calls[0]
            k = len(speeds) - 1
        if k == 0:
            if exact(speeds[0]) > 0:
                return float(speeds[0]), self.max_real_part(float(speeds[0]), count)[1], speeds[:1], reals, calls[0]
            k = 1
        a, b = speeds[k - 1], speeds[k]
        fa, fb = exact(a), exact(b)
        while fa > 0 and k > 1:                    # the approximations put the crossing too high
            k -= 1
            b, fb = a, fa
            a = speeds[k - 1]
            fa = exact(a)
        if fa > 0:
            return float(a), self.max_real_part(float(a), count)[1], speeds[:len(reals)], reals, calls[0]
        while fb <= 0 and k < len(speeds) - 1:     # ... or too low
            k += 1
            a, fa = b, fb
            b = speeds[k]
            fb = exact(b)
        if fb <= 0:
            return None, None, speeds[:len(reals)], reals, calls[0]
        s = brentq(exact, a, b, xtol=xtol_rpm)
        return float(s), self.max_real_part(s + xtol_rpm, count)[1], speeds[:len(reals)], reals, calls[0]

    def threshold(self, speeds_rpm, count: int = 8, xtol_rpm: float = 1.0, progress=None):
        """Lowest speed where a mode's real part crosses zero: bracketed on the speed
        grid, then located by Brent's method.  Returns (speed or None, mode, real parts)."""
        speeds = np.asarray(speeds_rpm, float)
        reals, modes = [], []
        for i, s in enumerate(speeds):
            r, m = self.max_real_part(s, count)
            reals.append(r)
            modes.append(m)
            if progress:
                progress(i + 1, len(speeds))
        reals = np.array(reals)
        if reals[0] > 0:
            return float(speeds[0]), modes[0], reals
        idx = np.nonzero(reals > 0)[0]
        if idx.size == 0:
            return None, None, reals
        k = idx[0]
        s = brentq(lambda v: self.max_real_part(v, count)[0], speeds[k - 1], speeds[k], xtol=xtol_rpm)
        return float(s), self.max_real_part(s + xtol_rpm, count)[1], reals
