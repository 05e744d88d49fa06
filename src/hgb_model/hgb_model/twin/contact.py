"""The twin's touchdown integration: the modal states driven through a block sample by
sample, with sub-steps, with the contact force of the journal on the bearing bore
(ROS-free).

One kernel, :func:`integrate`, written in plain loops: numba compiles it (cached
on disk after the first run) where numba is installed, and it runs as plain Python
where it is not (the same code, about 500x slower; ``TwinConfig`` and the results
are the same either way, ``tests/test_twin.py`` checks the two agree).

Per sub-step h = T / S of a sample (T = 1 / fs), the modal states obey
``eta <- e^{lambda h} eta + (e^{lambda h} - 1) / lambda (g_amb F + g_b f_c)``, the
ambient force F and the contact force ``f_c`` held over the sub-step.  The journal
is at ``pos = e0 + 2 Re(phi_b^T eta) + u_b`` (m); beyond the clearance C its normal
force is ``f_n = k_c (|pos| - C) + c_c v_n`` (only while it pushes, f_n > 0), with
Coulomb friction ``mu f_n`` against the journal's surface speed (+theta).
"""
from __future__ import annotations

import numpy as np

#: whether :func:`integrate` runs numba-compiled: None until its first call, which
#: imports numba (about 0.45 s with the cache load: a record that never touches down
#: does not pay it)
COMPILED: bool | None = None
_KERNEL = None


def _kernel():
    global COMPILED, _KERNEL
    if _KERNEL is None:
        try:                                # an accelerator where installed, not a requirement
            from numba import njit
            _KERNEL = njit(cache=True, nogil=True)(_integrate_loops)
            COMPILED = True
        except Exception:                   # absent, or a build that does not load here: the same code as Python
            _KERNEL, COMPILED = _integrate_loops, False
    return _KERNEL


def integrate(eta0, amb, a_s, hold_s, lam, phb, gb, e0, u_bear, clearance, k_c, c_c, mu, substeps):  # noqa: PLR0913 - a numba kernel takes its scalars one by one
    """Integrate n samples in contact.

    eta0 (r,) complex: the modal states at the block's start; amb (n, r) complex: the
    ambient drive per sub-step; a_s, hold_s (r,): ``e^{lambda h}`` and its hold factor;
    lam (r,); phb, gb (r, 2) complex: the modes' shape and participation at the
    bearing; e0 (2,) m: the film's static journal centre; u_bear (n, 2) m: the 1x
    response there; clearance (m), k_c (N/m), c_c (N s/m), mu, substeps.
    Returns etas (n, r) at each sample's end, the journal's radius (n,) m there, and
    whether the contact pushed in each sample (n,) bool.
    """
    return _kernel()(eta0, amb, a_s, hold_s, lam, phb, gb, e0, u_bear, clearance, k_c, c_c, mu, substeps)


def _integrate_loops(eta0, amb, a_s, hold_s, lam, phb, gb, e0, u_bear, clearance, k_c, c_c, mu, substeps):  # noqa: PLR0913 - a numba kernel takes its scalars one by one
    """:func:`integrate` in plain loops (what numba compiles)."""
    n, r = amb.shape
    etas = np.empty((n, r), np.complex128)
    radius = np.empty(n)
    touched = np.zeros(n, np.bool_)
    eta = eta0.copy()
    for k in range(n):
        for _ in range(substeps):
            px = e0[0] + u_bear[k, 0]
            py = e0[1] + u_bear[k, 1]
            for j in range(r):
                px += 2.0 * (phb[j, 0] * eta[j]).real
                py += 2.0 * (phb[j, 1] * eta[j]).real
            rad = np.sqrt(px * px + py * py)
            fx = 0.0
            fy = 0.0
            if rad > clearance:
                nx, ny = px / rad, py / rad
                vx = 0.0
                vy = 0.0
                for j in range(r):
                    le = lam[j] * eta[j]
                    vx += 2.0 * (phb[j, 0] * le).real
                    vy += 2.0 * (phb[j, 1] * le).real
                fn = k_c * (rad - clearance) + c_c * (vx * nx + vy * ny)
                if fn > 0.0:
                    # normal push -fn n and friction -mu fn t, t = (-ny, nx) the surface's +theta
                    fx = -fn * nx + mu * fn * ny
                    fy = -fn * ny - mu * fn * nx
                    touched[k] = True
            for j in range(r):
                eta[j] = a_s[j] * eta[j] + amb[k, j] + (gb[j, 0] * fx + gb[j, 1] * fy) * hold_s[j]
        for j in range(r):
            etas[k, j] = eta[j]
        px = e0[0] + u_bear[k, 0]
        py = e0[1] + u_bear[k, 1]
        for j in range(r):
            px += 2.0 * (phb[j, 0] * eta[j]).real
            py += 2.0 * (phb[j, 1] * eta[j]).real
        radius[k] = np.sqrt(px * px + py * py)
    return etas, radius, touched


def warm_up() -> None:
    """Compile :func:`integrate` (or load it from numba's cache) now, on one sample of
    the argument types the twin passes: a real-time generator calls this before it
    streams, so that its first touchdown does not stall it for the compile (seconds on
    a fresh install)."""
    c1, c2 = np.zeros(1, complex), np.zeros((1, 1), complex)
    integrate(c1, c2, c1, c1, c1, np.zeros((1, 2), complex), np.zeros((1, 2), complex), np.zeros(2),
              np.zeros((1, 2)), 1.0, 1.0, 0.0, 0.0, 1)
