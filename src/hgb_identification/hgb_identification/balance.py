"""Influence-coefficient balancing from run-ups or dwells (ROS-free): single-plane, and
two-plane with two trial runs, least squares over the probes and a speed band.

The rotor is linear in its unbalance: a run's 1X vectors (:mod:`hgb_identification.order`,
probe x and y at each speed) are ``V = V_0 + H W``, ``W`` the unbalance added in each
plane as a complex number (mass in the user's unit, g or g mm, times ``e^{i angle}``, the
angle in degrees from the keyphasor mark in the direction of rotation: the shaft angle's
sense, as ``hgb-runup --compare-model`` reports an unbalance).  A trial run with trial
``T_p`` in plane p gives the influence coefficients ``H_p = (V_p - V_ref) / T_p``; the
correction is the ``W_c`` that minimises ``|V_ref + H W_c|^2`` over every probe and speed
(``numpy.linalg.lstsq``), the predicted residual ``V_ref + H W_c``.
"""
from __future__ import annotations

import numpy as np

from .identify import IdentificationError
from .order import OrderTrack, interp_vectors


def vectors_at(tr: OrderTrack, speeds_rpm: np.ndarray, tolerance: float = 0.01) -> np.ndarray:
    """A track's 1X vectors (speed, probe) at the given speeds: per speed, the windows
    within ``tolerance`` (fraction) of it, fitted by a straight line in speed (real and
    imaginary parts; their mean where they span less than a tenth of that band, as a
    dwell's windows do), so that every window near a speed averages its noise away and a
    run-up's slope is not a bias; where fewer than 3 windows are near, interpolated
    between the nearest.  Refused where a speed is more than ``tolerance`` from every window."""
    s = tr.sorted_by_speed()
    j = s.orders.index(1)
    sp, X = s.speed_rpm, s.X[:, j, :]
    speeds_rpm = np.asarray(speeds_rpm, float)
    gap = np.min(np.abs(sp[None, :] - speeds_rpm[:, None]), axis=1)
    bad = np.nonzero(gap > tolerance * speeds_rpm)[0]
    if bad.size:
        raise IdentificationError(f'a run spans {sp.min():.0f}-{sp.max():.0f} rpm: no window near '
                                  f'{speeds_rpm[bad[0]]:.0f} rpm')
    out = interp_vectors(speeds_rpm, sp, X)
    for i, v in enumerate(speeds_rpm):
        h = tolerance * v
        near = np.abs(sp - v) <= h
        if near.sum() < 3:
            continue
        if np.ptp(sp[near]) < 0.1 * h:
            out[i] = X[near].mean(axis=0)
        else:
            A = np.column_stack([np.ones(near.sum()), sp[near] - v])
            coef, *_ = np.linalg.lstsq(A, X[near], rcond=None)
            out[i] = coef[0]
    return out


def band_speeds(tr: OrderTrack, band: tuple[float, float] | None, speed: float | None) -> np.ndarray:
    """The speeds a balance is computed at: one speed, or the reference run's windows in a
    band (at most 50, evenly picked)."""
    if speed is not None:
        return np.array([float(speed)])
    sp = np.sort(tr.speed_rpm)
    sel = sp[(sp >= band[0]) & (sp <= band[1])]
    if sel.size == 0:
        raise IdentificationError(f'--speeds {band[0]:g}:{band[1]:g}: the reference run spans '
                                  f'{sp.min():.0f}-{sp.max():.0f} rpm')
    return sel[np.linspace(0, sel.size - 1, min(sel.size, 50)).round().astype(int)]


def influence(reference: np.ndarray, trials: list[np.ndarray], masses: list[complex]) -> np.ndarray:
    """Influence coefficients (measurement, plane): ``(V_trial - V_ref) / T`` per plane,
    the measurements (speed, probe) flattened."""
    ref = reference.ravel()
    H = np.column_stack([(v.ravel() - ref) / m for v, m in zip(trials, masses)])
    if np.any(np.abs(H).max(axis=0) < 1e-300):
        raise IdentificationError('a trial run\'s vectors equal the reference\'s: no influence measured')
    return H


def correction(reference: np.ndarray, H: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The correction per plane (complex, the trial masses' unit), the predicted residual
    (speed, probe) and the condition number of ``H`` (two planes that the probes cannot
    tell apart: large)."""
    ref = reference.ravel()
    W, *_ = np.linalg.lstsq(H, -ref, rcond=None)
    resid = (ref + H @ W).reshape(reference.shape)
    sv = np.linalg.svd(H, compute_uv=False)
    return W, resid, float(sv[0] / sv[-1]) if sv[-1] > 0 else float('inf')


def polar(W: complex) -> tuple[float, float]:
    """(amount, angle in degrees 0-360) of an unbalance or correction."""
    return float(abs(W)), float(np.mod(np.degrees(np.angle(W)), 360.0))


def rms(V: np.ndarray) -> float:
    """The rms amplitude (m) of a set of vectors."""
    return float(np.sqrt(np.mean(np.abs(V) ** 2)))
