"""Free decays after impacts: detection, complex matrix-pencil fit of z = x + i y,
and the logarithmic decrement as a cross-check (ROS-free).

On the complex response z = x + i y a forward-whirling mode is a positive
frequency and a backward one a negative frequency, so the matrix pencil's
poles carry the whirl direction themselves.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from hgb_core.modal import TWO_PI, EigenvalueMode


@dataclass
class DecayPole(EigenvalueMode):
    eigenvalue: complex          # continuous, 1/s; Im > 0 forward, < 0 backward
    amplitude: float             # |a| at the start of the segment (m)

    @property
    def whirl(self) -> str:
        return 'forward' if self.eigenvalue.imag > 0 else 'backward'


def detect_impacts(z: np.ndarray, fs: float, threshold: float = 5.0, window_s: float = 0.004,
                   min_gap_s: float = 0.25) -> list[int]:
    """Sample indices where the response jumps: short-time RMS of the sample-to-sample
    change above ``threshold`` times its median, at least ``min_gap_s`` apart; each
    index is the largest |z| shortly after the jump (the start of the free decay)."""
    d = np.abs(np.diff(z, prepend=z[:1]))
    w = max(int(window_s * fs), 1)
    rms = np.sqrt(np.convolve(d ** 2, np.ones(w) / w, mode='same'))
    med = np.median(rms) + 1e-300
    above = np.nonzero(rms > threshold * med)[0]
    out, last = [], -np.inf
    gap = int(min_gap_s * fs)
    for k in above:
        if k - last < gap:
            continue
        seg = np.abs(z[k:k + 4 * w])
        start = k + int(np.argmax(seg)) if seg.size else k
        out.append(start)
        last = k
    return out


def matrix_pencil(z: np.ndarray, fs: float, order: int) -> list[DecayPole]:
    """Poles of a complex sum of damped exponentials (Hua & Sarkar's matrix pencil,
    SVD-truncated to ``order``) and their starting amplitudes."""
    N = z.size
    L = N // 3
    H = np.lib.stride_tricks.sliding_window_view(z, L + 1)          # (N - L) x (L + 1) Hankel
    _, s, Vh = np.linalg.svd(H, full_matrices=False)
    V = Vh[:order].T            # the rows of H are combinations of the rows of Vh: mu^k lives in Vh, not Vh^H
    V0, V1 = V[:-1], V[1:]
    mu = np.linalg.eigvals(np.linalg.pinv(V0) @ V1)
    mu = mu[np.abs(mu) > 1e-12]
    lam = np.log(mu) * fs
    B = mu[None, :] ** np.arange(N)[:, None]
    amp, *_ = np.linalg.lstsq(B, z, rcond=None)
    return [DecayPole(complex(l), float(abs(a))) for l, a in zip(lam, amp)]


def fit_decay(z: np.ndarray, fs: float, start: int, length_s: float = 0.4, order: int = 8,
              band=(20.0, 400.0), zeta_bounds=(0.002, 0.4), rel_amplitude: float = 0.1) -> list[DecayPole]:
    """The physical poles of one free decay starting at sample ``start``."""
    seg = z[start + 1:start + 1 + int(length_s * fs)]
    if seg.size < 4 * order:
        return []
    poles = matrix_pencil(seg, fs, order)
    good = [p for p in poles if band[0] <= p.frequency_hz <= band[1]
            and zeta_bounds[0] <= p.damping_factor <= zeta_bounds[1]]
    if not good:
        return []
    top = max(p.amplitude for p in good)
    return [p for p in good if p.amplitude >= rel_amplitude * top]


def log_decrement_damping(z: np.ndarray, fs: float, start: int, f_hz: float, cycles: int = 5) -> float:
    """Damping factor from the logarithmic decrement of |z| over ``cycles`` periods of a
    single dominant mode: delta = ln(A_0 / A_n) / n, zeta = delta / sqrt(4 pi^2 + delta^2)."""
    period = int(round(fs / f_hz))
    a0 = np.max(np.abs(z[start:start + period]))
    an = np.max(np.abs(z[start + cycles * period:start + (cycles + 1) * period]))
    if not (a0 > 0 and an > 0):
        return float('nan')
    delta = np.log(a0 / an) / cycles
    return float(delta / np.sqrt(TWO_PI ** 2 + delta ** 2))
