"""The twin's modal model over a ramp (ROS-free): the cubic through the exact modal
points around a speed (:func:`interpolate`, :func:`windows`) and the stability
threshold on it (:func:`threshold_along`)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .point import ModalPoint


def interpolate(points: list[ModalPoint], speed_rpm: float, lam_only: bool = False) -> ModalPoint:
    """The modal model at ``speed_rpm`` from 1-4 points at distinct speeds (same
    pressures): Lagrange's polynomial through them (cubic for 4), each mode of the
    point nearest in speed with the mode of each other point nearest in eigenvalue
    (a mode the nearest point lacks is not simulated; its own modes keep their order).
    The 1x response is the interpolated modes' own plus the interpolated rest of it.
    Exact at the points.  Over a ramp through the rig's thresholds a cubic through
    points 1250 rpm apart is within ~0.05 1/s of the exact eigenvalues in between
    (``tests/test_twin.py``; ``benchmarks/bench_twin.py`` prints it).  ``lam_only``:
    the eigenvalues only (the other fields are the nearest point's)."""
    sp = np.array([p.speed_rpm for p in points], float)
    ref = points[int(np.argmin(np.abs(sp - speed_rpm)))]
    if len(points) == 1 or ref.speed_rpm == speed_rpm:
        return ref
    weights = [float(np.prod([(speed_rpm - sp[m]) / (sp[k] - sp[m]) for m in range(sp.size) if m != k]))
               for k in range(sp.size)]
    modal, static = 0.0, 0.0
    for p, w in zip(points, weights):
        key = ('match', id(p))                    # p's modes in the order of ref's (nearest eigenvalue)
        if key not in ref.memo:
            ref.memo[key] = np.argmin(np.abs(p.lam[None, :] - ref.lam[:, None]), axis=1) if p.lam.size else []
        m, st = p.stacked()
        modal = modal + w * _aligned(m[ref.memo[key]], ref.stacked()[0])
        static = static + w * st
    if lam_only:
        return replace(ref, speed_rpm=float(speed_rpm), lam=modal[:, 0], memo={})
    return ref.with_stacked(speed_rpm, modal, static)   # the 1x responses: modal part exact, the rest interpolated


def _aligned(m: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Per-mode fields ``m`` ((r, 9 + 2P), as :meth:`ModalPoint.stacked`) with each mode's
    eigenvector phase turned to match ``ref``'s mode: an eigenvector is defined up to a
    complex factor beta (shape beta phi, participation g / beta), and where a mode's
    disc motion is nearly planar the point's own phase rule can flip it by pi between
    points.  Interpolating such shapes gives a mode whose products phi g are not the
    modes' (a contact force coupled to it as to a far stiffer or softer mode); aligned,
    the shapes are smooth in speed and each product phi g unchanged."""
    shapes, ref_shapes = m[:, 1:5], ref[:, 1:5]
    dot = np.sum(np.conj(shapes) * ref_shapes, axis=1)
    beta = np.where(np.abs(dot) > 0, dot / np.where(np.abs(dot) > 0, np.abs(dot), 1.0), 1.0)
    out = m.copy()
    out[:, 1:5] *= beta[:, None]
    out[:, 5:] /= beta[:, None]                     # every participation: g_disc, g_bearing, the planes'
    return out


def windows(points: list[ModalPoint], speeds) -> list[tuple[float, list[ModalPoint]]]:
    """For each speed within the points' (ascending) speeds, the up to four points
    around it that the twin's ramp interpolates through (two on each side where
    there are)."""
    sp = np.array([p.speed_rpm for p in points])
    out = []
    for s in speeds:
        i = int(np.clip(np.searchsorted(sp, s, side='right') - 1, 0, max(sp.size - 2, 0)))
        lo = int(np.clip(i - 1, 0, max(sp.size - 4, 0)))
        out.append((float(s), points[lo:lo + 4]))
    return out


def threshold_along(points: list[ModalPoint], resolution_rpm: float = 10.0) -> float | None:
    """Speed (rpm) where the largest real part of the eigenvalues first crosses zero
    along the points (ascending or descending speed), on the same cubic the twin's
    ramp runs on (:func:`windows`, :func:`interpolate`), sampled every
    ``resolution_rpm`` and linear between; None if it does not cross."""
    rising = points[-1].speed_rpm >= points[0].speed_rpm
    pts = points if rising else points[::-1]
    lo, hi = pts[0].speed_rpm, pts[-1].speed_rpm
    grid = np.linspace(lo, hi, max(int(np.ceil(abs(hi - lo) / resolution_rpm)) + 1, 2))
    if not rising:
        grid = grid[::-1]
    re = np.array([interpolate(w, s, lam_only=True).lam.real.max(initial=-np.inf) for s, w in windows(pts, grid)])
    if re[0] > 0:
        return float(grid[0])
    idx = np.nonzero(re > 0)[0]
    if idx.size == 0:
        return None
    k = idx[0]
    return float(grid[k - 1] + (grid[k] - grid[k - 1]) * (-re[k - 1]) / (re[k] - re[k - 1]))
