"""The probes decimated for plotting (``/hgb/probe/decimated``, ROS-free).

A linear-phase FIR low-pass (scipy's ``firwin`` with a Kaiser window from ``kaiserord``:
cutoff at 0.4 x the output rate, transition 0.2 x it wide, 60 dB: flat to 0.1 % below
0.3 x the output rate, 150 Hz at the default 500 Hz) runs over the block stream with
its state carried from block to block, and every q-th sample of the running sample
count is kept, q = round(fs / rate).  A kept sample's time is its input sample's less
the filter's group delay, (taps - 1) / 2 / fs, so a tone in the pass band comes out
in phase with the input.  A block that does not follow the last one (a gap or a restart
in ``index``) starts the filter again from its first sample.
"""
from __future__ import annotations

import numpy as np
from scipy.signal import firwin, kaiserord, lfilter, lfilter_zi

#: The low-pass's stop-band attenuation (dB).
ATTENUATION_DB = 60.0


class Decimator:
    """Decimates (x, y) blocks from ``fs`` (Hz) to about ``rate`` (Hz)."""

    def __init__(self, fs: float, rate: float):
        if not (fs > 0 and 0 < rate <= fs):
            raise ValueError(f'decimation from {fs} Hz to {rate} Hz')
        self.fs = float(fs)
        self.q = max(1, round(fs / rate))
        out = self.fs / self.q
        if self.q > 1:
            n, beta = kaiserord(ATTENUATION_DB, 0.2 * out / (self.fs / 2))
            self.taps = firwin(n | 1, 0.4 * out, window=('kaiser', beta), fs=self.fs)     # odd: a whole-sample delay
        else:
            self.taps = np.ones(1)
        #: the filter's group delay (s)
        self.delay = (self.taps.size - 1) / 2 / self.fs
        self.rate = out
        self._zi: np.ndarray | None = None
        self._next_index: int | None = None

    def __call__(self, t0_s: float, first_index: int, x: np.ndarray, y: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The kept samples of a block whose first sample is at ``t0_s`` (s) with running
        number ``first_index``: (t (s, delay taken off), x, y)."""
        xy = np.vstack([np.asarray(x, float), np.asarray(y, float)])
        if self._zi is None or first_index != self._next_index:
            self._zi = lfilter_zi(self.taps, 1.0)[None, :] * xy[:, :1]
        out, self._zi = lfilter(self.taps, 1.0, xy, axis=1, zi=self._zi)
        self._next_index = first_index + xy.shape[1]
        keep = np.arange((-first_index) % self.q, xy.shape[1], self.q)
        return t0_s + keep / self.fs - self.delay, out[0, keep], out[1, keep]
