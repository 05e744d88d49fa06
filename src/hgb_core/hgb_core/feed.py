"""The feed pressures a prediction is made at (ROS-free; model_node's rule): the setpoints,
or a measured orifice pressure where the valve has settled off its setpoint.

A measured pressure is used only when it is fresh (newer than ``timeout_s``), has
settled (its readings over the last ``settle_s`` span at most ``tolerance_pa``, and
unsettled only past twice that: a sliding window with hysteresis, so that a transducer's
noise over hours never counts as a move) and
differs from the setpoint by more than ``tolerance_pa``: a valve that stopped short of
its setpoint.  While a valve is in transit after a setpoint
change, the prediction is the setpoint's, the point the feed is going to: a
prediction at a pressure passed on the way is never compared with an identified
mode (the identification's window is seconds long) and, at a new point each time,
only fills the model's caches (each point at 72x24 holds about 1-2 MB of them).
Pressures in Pa absolute, times in s on one monotonic clock.
"""
from __future__ import annotations

from collections import deque

import numpy as np


class _Readings:
    """One transducer's readings over the last ``settle_s`` (and the one before, which
    tells whether they cover it), and whether they have settled: updated with each
    reading, read by :attr:`steady`."""

    def __init__(self, settle_s: float, tolerance: float):
        self.settle_s = settle_s
        self.tolerance = tolerance
        self.kept: deque[tuple[float, float]] = deque()
        self.steady = False

    def add(self, t: float, v: float) -> None:
        """Keep the reading ``v`` at ``t``.  Settled once the readings cover the last
        ``settle_s`` and span at most the tolerance; unsettled again only when they span
        more than twice that (a move, not the noise's rare extremes: a window of 150 Pa
        noise spans over 1 kPa about once in 10^4, and a change of setpoint moves tens of
        kPa)."""
        self.kept.append((t, v))
        while len(self.kept) > 1 and self.kept[1][0] <= t - self.settle_s:
            self.kept.popleft()
        values = [x for _, x in self.kept]
        spread = max(values) - min(values)
        if self.steady:
            self.steady = spread <= 2 * self.tolerance
        else:
            self.steady = self.kept[0][0] <= t - self.settle_s and spread <= self.tolerance

    @property
    def latest(self) -> float:
        return self.kept[-1][1]

    @property
    def at(self) -> float:
        return self.kept[-1][0]


class FeedPressures:
    """The measured orifice pressures and the rule that picks the prediction's feed."""

    def __init__(self, orifices: int, tolerance_pa: float, timeout_s: float, settle_s: float = 1.0,
                 use_measured: bool = True):
        self.tolerance_pa = float(tolerance_pa)
        self.timeout_s = float(timeout_s)
        self.settle_s = float(settle_s)
        self.use_measured = bool(use_measured)
        self._readings = [_Readings(self.settle_s, self.tolerance_pa) for _ in range(int(orifices))]

    def measure(self, k: int, pressure_pa: float, t: float) -> bool:
        """Take orifice ``k``'s (0-based) reading at time ``t``; False (ignored) when it is
        not a finite positive pressure."""
        v = float(pressure_pa)
        if not (np.isfinite(v) and v > 0):
            return False
        self._readings[k].add(t, v)
        return True

    def choose(self, setpoints: np.ndarray | None, now: float) -> tuple[np.ndarray | None, str]:
        """The feed pressures of the prediction (Pa absolute; None: no setpoint yet) and, in
        words, which they are."""
        if setpoints is None:
            return None, 'no setpoints yet'
        sp = np.asarray(setpoints, float)
        last = [r if r.kept and now - r.at <= self.timeout_s else None for r in self._readings]
        fresh = [r is not None for r in last]
        if not self.use_measured or not any(fresh):
            return sp, 'setpoints'
        tol = self.tolerance_pa
        off = [r is not None and abs(r.latest - s) > tol for r, s in zip(last, sp)]
        settled = [r is not None and o and r.steady for r, o in zip(last, off)]
        out = np.array([r.latest if r is not None and s else p for r, s, p in zip(last, settled, sp)])
        wired = _orifices(fresh)
        used, moving = _orifices(settled), _orifices([o and not s for o, s in zip(off, settled)])
        words = f'measured at orifice(s) {wired}'
        if used:
            words += f'; off the setpoint at {used}, used there'
        if moving:
            words += f'; in transit at {moving}, the setpoint until it settles'
        if not used and not moving:
            words += ': on the setpoints'
        return out, words + ('' if all(fresh) else '; setpoints elsewhere')


def _orifices(flags) -> str:
    """'2,4': the 1-based orifice numbers whose flag is set."""
    return ','.join(str(k + 1) for k, f in enumerate(flags) if f)
