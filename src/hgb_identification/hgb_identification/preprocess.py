"""Preprocessing of probe records: detrending, anti-alias filtering and decimation,
and removal of the synchronous harmonics by order tracking (ROS-free)."""
from __future__ import annotations

import numpy as np
from hgb_core.modal import TWO_PI
from scipy.signal import resample_poly



def detrend(x: np.ndarray) -> np.ndarray:
    """Remove the mean and the linear trend (the probe's gap offset and its drift):
    the least-squares line in closed form, about the record's centre (well conditioned)."""
    x = np.asarray(x, float)
    n = x.size
    if n < 2:
        return x - x.mean() if n else x
    t = np.arange(n, dtype=float) - (n - 1) / 2.0
    mean = x.mean()
    slope = np.dot(t, x) / np.dot(t, t)
    return x - mean - slope * t


def decimate(x: np.ndarray, fs: float, f_max: float) -> tuple[np.ndarray, float, int]:
    """Anti-alias filter (polyphase FIR) and decimate by the largest integer q with
    fs / q >= 2.5 f_max.  Returns (signal, new fs, q)."""
    q = max(int(fs // (2.5 * f_max)), 1)
    if q == 1:
        return x, fs, 1
    return resample_poly(x, 1, q, axis=0), fs / q, q


def shaft_phase(n: int, fs: float, speed_rpm: float | None = None, angle: np.ndarray | None = None,
                block_seconds: float = 1.0) -> np.ndarray | None:
    """Shaft angle (rad, unwrapped) at each sample: from the encoder angle, smoothed
    by a straight line per block (removes the encoder's quantisation, follows speed
    drift), or from a constant speed.  None when neither is known."""
    t = np.arange(n) / fs
    if angle is not None and np.all(np.isfinite(angle)):
        ph = np.unwrap(np.asarray(angle, float))
        out = np.empty(n)
        m = max(int(block_seconds * fs), 16)
        for s in range(0, n, m):
            e = min(s + m, n)
            if e - s < 2:
                out[s:e] = ph[s:e]
                continue
            a, b = np.polyfit(t[s:e], ph[s:e], 1)
            out[s:e] = a * t[s:e] + b
        return out
    if speed_rpm is not None:
        return TWO_PI * speed_rpm / 60.0 * t
    return None


def running_speed_hz(phase: np.ndarray, fs: float) -> float:
    return float(np.polyfit(np.arange(phase.size) / fs, phase, 1)[0] / TWO_PI)


def remove_harmonics(x: np.ndarray, phase: np.ndarray, orders=(1, 2), block: int | None = None) -> np.ndarray:
    """Subtract the least-squares fit of cos(k phase), sin(k phase), k in orders,
    per block of samples (order tracking: the phase follows the shaft, the
    amplitudes may change from block to block).  x: (N,) or (N, l)."""
    X = np.array(x, float, copy=True)
    squeeze = X.ndim == 1
    if squeeze:
        X = X[:, None]
    n = X.shape[0]
    block = n if block is None else block
    for s in range(0, n, block):
        e = min(s + block, n)
        if e - s < 4 * len(orders) + 2:
            continue
        ph = phase[s:e]
        B = np.column_stack([f(k * ph) for k in orders for f in (np.cos, np.sin)])
        coef, *_ = np.linalg.lstsq(B, X[s:e], rcond=None)
        X[s:e] -= B @ coef
    return X[:, 0] if squeeze else X


def estimate_line(z: np.ndarray, fs: float, f0: float, span: float) -> tuple[float, float]:
    """Frequency (Hz) and amplitude of the strongest line of a signal within f0 +- span:
    maximises the periodogram by golden-section search (sub-bin precision)."""
    from scipy.optimize import minimize_scalar
    t = np.arange(len(z)) / fs
    zc = z if np.iscomplexobj(z) else z.astype(float)

    def neg(f):
        return -abs(np.sum(zc * np.exp(-1j * TWO_PI * f * t))) if np.iscomplexobj(zc) else \
            -np.hypot(np.sum(zc * np.cos(TWO_PI * f * t), axis=0), np.sum(zc * np.sin(TWO_PI * f * t), axis=0)).sum()
    r = minimize_scalar(neg, bounds=(f0 - span, f0 + span), method='bounded', options={'xatol': 1e-6})
    return float(r.x), float(-r.fun / len(z))
