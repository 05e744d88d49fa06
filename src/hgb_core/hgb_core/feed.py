"""The feed pressures a prediction is made at (ROS-free; model_node's rule): the setpoints,
or a measured orifice pressure where the valve has settled off its setpoint.

A measured pressure is used only when it is fresh (newer than ``timeout_s``), has
settled (its readings have stayed within ``tolerance_pa`` of one another for
``settle_s``) and differs from the setpoint by more than ``tolerance_pa``: a valve
that stopped short of its setpoint.  While a valve is in transit after a setpoint
change, the prediction is the setpoint's, the point the feed is going to: a
prediction at a pressure passed on the way is never compared with an identified
mode (the identification's window is seconds long) and, at a new point each time,
only fills the model's caches (each point at 72x24 holds about 1-2 MB of them).
Pressures in Pa absolute, times in s on one monotonic clock.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class _Band:
    """The readings of one transducer since they last moved by more than the tolerance."""
    low: float
    high: float
    since: float      # s: the first reading of the band
    latest: float
    at: float         # s: the latest reading's time


class FeedPressures:
    """The measured orifice pressures and the rule that picks the prediction's feed."""

    def __init__(self, orifices: int, tolerance_pa: float, timeout_s: float, settle_s: float = 1.0,
                 use_measured: bool = True):
        self.tolerance_pa = float(tolerance_pa)
        self.timeout_s = float(timeout_s)
        self.settle_s = float(settle_s)
        self.use_measured = bool(use_measured)
        self._bands: list[_Band | None] = [None] * int(orifices)

    def measure(self, k: int, pressure_pa: float, t: float) -> bool:
        """Take orifice ``k``'s (0-based) reading at time ``t``; False (ignored) when it is
        not a finite positive pressure."""
        v = float(pressure_pa)
        if not (np.isfinite(v) and v > 0):
            return False
        b = self._bands[k]
        if b is None or max(b.high, v) - min(b.low, v) > self.tolerance_pa:
            self._bands[k] = _Band(v, v, t, v, t)
        else:
            b.low, b.high, b.latest, b.at = min(b.low, v), max(b.high, v), v, t
        return True

    def choose(self, setpoints: np.ndarray | None, now: float) -> tuple[np.ndarray | None, str]:
        """The feed pressures of the prediction (Pa absolute; None: no setpoint yet) and, in
        words, which they are."""
        if setpoints is None:
            return None, 'no setpoints yet'
        sp = np.asarray(setpoints, float)
        bands = [b if b is not None and now - b.at <= self.timeout_s else None for b in self._bands]
        fresh = [b is not None for b in bands]
        if not self.use_measured or not any(fresh):
            return sp, 'setpoints'
        tol = self.tolerance_pa
        off = [b is not None and abs(b.latest - s) > tol for b, s in zip(bands, sp)]
        settled = [b is not None and o and now - b.since >= self.settle_s for b, o in zip(bands, off)]
        out = np.array([b.latest if b is not None and s else p for b, s, p in zip(bands, settled, sp)])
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
