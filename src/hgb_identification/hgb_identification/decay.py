"""Free decays after impacts: detection, complex matrix-pencil fit of z = x + i y, and
the logarithmic decrement as a cross-check (ROS-free).

On the complex response z = x + i y a mode of eigenvalue lambda and shape (u, v) (the
complex amplitudes of e^{lambda t} at the two probes) is two poles: lambda with
amplitude u + i v (its forward part) and conj(lambda) with amplitude conj(u - i v)
(its backward part).  The pencil on z keeps modes of opposite whirl apart even where
they overlap in frequency (b@4000: 119 Hz backward and 125 Hz forward, their
half-power bands wider than their 6 Hz apart); an anisotropic film's modes are
ellipses, with both parts, which the identification joins again across the impacts
(:func:`hgb_identification.identify.decay_modes`): fitting z alone doubled each.
Each pole here is one part: its ``shape`` is (u, v) of a circular whirl,
:func:`shape_of` (a+, 0) or (0, a-).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hgb_core.modal import TWO_PI, EigenvalueMode, whirl, whirl_sense


@dataclass
class DecayPole(EigenvalueMode):
    eigenvalue: complex          # continuous, 1/s, Im > 0
    amplitude: float             # |(u, v)| at the start of the segment (m)
    shape: np.ndarray = None     # (u, v): complex amplitudes of e^{lambda t} in x and y (m)
    impact: int = -1             # the impact (index among the record's) whose decay it is of

    @property
    def whirl(self) -> str:
        return whirl(self.shape[0], self.shape[1])

    @property
    def whirl_sense(self) -> float:
        return whirl_sense(self.shape[0], self.shape[1])


def shape_of(forward: complex, backward: complex) -> np.ndarray:
    """(u, v) of a mode from the amplitudes of its forward part (u + i v, at lambda) and
    its backward part (conj(u - i v), at conj(lambda)) in z = x + i y."""
    b = np.conj(backward)
    return np.array([(forward + b) / 2, (forward - b) / 2j])


def detect_impacts(z: np.ndarray, fs: float, threshold: float = 5.0, window_s: float = 0.004,
                   min_gap_s: float = 0.25, pre_s: float = 0.1, pre_ratio: float = 3.0) -> list[int]:
    """Sample indices where the response jumps: short-time RMS of the sample-to-sample
    change above ``threshold`` times its median, at least ``min_gap_s`` apart; each
    index is the largest |z| shortly after the jump (the start of the free decay).
    An impact stands out of the response before it: its peak is at least ``pre_ratio``
    times the median |z| over the ``pre_s`` before the jump (a growing or limit-cycling
    whirl, or a touchdown's bounce, has no such quiet level before it)."""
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
        last = k
        before = np.abs(z[max(k - int(pre_s * fs), 0):max(k - w, 0)])
        if before.size and np.abs(z[start]) < pre_ratio * np.median(before):
            continue
        out.append(start)
    return out


def matrix_pencil(z: np.ndarray, fs: float, order: int) -> list[DecayPole]:
    """The poles of a complex sum of damped exponentials (Hua & Sarkar's matrix pencil,
    SVD-truncated to ``order`` poles), each a forward or backward part (see the module)."""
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
    out = []
    for l, a in zip(lam, amp):
        fwd = l.imag > 0
        shape = shape_of(complex(a), 0j) if fwd else shape_of(0j, complex(a))
        out.append(DecayPole(complex(l if fwd else np.conj(l)), float(np.linalg.norm(shape)), shape))
    return out


def fit_decay(z: np.ndarray, fs: float, start: int, length_s: float = 0.4, order: int = 8,  # noqa: PLR0913 - keyword options of a public entry point, each documented
              band=(20.0, 400.0), zeta_bounds=(0.002, 0.4), rel_amplitude: float = 0.1, pre_s: float = 0.1,
              ambient_ratio: float = 10.0) -> list[DecayPole]:
    """The physical poles of one free decay starting at sample ``start``: the segment
    from it to where the decay has sunk into the ambient response (its running peak
    below ``ambient_ratio`` x the median |z| of the ``pre_s`` before the impact;
    beyond, the fit would take the ambient response for a slower decay, biasing the
    damping low at the twin's default forcing: by 15 % on average at 3 x, 5 % at 10 x), at most
    ``length_s``."""
    seg = z[start + 1:start + 1 + int(length_s * fs)]
    before = np.abs(z[max(start - int(pre_s * fs), 0):max(start - int(0.01 * fs), 0)])
    if before.size and seg.size:
        peak = np.maximum.accumulate(np.abs(seg)[::-1])[::-1]             # the largest |z| from here on
        below = np.nonzero(peak < ambient_ratio * np.median(before))[0]
        if below.size:
            seg = seg[:max(int(below[0]), 4 * order)]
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
