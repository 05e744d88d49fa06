"""The stability threshold of the rotor-bearing system: the lowest speed where a
mode's real part crosses zero, by an exhaustive speed grid and Brent's method, or
by a coarse scan on the bearings' approximations and Brent's method on the exact
coefficients (ROS-free).  Functions of a :class:`~hgb_model.rotor.modes.RotorModel`
(they use its ``modes``).

What is examined, in one place (``hgb-model stability``, ``report``, the study, the
optimiser and the campaign report use these): every oscillating mode below
:data:`THRESHOLD_BELOW_HZ`, at least :data:`THRESHOLD_MODES` of them; the speeds of
:data:`THRESHOLD_SPEEDS`.  Real eigenvalues (a static divergence, a growth without
oscillation) are not examined by the search: sought on the film's exact impedance at
real s (``docs/study/real_roots.py``), the shipped files and the conclusions study's
points 1, 3, 4, 6 and 7 have none (strategies a-e, 2000-40000 rpm) while a negative-
spring control has them; the approximations' real eigenvalues are those of
coefficients frozen at whirl 0 (docs/closed_loop.md, "Real eigenvalues").
"""
from __future__ import annotations

from typing import Callable, NamedTuple

import numpy as np
from scipy.optimize import brentq

from .modes import Mode, RotorModel, whirl_direction

Progress = Callable[[int, int], None]

#: The threshold's one search range (rpm, START:STOP:STEP; the scan uses its ends,
#: ``--exhaustive`` every STEP): the rig's design range.
THRESHOLD_SPEEDS = '2000:40000:250'
THRESHOLD_RANGE_RPM = (2000.0, 40000.0)
#: Modes examined at each speed: every one below this damped frequency (Hz) ...
THRESHOLD_BELOW_HZ = 1500.0
#: ... and at least this many.
THRESHOLD_MODES = 10
#: The scan halves an interval whose larger end's largest real part lies within this
#: of zero (1/s; a 100 Hz mode at damping factor 0.016) ...
DENSE_MARGIN = 10.0
#: ... down to this step (rpm): a narrow unstable window is looked for where one could be.
DENSE_STEP_RPM = 1000.0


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


