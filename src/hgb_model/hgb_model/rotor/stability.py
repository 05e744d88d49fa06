"""The stability threshold of the rotor-bearing system: the lowest speed where a
mode's real part crosses zero, by an exhaustive speed grid and Brent's method, or
by a coarse scan on the bearings' approximations and Brent's method on the exact
coefficients (ROS-free).  Functions of a :class:`~hgb_model.rotor.modes.RotorModel`
(they use its ``modes``)."""
from __future__ import annotations

from typing import Callable, NamedTuple

import numpy as np
from scipy.optimize import brentq

from .modes import Mode, RotorModel, whirl_direction

Progress = Callable[[int, int], None]


class Threshold(NamedTuple):
    """The threshold on a speed grid: speed (rpm) or None when stable on the grid,
    the mode that goes unstable, the largest real part (1/s) at each grid speed."""

    speed_rpm: float | None
    mode: Mode | None
    reals: np.ndarray


class FastThreshold(NamedTuple):
    """The threshold by scan and Brent: speed (rpm) or None when stable in range, the
    mode, the scanned speeds (rpm) and their largest real parts (1/s, on the bearings'
    approximations), and the number of modal evaluations it took."""

    speed_rpm: float | None
    mode: Mode | None
    speeds: np.ndarray
    reals: np.ndarray
    evaluations: int


#: The exact stage refines the modes whose approximated real part is within this of the
#: largest (1/s, plus a fraction of it): the others cannot hold the largest exact one.
PRUNE_MARGIN = (5.0, 0.2)


def max_real_part(model: RotorModel, speed_rpm: float, count: int = 8, exact: bool = True,
                  prune: bool = True) -> tuple[float, Mode]:
    """The largest real part (1/s) and its mode.  On the real-frequency fixed point:
    it vanishes where the complex-s one does (both are exact at Re lambda = 0), so
    the stability threshold is the same at a fraction of the cost.  ``prune``: the
    exact fixed point only for the modes whose approximated real part lies within
    :data:`PRUNE_MARGIN` of the largest (the approximations' error in Re lambda is
    far below it; ``prune=False`` refines every mode, the reference)."""
    if not (exact and prune) or not model.frequency_dependent:
        ms = model.modes(speed_rpm, count, exact=exact, complex_s=False)
        m = max(ms, key=lambda m: m.eigenvalue.real)
        return m.eigenvalue.real, m
    approx = model.modes(speed_rpm, count, exact=False, complex_s=False)
    top = max(m.eigenvalue.real for m in approx)
    floor = top - (PRUNE_MARGIN[0] + PRUNE_MARGIN[1] * abs(top))
    best = None
    for m in approx:
        if m.eigenvalue.real < floor:
            continue
        lam, shape, it = model._fixed_point(speed_rpm, m.eigenvalue, None, False, 1e-6, 50)
        if best is None or lam.real > best[0]:
            full = model.full_shape(shape)
            best = (lam.real, Mode(lam, full, whirl_direction(full), it))
    return best


def threshold_fast(model: RotorModel, lo_rpm: float, hi_rpm: float, count: int = 6, n_scan: int = 9,
               xtol_rpm: float = 1.0, progress: Progress | None = None) -> FastThreshold:
    """The same threshold as :func:`threshold` on a fine grid, with few evaluations:
    a coarse scan of the largest real part on the bearings' approximations
    (``n_scan`` speeds), the first sign change checked and, if need be, moved on
    the exact coefficients, then Brent's method on the exact ones.  An unstable
    window narrower than the scan step can be missed (the fine sweep would find
    it)."""
    speeds = np.linspace(lo_rpm, hi_rpm, max(int(n_scan), 2))
    calls = [0]
    done: dict[float, tuple[float, Mode]] = {}          # exact evaluations: Brent revisits its ends

    def exact(v):
        v = float(v)
        if v not in done:
            calls[0] += 1
            done[v] = max_real_part(model, v, count)
        return done[v][0]

    def unstable_mode(v):
        # the mode of the exact evaluation nearest v on the unstable side (Brent's last bracket
        # end; every caller has evaluated one there)
        up = [u for u, (r, _) in done.items() if r > 0]
        return done[min(up, key=lambda u: abs(u - v))][1]
    reals = []
    for i, v in enumerate(speeds):
        reals.append(max_real_part(model, float(v), count, exact=False)[0])
        calls[0] += 1
        if progress:
            progress(i + 1, len(speeds))
        if reals[-1] > 0:
            break
    reals = np.array(reals)
    k = len(reals) - 1
    if reals[k] <= 0:
        if exact(speeds[-1]) <= 0:
            return FastThreshold(None, None, speeds[:len(reals)], reals, calls[0])
        k = len(speeds) - 1
    if k == 0:
        if exact(speeds[0]) > 0:
            return FastThreshold(float(speeds[0]), unstable_mode(speeds[0]), speeds[:1], reals, calls[0])
        k = 1
    a, b = speeds[k - 1], speeds[k]
    fa, fb = exact(a), exact(b)
    while fa > 0 and k > 1:                    # the approximations put the crossing too high
        k -= 1
        b, fb = a, fa
        a = speeds[k - 1]
        fa = exact(a)
    if fa > 0:
        return FastThreshold(float(a), unstable_mode(a), speeds[:len(reals)], reals, calls[0])
    while fb <= 0 and k < len(speeds) - 1:     # ... or too low
        k += 1
        a, fa = b, fb
        b = speeds[k]
        fb = exact(b)
    if fb <= 0:
        return FastThreshold(None, None, speeds[:len(reals)], reals, calls[0])
    s = brentq(exact, a, b, xtol=xtol_rpm)
    return FastThreshold(float(s), unstable_mode(s), speeds[:len(reals)], reals, calls[0])


def threshold(model: RotorModel, speeds_rpm, count: int = 8, xtol_rpm: float = 1.0,
              progress: Progress | None = None, prune: bool = True) -> Threshold:
    """Lowest speed where a mode's real part crosses zero: bracketed on the speed
    grid, then located by Brent's method (``prune=False``: every mode refined
    exactly at every speed, the reference of the benchmark)."""
    speeds = np.asarray(speeds_rpm, float)
    reals, modes = [], []
    for i, s in enumerate(speeds):
        r, m = max_real_part(model, s, count, prune=prune)
        reals.append(r)
        modes.append(m)
        if progress:
            progress(i + 1, len(speeds))
    reals = np.array(reals)
    if reals[0] > 0:
        return Threshold(float(speeds[0]), modes[0], reals)
    idx = np.nonzero(reals > 0)[0]
    if idx.size == 0:
        return Threshold(None, None, reals)
    k = idx[0]
    s = brentq(lambda v: max_real_part(model, v, count, prune=prune)[0], speeds[k - 1], speeds[k], xtol=xtol_rpm)
    return Threshold(float(s), max_real_part(model, s + xtol_rpm, count, prune=prune)[1], reals)
