"""Preprocessing of probe records: detrending, anti-alias filtering and decimation,
and removal of the synchronous harmonics by order tracking (ROS-free)."""
from __future__ import annotations

import numpy as np
from scipy.signal import resample_poly

from hgb_core.modal import TWO_PI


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


def decimation_factor(fs: float, f_max: float) -> int:
    """The largest integer q with fs / q >= 2.5 f_max (at least 1)."""
    return max(int(fs // (2.5 * f_max)), 1)


def decimate(x: np.ndarray, fs: float, f_max: float) -> tuple[np.ndarray, float, int]:
    """Anti-alias filter (polyphase FIR, linear phase: sample k of the result is at
    sample k q of x) and decimate by :func:`decimation_factor`.  Returns (signal, new
    fs, q)."""
    q = decimation_factor(fs, f_max)
    if q == 1:
        return x, fs, 1
    return resample_poly(x, 1, q, axis=0), fs / q, q


def shaft_phase(n: int, fs: float, speed_rpm: float | None = None, angle: np.ndarray | None = None,
                block_seconds: float = 1.0, fit_step: int = 1) -> np.ndarray | None:
    """Shaft angle (rad, unwrapped) at each sample: from the encoder angle, smoothed
    by the least-squares line per block (removes the encoder's quantisation, follows
    speed drift; the lines fitted to every ``fit_step``-th sample, thousands per
    block), or from a constant speed.  None when neither is known."""
    t = np.arange(n) / fs
    if angle is not None and np.all(np.isfinite(angle)):
        a = np.asarray(angle, float)
        # unwrapped: less the whole turns between samples (a step of more than half a
        # turn is a wrap, as np.unwrap has it; in half its time)
        turns = np.empty_like(a)
        turns[0] = 0.0
        np.cumsum(np.round(np.diff(a) / TWO_PI), out=turns[1:])
        ph = a - TWO_PI * turns
        m = max(int(block_seconds * fs), 16)
        fit_step = max(min(int(fit_step), m // 16), 1)
        block = np.arange(n) // m
        sub = slice(None, None, fit_step)
        bs, ts, ps = block[sub], t[sub], ph[sub]
        count = np.bincount(bs, minlength=block[-1] + 1).astype(float)
        t_mid = np.bincount(bs, ts, minlength=count.size) / np.maximum(count, 1)
        tc = ts - t_mid[bs]                                              # time about each block's centre
        ph_mid = np.bincount(bs, ps, minlength=count.size) / np.maximum(count, 1)
        stt = np.bincount(bs, tc * tc, minlength=count.size)
        slope = np.divide(np.bincount(bs, tc * ps, minlength=count.size), stt, out=np.zeros_like(stt),
                          where=stt > 0)
        out = ph_mid[block] + slope[block] * (t - t_mid[block])
        return np.where((count < 2)[block], ph, out)                    # a block of 1 sample: itself
    if speed_rpm is not None:
        return TWO_PI * speed_rpm / 60.0 * t
    return None


def running_speed_hz(phase: np.ndarray, fs: float) -> float:
    """The mean running speed (Hz): the least-squares slope of the shaft angle."""
    tc = np.arange(phase.size) - (phase.size - 1) / 2.0
    return float(np.dot(tc, phase) / np.dot(tc, tc) * fs / TWO_PI)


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
        e1 = np.exp(1j * phase[s:e])                  # e^{i k phase} by products: one exp per sample
        B = np.empty((e - s, 2 * len(orders)))
        for j, k in enumerate(orders):
            ek = e1 ** k if k != 1 else e1
            B[:, 2 * j], B[:, 2 * j + 1] = ek.real, ek.imag
        # the normal equations (2 len(orders) square; lstsq: a shaft at rest makes them singular)
        coef, *_ = np.linalg.lstsq(B.T @ B, B.T @ X[s:e], rcond=None)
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
