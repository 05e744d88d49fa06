"""Sliding window of probe samples for online identification (ROS-free).

Blocks are appended as they arrive; the window keeps the newest ``capacity``
samples of one contiguous record.  A gap (lost samples), a restart of the source
or a change of sample rate starts a new record: samples are never bridged across
a gap; repeated samples are dropped.
"""
from __future__ import annotations

import numpy as np

from hgb_core.probe_codec import Continuity, ProbeBlock


class SampleWindow:
    """Ring buffer of x, y, angle (m, m, rad) with continuity accounting."""

    def __init__(self, seconds: float, fs_max: float = 20000.0):
        self.seconds = float(seconds)
        self.capacity = int(np.ceil(self.seconds * fs_max))
        self._buf = np.full((3, self.capacity), np.nan)
        self.count = 0            # samples in the current contiguous record (capped)
        self._head = 0
        self.fs = None
        self.continuity = Continuity()
        self.resets = 0
        self.end_stamp_ns = None

    def append(self, block: ProbeBlock) -> str:
        """Add a block; returns its continuity verdict (see Continuity.classify).

        A repeated block is dropped, an overlapping one trimmed to its new samples;
        a gap, a restart of the source or a change of sample rate starts a new record.
        """
        verdict, k = self.continuity.feed(block)
        if verdict == 'repeat':
            return verdict
        first = k if verdict == 'overlap' else 0
        if verdict in ('gap', 'restart') or (self.fs is not None and abs(block.fs - self.fs) > 1e-6 * self.fs):
            self.clear()
            self.resets += 1
        if self.fs is None:
            self.fs = block.fs
            self.capacity_samples = max(1, min(self.capacity, int(round(self.seconds * self.fs))))
        angle = np.full(block.n, np.nan) if block.angle is None else block.angle
        data = np.vstack([block.x, block.y, angle])[:, first:][:, -self.capacity_samples:]
        n = data.shape[1]
        idx = (self._head + np.arange(n)) % self.capacity_samples
        self._buf[:, idx] = data
        self._head = (self._head + n) % self.capacity_samples
        self.count = min(self.count + n, self.capacity_samples)
        self.end_stamp_ns = block.stamp_ns + round((block.n - 1) * 1e9 / block.fs)
        return verdict

    def clear(self) -> None:
        self.count = 0
        self._head = 0
        self.fs = None

    @property
    def fill(self) -> float:
        """Fraction of the window that holds samples of the current record (0..1)."""
        return 0.0 if self.fs is None else self.count / self.capacity_samples

    def samples(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The current record, oldest first: x, y (m), angle (rad, NaN where not sampled)."""
        if self.count == 0:
            return np.empty(0), np.empty(0), np.empty(0)
        idx = (self._head - self.count + np.arange(self.count)) % self.capacity_samples
        out = self._buf[:, idx]
        return out[0], out[1], out[2]
