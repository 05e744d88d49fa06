"""Critical speeds from a response curve (ROS-free, one place for the model's curves and
the measured ones): the peaks of an amplitude over speed, their amplification factor by
the half-power method, and the separation margins of API 684 (the tutorial to API 617's
rotordynamic requirements).  Speeds in rpm; margins as fractions.

- half-power method: the speeds N1 < Nc < N2 where the amplitude is the peak's 1/sqrt(2),
  ``AF = Nc / (N2 - N1)`` (for one mode of damping factor zeta, AF = 1 / (2 zeta));
- separation margin: the critical's distance from the operating range, as a fraction of
  the range's nearer end;
- required margin: none for AF < 2.5 (a critically damped response); otherwise, below the
  range ``min(16 %, 17 % (1 - 1 / (AF - 1.5)))`` and above it
  ``min(26 %, 10 % + 17 % (1 - 1 / (AF - 1.5)))``.
"""
from __future__ import annotations

import numpy as np

#: Below this amplification factor a response is critically damped: no margin required.
AF_CRITICALLY_DAMPED = 2.5


def orbit_axes(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Semi-major and semi-minor axes (m) of the orbit ``Re((X_x, X_y) e^{i w t})``: the
    forward ``|X_x + i X_y| / 2`` and backward ``|X_x - i X_y| / 2`` circles' sum and difference."""
    X = np.atleast_2d(X)
    fwd, bwd = np.abs(X[..., 0] + 1j * X[..., 1]) / 2, np.abs(X[..., 0] - 1j * X[..., 1]) / 2
    return fwd + bwd, np.abs(fwd - bwd)


def half_power(speeds_rpm, amplitude, k: int) -> dict:
    """The peak at index ``k`` (a local maximum), refined by the parabola through its
    three points, with its half-power speeds (None where a side's crossing is outside
    the curve) and amplification factor (None without both)."""
    sp, a = np.asarray(speeds_rpm, float), np.asarray(amplitude, float)
    if 0 < k < sp.size - 1:
        den = a[k - 1] - 2 * a[k] + a[k + 1]
        d = 0.5 * (a[k - 1] - a[k + 1]) / den if den != 0 else 0.0
        d = float(np.clip(d, -0.5, 0.5))
        nc = sp[k] + d * (sp[k + 1] - sp[k] if d >= 0 else sp[k] - sp[k - 1])
        peak = a[k] - 0.25 * (a[k - 1] - a[k + 1]) * d
    else:
        nc, peak = sp[k], a[k]
    half = peak / np.sqrt(2)
    n1 = n2 = None
    for j in range(k, 0, -1):
        if a[j - 1] <= half:
            n1 = float(sp[j - 1] + (sp[j] - sp[j - 1]) * (half - a[j - 1]) / (a[j] - a[j - 1]))
            break
    for j in range(k, sp.size - 1):
        if a[j + 1] <= half:
            n2 = float(sp[j] + (sp[j + 1] - sp[j]) * (a[j] - half) / (a[j] - a[j + 1]))
            break
    af = float(nc / (n2 - n1)) if n1 is not None and n2 is not None and n2 > n1 else None
    return {'speed_rpm': float(nc), 'amplitude_m': float(peak), 'half_power_rpm': [n1, n2],
            'amplification_factor': af}


def peaks(speeds_rpm, amplitude) -> list[dict]:
    """Every local maximum of an amplitude over increasing speeds, by :func:`half_power`
    (a model's smooth curve; a measured one is first screened for prominence)."""
    a = np.asarray(amplitude, float)
    return [half_power(speeds_rpm, a, k) for k in range(1, a.size - 1) if a[k] > a[k - 1] and a[k] >= a[k + 1]]


def separation_margin(nc: float, operating: tuple[float, float] | None) -> float | None:
    """The critical's distance from the operating speed range (fraction of the nearer
    end; 0 inside it); None without a range."""
    if operating is None:
        return None
    lo, hi = operating
    if lo <= nc <= hi:
        return 0.0
    return float((lo - nc) / lo) if nc < lo else float((nc - hi) / hi)


def required_margin(af: float | None, below: bool) -> float | None:
    """API 684's required separation margin (fraction) for a critical of amplification
    factor ``af`` below (``below``) or above the operating range (module docstring);
    None without an AF."""
    if af is None:
        return None
    if af < AF_CRITICALLY_DAMPED:
        return 0.0
    base = 0.17 * (1 - 1 / (af - 1.5))
    return float(min(0.16, base) if below else min(0.26, 0.10 + base))


def judge(peak: dict, operating: tuple[float, float] | None) -> dict:
    """A peak with its separation margin, the margin required and whether it is met
    (None without an operating range)."""
    sm = separation_margin(peak['speed_rpm'], operating)
    below = operating is not None and peak['speed_rpm'] < operating[0]
    req = required_margin(peak['amplification_factor'], below) if operating else None
    return {**peak, 'separation_margin': sm, 'required_margin': req,
            'margin_met': None if sm is None or req is None else bool(sm >= req)}
