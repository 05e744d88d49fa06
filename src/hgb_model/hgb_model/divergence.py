"""Real roots of the rotor on its bearings (ROS-free): a static divergence (a root at
s = 0) or a growth without oscillation (a root at a real s > 0), which the threshold
search, examining the oscillating modes (:mod:`hgb_model.rotor.stability`), does not see.

At a real s the matrix A(s) = M s^2 + C s + K + Z(s) (each bearing with an impedance at
its exact Z(s), :meth:`~hgb_model.rotor.modes.RotorModel.system_at`) is real.  At large s
it is M s^2 and has no negative eigenvalue, so an eigenvalue of A(s) below zero at some
s >= 0 means a real root at or above that s (A's eigenvalue passes zero on the way).  The
count is taken over :data:`REAL_S`.  The determinant's sign alone is not enough: a
divergence in x and in y together leaves it positive.

Spinning, the gyroscopic coupling can move a divergence's pair of roots off the real axis
(a -3e7 N/m ball bearing at 4000 rpm: 5866 +- 0.64j 1/s, a 0.1 Hz mode).  The search's
modes see such a pair; at real s its two negative eigenvalues of A(s) meet and leave the
real axis at small s, so it is still flagged (``count``), but ``largest_s`` is then not
where the roots are.  Not spinning, a real root is bracketed by ``largest_s`` and the
next s examined, and the search sees nothing of it (``src/hgb_model/test/test_divergence.py``).

A helper any layer may use (it needs only the model's ``system_at``), outside the
code that fingerprints the shipped derived files: the search does not call it;
``hgb-model stability --real-roots`` and ``docs/study/real_roots.py`` do
(docs/closed_loop.md, "Real eigenvalues").  The day the search does, it moves into
:mod:`hgb_model.rotor` and the derived files are rebuilt.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: The real s examined (1/s): 0 and 60 values from 1 to 3e4, time constants down to
#: 33 us (below the pockets' 0.15 ms residence time).
REAL_S = np.concatenate([[0.0], np.geomspace(1.0, 3e4, 60)])


class RealRoots(NamedTuple):
    """At one speed: the most eigenvalues of A(s) below zero over the s examined (0: no
    real root; a divergence in x and y together counts 2), and the largest s (1/s) where
    there was any (None: none)."""

    count: int
    largest_s: float | None


def real_roots(model, speed_rpm: float, sigma: np.ndarray = REAL_S) -> RealRoots:
    """:class:`RealRoots` of ``model`` (a :class:`~hgb_model.rotor.modes.RotorModel`) at
    ``speed_rpm`` (rpm) over the real ``sigma`` (1/s, each >= 0)."""
    most, where = 0, None
    for s in np.asarray(sigma, float):
        M, C, K = model.system_at(speed_rpm, complex(s, 0.0))
        mu = np.linalg.eigvals((M * s * s + C * s + K).real)
        real = np.abs(mu.imag) <= 1e-9 * np.abs(mu).max()
        n = int(np.sum(real & (mu.real < 0)))
        most = max(most, n)
        if n:
            where = float(s)
    return RealRoots(most, where)


__all__ = ['REAL_S', 'RealRoots', 'real_roots']