def examined_modes(model: RotorModel, speed_rpm: float, count: int = THRESHOLD_MODES, exact: bool = True
                   ) -> list[Mode]:
    """The oscillating modes a threshold examines at a speed: the lowest ``count`` and
    every other below :data:`THRESHOLD_BELOW_HZ`."""
    least = max(int(count), 1)
    n = least + 2                 # two spare: on the rig the tenth lies near 1500 Hz at some speeds
    while True:
        ms = model.modes(speed_rpm, n, exact=exact, complex_s=False)
        if len(ms) < n or ms[-1].damped_frequency_hz >= THRESHOLD_BELOW_HZ:
            break
        n += max(4, n // 2)
    return [m for i, m in enumerate(ms) if i < least or m.damped_frequency_hz < THRESHOLD_BELOW_HZ]


def max_real_part(model: RotorModel, speed_rpm: float, count: int = THRESHOLD_MODES, exact: bool = True,
                  prune: bool = True) -> tuple[float, Mode]:
    """The largest real part (1/s) of the examined modes (:func:`examined_modes`) and
    its mode.  On the real-frequency fixed point:
    it vanishes where the complex-s one does (both are exact at Re lambda = 0), so
    the stability threshold is the same at a fraction of the cost.  ``prune``: the
    exact fixed point only for the modes whose approximated real part lies within
    :data:`PRUNE_MARGIN` of the largest (the approximations' error in Re lambda is
    far below it; ``prune=False`` refines every mode, the reference)."""
    if not (exact and prune) or not model.frequency_dependent:
        m = max(examined_modes(model, speed_rpm, count, exact), key=lambda m: m.eigenvalue.real)
        return m.eigenvalue.real, m
    approx = examined_modes(model, speed_rpm, count, exact=False)
    top = max(m.eigenvalue.real for m in approx)
    floor = top - (PRUNE_MARGIN[0] + PRUNE_MARGIN[1] * abs(top))
    best = None
    for m in approx:
        if m.eigenvalue.real < floor:
            continue
        lam, shape, it = model._fixed_point(speed_rpm, m.eigenvalue, None, False, 1e-6, 50)
        full = model.full_shape(shape)
        cand = Mode(lam, full, whirl_direction(full), it)
        if best is None or cand.eigenvalue.real > best[0]:
            best = (cand.eigenvalue.real, cand)
    return best


def _scan(real_at: Callable[[float], tuple[float, float]], lo: float, hi: float, n_scan: int,
          progress: Progress | None):
    """The coarse scan: ``n_scan`` speeds from ``lo`` to ``hi``; ``real_at(v)`` gives the
    largest real part of the examined modes and of those below
    :data:`THRESHOLD_BELOW_HZ`.  An interval is halved down to :data:`DENSE_STEP_RPM`
    where the latter lies within :data:`DENSE_MARGIN` of zero at either end (not the
    former: the shaft's high modes, 3.7 kHz at damping factor 1e-4, sit at a constant -1.8 1/s
    above the film's range and would refine every interval); the scan stops at the
    first speed with a positive real part.  Returns the scanned speeds, their largest
    real parts and the speeds not reached."""
    grid = np.linspace(lo, hi, max(int(n_scan), 2))
    speeds, found = [float(grid[0])], [real_at(float(grid[0]))]
    pending = [float(v) for v in grid[:0:-1]]         # a stack: the next speed on top
    while pending and found[-1][0] <= 0:
        b = pending[-1]
        rb = real_at(b)
        near = max(found[-1][1], rb[1]) > -DENSE_MARGIN
        if rb[0] <= 0 and near and b - speeds[-1] >= 2 * DENSE_STEP_RPM - 1e-9:
            pending.append(0.5 * (speeds[-1] + b))
            continue
        pending.pop()
        speeds.append(b)
        found.append(rb)
        if progress:
            progress(len(speeds), len(speeds) + len(pending))
    return speeds, np.array([r[0] for r in found]), pending[::-1]


def threshold_fast(model: RotorModel, lo_rpm: float, hi_rpm: float, count: int = THRESHOLD_MODES, n_scan: int = 9,
               xtol_rpm: float = 1.0, progress: Progress | None = None) -> FastThreshold:
    """The same threshold as :func:`threshold` on a fine grid, with few evaluations:
    a coarse scan of the largest real part on the bearings' approximations
    (``n_scan`` speeds), the first sign change checked and, if need be, moved on
    the exact coefficients, then Brent's method on the exact ones.  Where the scan
    comes within :data:`DENSE_MARGIN` of zero its step is halved down to
    :data:`DENSE_STEP_RPM` (:func:`_scan`); an unstable window narrower than that, or
    one the scan sees only further from zero, can still be missed (a larger
    ``n_scan``, or the exhaustive sweep, looks closer)."""
    calls = [0]
    done: dict[float, tuple[float, Mode]] = {}          # exact evaluations: Brent revisits its ends
    scanned: dict[float, tuple] = {}                     # approximated ones: the scan revisits its ends

    def exact(v):
        v = float(v)
        if v not in done:
            calls[0] += 1
            done[v] = max_real_part(model, v, count)
        return done[v][0]

    def approximate(v):
        if v not in scanned:
            calls[0] += 1
            ms = examined_modes(model, v, count, exact=False)
            band = [m.eigenvalue.real for m in ms if m.damped_frequency_hz < THRESHOLD_BELOW_HZ]
            scanned[v] = (max(m.eigenvalue.real for m in ms), max(band, default=-np.inf))
        return scanned[v]

    def unstable_mode(v):
        # the mode of the exact evaluation nearest v on the unstable side (Brent's last bracket
        # end; every caller has evaluated one there)
        up = [u for u, (r, _) in done.items() if r > 0]
        return done[min(up, key=lambda u: abs(u - v))][1]
    scan, reals, rest = _scan(approximate, lo_rpm, hi_rpm, n_scan, progress)
    speeds = scan + rest
    k = len(reals) - 1
    if reals[k] <= 0:
        if exact(speeds[-1]) <= 0:
            return FastThreshold(None, None, np.array(scan), reals, calls[0])
        k = len(speeds) - 1
    if k == 0:
        if exact(speeds[0]) > 0:
            return FastThreshold(float(speeds[0]), unstable_mode(speeds[0]), np.array(scan[:1]), reals, calls[0])
        k = 1
    a, b = speeds[k - 1], speeds[k]
    fa, fb = exact(a), exact(b)
    while fa > 0 and k > 1:                    # the approximations put the crossing too high
        k -= 1
        b, fb = a, fa
        a = speeds[k - 1]
        fa = exact(a)
    if fa > 0:
        return FastThreshold(float(a), unstable_mode(a), np.array(scan), reals, calls[0])
    while fb <= 0 and k < len(speeds) - 1:     # ... or too low
        k += 1
        a, fa = b, fb
        b = speeds[k]
        fb = exact(b)
    if fb <= 0:
        return FastThreshold(None, None, np.array(scan), reals, calls[0])
    s = brentq(exact, a, b, xtol=xtol_rpm)
    return FastThreshold(float(s), unstable_mode(s), np.array(scan), reals, calls[0])


def threshold(model: RotorModel, speeds_rpm, count: int = THRESHOLD_MODES, xtol_rpm: float = 1.0,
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
