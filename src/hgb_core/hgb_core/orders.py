"""Order vectors of one window of whole revolutions (ROS-free, numpy only): the equation
that :mod:`hgb_identification.order` tracks over a run-up and the dashboard's live 1X
panel uses on the last revolutions.

Convention: the shaft angle ``phi`` (rad) grows with rotation from the keyphasor mark;
order k's vector ``X_k`` (complex, m pk) is such that ``x(t) = Re(X_k e^{i k phi(t)})``;
its phase is a lag, ``-arg X_k`` in degrees 0-360 (:func:`lag_deg`).  In the window the
samples are fitted by least squares, weighted by a Hann taper, to
``a0 + a1 tau + sum_k Re((X_k + X'_k tau) e^{i k phi})``, ``tau`` the time from the
window's centre over its length (the angle as measured: exact for any speed change in
the window; the vectors' change across it fitted); ``a0`` is the centreline.
"""
from __future__ import annotations

import numpy as np

from .errors import IdentificationError
from .modal import TWO_PI


def unwrap_angle(angle: np.ndarray) -> np.ndarray:
    """The encoder angle (rad, wrapped to [0, 2 pi)) as a continuous shaft angle; refused
    where it does not advance monotonically (a reversal, or too few samples per revolution)."""
    phi = np.unwrap(np.asarray(angle, float))
    d = np.diff(phi)
    if d.size and np.mean(d < 0) > 0.01:
        raise IdentificationError('the encoder angle does not advance with time (a reverse rotation, or fewer '
                                  'than 2 samples per revolution): no order tracking')
    return phi


def window_vectors(t, phi, x, y, orders=(1,)):
    """One window's fit (module docstring): its centre time (s, as ``t``), speed (rpm,
    from the angle's rate), vectors ``X`` (order, probe x/y; complex m pk) and centreline
    (x, y; m).  ``t`` (s), ``phi`` (unwrapped, rad), ``x``, ``y`` (m): the window's samples."""
    t, phi = np.asarray(t, float), np.asarray(phi, float)
    tc = 0.5 * (t[0] + t[-1])
    tau = (t - tc) / (t[-1] - t[0])
    cols = [np.ones_like(t), tau]
    for k in orders:
        c, s = np.cos(k * phi), np.sin(k * phi)
        cols += [c, s, tau * c, tau * s]
    A = np.column_stack(cols)
    data = np.column_stack([x, y])
    w = np.hanning(t.size)                           # a tapered fit: the noise's leakage from a mode nearby is small
    sw = np.sqrt(w)[:, None]
    coef, *_ = np.linalg.lstsq(A * sw, data * sw, rcond=None)
    speed = np.polyfit(t - tc, phi, 1)[0] * 60 / TWO_PI
    X = np.array([coef[2 + 4 * j] - 1j * coef[3 + 4 * j] for j in range(len(orders))])     # (order, probe)
    return tc, speed, X, coef[0]


def lag_deg(X) -> np.ndarray:
    """Phase lag (degrees, 0-360) of vectors in the module's convention."""
    return np.mod(-np.degrees(np.angle(X)), 360.0)
