"""Is a probe record fit for identification? (ROS-free)

A clipped probe (its signal pinned at the end of its measuring range, or an
amplifier saturating at a rail) or a flat-lined one (a dead channel, a frozen
driver repeating its last value) still yields a stabilisation diagram, and a
confident one: the clipping's harmonics and the steps of a stuck signal look
like modes.  Such windows are refused before the identification, with the
channel and the share of bad samples named.

Three tests per channel:
- **range**: samples at or beyond the probe's configured range [lo, hi] (m);
- **rails**: samples exactly at the record's own maximum or minimum: a
  continuous-valued signal (noise included) takes its extreme value once, a
  clipped one many times, whatever the unknown rail is;
- **stuck**: successive samples that are exactly equal away from the extremes
  (a sampled analogue signal with noise never repeats to the last bit), or zero
  variance.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class QualityLimits:
    """Probe range (m) and the largest accepted shares (0..1) of bad samples."""

    lo: float = -1e-3
    hi: float = 1e-3
    max_clipped: float = 0.001
    max_stuck: float = 0.05


@dataclass(frozen=True)
class ChannelQuality:
    name: str
    out_of_range: float      # share of samples at or beyond [lo, hi]
    at_rails: float          # share of samples equal to the record's max or min (beyond the one each)
    stuck: float             # share of successive samples that repeat exactly
    std: float               # standard deviation (m)

    def problems(self, limits: QualityLimits) -> list[str]:
        out = []
        if self.std == 0 or not np.isfinite(self.std):
            out.append(f'{self.name} probe is flat (zero variance)')
        elif self.stuck > limits.max_stuck:
            out.append(f'{self.name} probe is stuck: {self.stuck:.1%} of successive samples repeat '
                       f'(limit {limits.max_stuck:.1%})')
        if self.out_of_range > limits.max_clipped:
            out.append(f'{self.name} probe out of range [{limits.lo:g}, {limits.hi:g}] m in '
                       f'{self.out_of_range:.1%} of samples (limit {limits.max_clipped:.1%})')
        elif self.at_rails > limits.max_clipped:
            out.append(f'{self.name} probe clipped: {self.at_rails:.1%} of samples sit at its extreme values '
                       f'(limit {limits.max_clipped:.1%})')
        return out


def channel_quality(name: str, v: np.ndarray, limits: QualityLimits) -> ChannelQuality:
    v = np.asarray(v, float)
    n = max(v.size, 1)
    if v.size < 2:
        return ChannelQuality(name, 0.0, 0.0, 0.0, 0.0)
    out = np.count_nonzero((v <= limits.lo) | (v >= limits.hi)) / n
    if v.max() == v.min():
        return ChannelQuality(name, out, 0.0, 1.0, 0.0)                 # flat: neither clipped nor "stuck"
    rails = (max(np.count_nonzero(v == v.max()) - 1, 0) + max(np.count_nonzero(v == v.min()) - 1, 0)) / n
    at_extreme = (v[1:] == v.max()) | (v[1:] == v.min())          # repeats at a rail are clipping
    stuck = np.count_nonzero((np.diff(v) == 0) & ~at_extreme) / (n - 1)
    return ChannelQuality(name, out, rails, stuck, float(np.std(v)))


def check(x, y, limits: QualityLimits = QualityLimits()) -> list[str]:
    """The problems of a record (empty: fit for identification)."""
    return [p for name, v in (('x', x), ('y', y)) for p in channel_quality(name, v, limits).problems(limits)]
