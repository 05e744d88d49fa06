"""Onset of instability in a run-up, from the growth of the sub-synchronous response
(ROS-free).

Below the stability threshold an ambient-excited mode's response is stationary
(its level rises only as its damping falls); past it, the least-damped mode
grows as ``e^{sigma t}`` with ``sigma = Re(lambda) > 0``.  So: remove the
synchronous harmonics (order tracking on the shaft phase), keep the band below
``sub_ratio`` x the running speed, take the rms in short windows, and find the
first window from which the log level grows faster than ``rate_min`` (1/s) in
each of ``sustained`` consecutive fits over ``fit_s`` and then rises by at least
``growth`` times: that window's speed is the onset.  (A single fit is fooled by
the ambient level's scatter: past the threshold the growth lasts.)  The first
``skip_s`` of the record (the start's transient) are not searched.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, sosfiltfilt

from hgb_core.modal import TWO_PI

from .preprocess import detrend, remove_harmonics


@dataclass
class Onset:
    speed_rpm: float | None        # speed at the onset (None: no growth found)
    time_s: float | None
    times_s: np.ndarray            # window centres (s)
    level: np.ndarray              # sub-synchronous rms per window (m)
    speeds_rpm: np.ndarray         # speed per window (rpm)


def instability_onset(x, y, fs: float, speed_rpm, angle=None, band_low: float = 20.0, sub_ratio: float = 0.9,
                      window_s: float = 0.25, fit_s: float = 1.0, rate_min: float = 1.0,
                      growth: float = 10.0, sustained: int = 2, skip_s: float = 1.0) -> Onset:
    x, y = np.asarray(x, float), np.asarray(y, float)
    speed = np.broadcast_to(np.asarray(speed_rpm, float), x.shape)
    if angle is not None and np.all(np.isfinite(angle)):
        phase = np.unwrap(np.asarray(angle, float))
    else:
        phase = np.cumsum(TWO_PI * speed / 60.0) / fs
    X = np.column_stack([detrend(x), detrend(y)])
    X = remove_harmonics(X, phase, (1, 2), block=int(0.5 * fs))
    f_hi = sub_ratio * max(float(speed.min()), 1.0) / 60.0
    sos = butter(4, [band_low, max(f_hi, band_low * 1.5)], btype='bandpass', fs=fs, output='sos')
    Z = sosfiltfilt(sos, X, axis=0)
    m = int(window_s * fs)
    k = Z.shape[0] // m
    rms = np.sqrt((Z[:k * m] ** 2).reshape(k, m, 2).sum(axis=2).mean(axis=1))
    times = (np.arange(k) + 0.5) * window_s
    speeds = speed[:k * m].reshape(k, m).mean(axis=1)
    L = np.log(np.maximum(rms, 1e-30))
    w = max(int(fit_s / window_s), 2)

    def slope(a):
        return np.polyfit(times[a:a + w], L[a:a + w], 1)[0]
    for i in range(int(skip_s / window_s), k - sustained * w):
        # growth from window i on, sustained: every fit of the next ``sustained`` fit
        # lengths grows faster than rate_min (a noisy ambient level does not)
        if all(slope(i + j * w) > rate_min for j in range(sustained)) and L[i:].max() - L[i] > np.log(growth):
            return Onset(float(speeds[i]), float(times[i]), times, rms, speeds)
    return Onset(None, None, times, rms, speeds)
