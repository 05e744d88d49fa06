"""The rotor-bearing eigenvalue problem of the paper's Eq. 4,
``M q'' + (C + Omega G) q' + K q = 0``: modes, Campbell diagram, unbalance
response (ROS-free).  The rotor and its matrices: hgb_model.rotor; the stability
threshold: hgb_model.rotor.stability (mixed into :class:`RotorModel`).

A gas bearing's K(w) and D(w) depend on the whirl frequency; each mode's
eigenvalue is then found with the coefficients evaluated at that mode's own
damped frequency |Im lambda| / 2 pi, iterated to a fixed point, and finally with
the film's impedance at complex s = lambda (``modes``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from hgb_core.modal import EigenvalueMode, whirl

from hgb_core.modal import TWO_PI

from .fe import Rotor
from hgb_core.errors import ModelError
from hgb_model.film import BearingError

#: the fixed point's tolerance on the bearings' approximations (Hz): their first stage
APPROX_TOL_HZ = 1e-4


@dataclass
class Mode(EigenvalueMode):
    """One mode (one of a conjugate pair): eigenvalue (1/s), its displacement shape,
    whirl; frequencies and damping factor as defined in hgb_core.modal."""

    eigenvalue: complex
    shape: np.ndarray
    whirl: str
    iterations: int = 0
    #: with ``modes(left=True)``: the left eigenvector w of the state matrix x' = A x
    #: (reduced coordinates), ``w^T A = lambda w^T``, scaled so that w^T v = 1 for the
    #: right one v = [q; lambda q], q the mode's shape in those coordinates
    left: np.ndarray | None = None

    @property
    def vertical_ratio(self) -> float:
        """The orbit's orientation: the norm of the y amplitudes over that of the x
        amplitudes, all nodes (above 1: vertically polarised)."""
        u, v = np.linalg.norm(self.shape[0::4]), np.linalg.norm(self.shape[1::4])
        return float(v / u) if u > 0 else float('inf')

    def to_dict(self) -> dict:
        return {'frequency_hz': self.frequency_hz, 'damped_frequency_hz': self.damped_frequency_hz,
                'damping_factor': self.damping_factor, 'whirl': self.whirl,
                'real_part': self.eigenvalue.real, 'vertical_ratio': self.vertical_ratio}


def whirl_direction(shape: np.ndarray) -> str:
    """Forward or backward (hgb_core.modal.whirl) from the translational amplitudes
    u, v of all nodes."""
    return whirl(shape[0::4], shape[1::4])


def state_matrix(M, C, K, Minv=None) -> np.ndarray:
    n = M.shape[0]
    Minv = np.linalg.inv(M) if Minv is None else Minv
    A = np.zeros((2 * n, 2 * n), np.result_type(C, K))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Minv @ K
    A[n:, n:] = -Minv @ C
    return A


def eigen(M, C, K, Minv=None):
    """All eigenvalues and displacement shapes of M q'' + C q' + K q = 0, from the
    first-order form x' = A x, A = [[0, I], [-M^-1 K, -M^-1 C]] (M is positive definite)."""
    n = M.shape[0]
    lam, vec = sla.eig(state_matrix(M, C, K, Minv), check_finite=False, overwrite_a=True)
    return lam, vec[:n]


def eigenvectors(A: np.ndarray, lam: complex, left: bool = False):
    """The right eigenvector v of A at its eigenvalue ``lam`` (unit norm) and, with
    ``left``, the left one w (``w^T A = lam w^T``, scaled to w^T v = 1; else None):
    inverse iteration, two steps from a flat start, with the shift 1e-10 |lam| off
    ``lam`` (one LU; a full eig with vectors costs 20-40 times more)."""
    n = A.shape[0]
    lu = sla.lu_factor(A - (lam + 1e-10 * abs(lam)) * np.eye(n), check_finite=False)

    def iterate(trans):
        x = np.ones(n, complex)
        for _ in range(2):
            x = sla.lu_solve(lu, x, trans=trans, check_finite=False)
            x = x / np.linalg.norm(x)
        return x
    v = iterate(0)
    if not left:
        return v, None
    w = iterate(1)
    return v, w / (w @ v)


def _pick(lam, vec, count=None):
    """One eigenvalue per conjugate pair (Im > 0, underdamped), ascending by |lambda|."""
    keep = np.isfinite(lam) & (lam.imag > 1e-6 * np.maximum(np.abs(lam), 1.0))
    lam, vec = lam[keep], vec[:, keep]
    order = np.argsort(np.abs(lam))
    lam, vec = lam[order], vec[:, order]
    if count is not None:
        lam, vec = lam[:count], vec[:, :count]
    return lam, vec


class RotorModel:
    """The rotor with its bearings at a speed: modes, Campbell diagram, stability.

    ``reduction=N`` projects the equations on N undamped modes of the non-rotating
    rotor (shaft and constant bearings), enriched with the static shapes of unit
    forces at the bearings and unit moments at the discs and with the
    gyroscopic response K^-1 G of the N modes: about 30 coordinates instead of
    4 x nodes for the 18-node rig, eigenvalues within ~1e-8 of the full model
    (benchmarks/bench_campbell_ross.py).  None: the full model.
    """

    def __init__(self, rotor: Rotor, timoshenko: bool = True, rotary_inertia: bool = True,
                 reduction: int | None = None):
        self.rotor = rotor
        M, Ks, G = rotor.matrices(timoshenko, rotary_inertia)
        self.basis = None
        if reduction is not None and 4 * reduction < M.shape[0]:
            self.basis = self._basis(M, Ks, G, int(reduction))
            Q = self.basis
            M, Ks, G = Q.T @ M @ Q, Q.T @ Ks @ Q, Q.T @ G @ Q
        self.M, self.Ks, self.G = M, Ks, G
        self.Minv = sla.cho_solve(sla.cho_factor(self.M), np.eye(self.M.shape[0]))

    def _basis(self, M, Ks, G, n_modes: int) -> np.ndarray:
        r = self.rotor
        Kref = Ks.copy()
        for b in r.bearings:
            if not b.frequency_dependent:
                Kc, _ = b.coefficients(0.0, 0.0)
                s = slice(4 * (b.node - 1), 4 * (b.node - 1) + 2)
                Kref[s, s] += (Kc + Kc.T) / 2
        Kref += (TWO_PI * 1.0) ** 2 * M                 # shift: free-free rotors stay invertible
        _, Phi = sla.eigh(Kref, M, subset_by_index=[0, n_modes - 1])
        dofs = [4 * (b.node - 1) + k for b in r.bearings for k in (0, 1)]
        dofs += [4 * (d.node - 1) + k for d in r.discs for k in (2, 3)]
        F = np.zeros((M.shape[0], len(dofs)))
        F[dofs, np.arange(len(dofs))] = 1.0
        static = np.linalg.solve(Kref, np.hstack([F, G @ Phi]))
        Q, _ = np.linalg.qr(np.hstack([Phi, static]))
        return Q

    def system(self, speed_rpm: float, whirl_hz=0.0, approx: bool = False):
        """M, C, K with the bearings' K, D at one whirl frequency (Hz); ``approx``: their
        cheap approximations where they have one."""
        blocks = []
        for b in self.rotor.bearings:
            fn = b.approx if approx and b.approx is not None else b.coefficients
            blocks.append((b.node, *fn(speed_rpm, float(whirl_hz))))
        return self._with_bearings(speed_rpm, blocks)

    def system_at(self, speed_rpm: float, s: complex):
        """M, C, K with each bearing that has an impedance written as K_b = Z(s) - s D_b,
        D_b its damping at the whirl frequency |Im s| / 2 pi (its cheap approximation
        where it has one), so that the bearing term K_b + lambda D_b is Z(s) exactly
        at lambda = s (complex matrices)."""
        f = abs(s.imag) / TWO_PI
        blocks = []
        for b in self.rotor.bearings:
            if b.impedance is not None:
                # D_b only sets the slope of the bearing term near s (the fixed point's
                # rate); K_b + s D_b = Z(s) whatever it is: the cheap approximation serves
                _, Dc = (b.approx or b.coefficients)(speed_rpm, f)
                blocks.append((b.node, b.impedance(speed_rpm, s) - s * Dc, Dc))
            else:
                blocks.append((b.node, *b.coefficients(speed_rpm, f)))
        return self._with_bearings(speed_rpm, blocks)

    def _with_bearings(self, speed_rpm: float, blocks):
        """M, C + Omega G, K + K_b with each bearing's 2x2 (node, K, D) block added at its
        node's x, y (projected on the basis block by block when reduced)."""
        r = self.M.shape[0]
        Kb = np.zeros((r, r), np.result_type(*(K for _, K, _ in blocks), float))
        Cb = np.zeros((r, r))
        for node, Kc, Dc in blocks:
            i = 4 * (node - 1)
            if self.basis is None:
                Kb[i:i + 2, i:i + 2] += Kc
                Cb[i:i + 2, i:i + 2] += Dc
            else:
                Qb = self.basis[i:i + 2]
                Kb += Qb.T @ Kc @ Qb
                Cb += Qb.T @ Dc @ Qb
        return self.M, Cb + speed_rpm * TWO_PI / 60 * self.G, self.Ks + Kb

    def _complex_stage(self, speed_rpm, target, tol_hz, max_iter, left: bool = False):
        """The eigenvalue lambda of M l^2 + C l + K + Z(l) = 0 nearest ``target``: fixed
        point on s with the bearings' impedance at complex s (:meth:`system_at`);
        returns (lambda, shape, iterations, left eigenvector or None)."""
        s = complex(target)
        prev = None
        for it in range(1, max_iter + 1):  # noqa: B007 - the loop counts iterations
            A = state_matrix(*self.system_at(speed_rpm, s), self.Minv)
            lam = sla.eigvals(A, check_finite=False)
            k = int(np.argmin(np.abs(lam - s)))
            g = lam[k] - s                                # the fixed point is g(s) = 0
            if abs(g) < TWO_PI * tol_hz:
                break                                     # lambda and shape of the matrix at s
            # secant on g once two residuals are known (as the real-frequency stage does)
            step = g if prev is None or g == prev[1] else -g * (s - prev[0]) / (g - prev[1])
            if prev is not None and abs(step) > 2 * abs(g) + TWO_PI:
                step = g                                  # a wild secant step: plain fixed point
            prev = (s, g)
            s = s + step
        v, w = eigenvectors(A, lam[k], left)
        return lam[k], v[:self.M.shape[0]], it, w

    def full_shape(self, shape: np.ndarray) -> np.ndarray:
        return shape if self.basis is None else self.basis @ shape

    @property
    def frequency_dependent(self) -> bool:
        return any(b.frequency_dependent for b in self.rotor.bearings)

    def modes(self, speed_rpm: float, count: int | None = 8, tol_hz: float = 1e-6, max_iter: int = 50,
              exact: bool = True, complex_s: bool = True, left: bool = False) -> list[Mode]:
        """Modes at a speed, ascending by natural frequency.

        With frequency-dependent bearings each mode r is a fixed point: solve the
        eigenvalue problem with the coefficients at f_r, take the eigenvalue nearest
        the previous lambda_r, set f_r = |Im lambda_r| / 2 pi, until f_r moves less
        than ``tol_hz``.  The iteration runs first on the bearings' cheap
        approximations (where they have one), then on the exact coefficients, so at
        convergence each mode's damped frequency is the whirl frequency its bearing
        coefficients were evaluated at.  ``Mode.iterations`` counts the exact steps.
        ``exact=False`` stops after the approximations (a scan; not for results).
        The damped frequency so found is exact where Re lambda = 0 only; with
        ``complex_s`` (default) a last stage evaluates the bearings that have an
        impedance at complex s = lambda (:meth:`_complex_stage`), so every eigenvalue
        is exact for any damping.  ``left``: each mode also carries its left
        eigenvector (``Mode.left``; the complex stage only).
        """
        approx = any(b.approx is not None for b in self.rotor.bearings)
        extra = None if count is None else count + 4          # spare starts, should two merge
        lam, vec = _pick(*eigen(*self.system(speed_rpm, 0.0, approx), self.Minv), extra)
        if not self.frequency_dependent:
            out = []
            for j, l in enumerate(lam[:count]):
                shape = self.full_shape(vec[:, j])
                out.append(Mode(l, shape, whirl_direction(shape)))
            return out
        at_s = exact and complex_s and any(b.impedance is not None for b in self.rotor.bearings)
        if left and not at_s:
            raise ModelError('left eigenvectors come from the complex stage: a bearing with an impedance, '
                             'exact and complex_s')
        # approximations first; then the exact real-frequency fixed point, or, with the
        # impedance at complex s, straight to that (the real-frequency one adds nothing)
        stages = ((True,) if at_s or not exact else (True, False)) if approx else (False,)
        starts: list = []
        for j in range(lam.size):
            target, shape, it, tol = lam[j], vec[:, j], 0, tol_hz
            for stage in stages:
                # the approximations are good to about 1e-5 of Z: no need to converge them further
                tol = max(tol_hz, APPROX_TOL_HZ) if stage else tol_hz
                target, shape, it = self._fixed_point(speed_rpm, target, shape, stage, tol, max_iter)
            # two starts on one mode: the last stage puts them within its tolerance
            same = TWO_PI * 10 * tol
            if not any(abs(t - target) < max(same, 1e-7 * abs(target)) for t, _, _ in starts):
                starts.append((target, shape, it))
        starts.sort(key=lambda t: abs(t[0]))
        out: list[Mode] = []
        for target, shape, it in starts:
            # the last stage, the costly one, for the lowest ``count`` modes only (and any
            # start the approximations put within 1e-3 of the highest kept: a near tie)
            if count is not None and len(out) >= count and abs(target) > (1 + 1e-3) * abs(out[count - 1].eigenvalue):
                break
            w = None
            if at_s:
                target, shape, it_c, w = self._complex_stage(speed_rpm, target, tol_hz, max_iter, left)
                it += it_c
            if any(abs(m.eigenvalue - target) < 1e-7 * abs(target) for m in out):
                continue                                      # converged onto a mode already found
            shape = self.full_shape(shape)
            out.append(Mode(target, shape, whirl_direction(shape), it, w))
            out.sort(key=lambda m: abs(m.eigenvalue))
        return out[:count]

    def _fixed_point(self, speed_rpm, target, shape, approx, tol_hz, max_iter):
        """Solve g(f) = |Im lambda(f)| / 2 pi - f = 0 for one mode: fixed-point steps,
        accelerated by the secant method once two residuals are known.  Each step
        takes the eigenvalue nearest the mode's previous one (eigenvalues only; the
        shape is computed once at the end)."""
        f = abs(target.imag) / TWO_PI
        prev = None
        for it in range(1, max_iter + 1):  # noqa: B007 - the loop counts iterations
            lam = sla.eigvals(state_matrix(*self.system(speed_rpm, f, approx), self.Minv), check_finite=False,
                              overwrite_a=True)
            target = lam[int(np.argmin(np.abs(lam - target)))]
            g = abs(target.imag) / TWO_PI - f
            if abs(g) < tol_hz:
                break
            if prev is not None and g != prev[1]:
                f_new = f - g * (f - prev[0]) / (g - prev[1])
                if not (0.0 <= f_new <= 2 * (f + abs(g)) + 1.0):
                    f_new = f + g
            else:
                f_new = f + g
            prev = (f, g)
            f = f_new
        if approx:
            return target, shape, it
        A = state_matrix(*self.system(speed_rpm, f, approx), self.Minv)
        lam = sla.eigvals(A, check_finite=False)
        k = int(np.argmin(np.abs(lam - target)))
        return lam[k], eigenvectors(A, lam[k])[0][:self.M.shape[0]], it

    def unbalance_response(self, speed_rpm: float, node: int, unbalance_kgm: float, phase_rad: float = 0.0
                           ) -> np.ndarray:
        """Steady synchronous response to a rotating unbalance ``U = m e`` (kg m) at
        ``node``: the force ``U Omega^2 (cos(Omega t + phase), sin(Omega t + phase))``
        (forward, with the spin), the bearings at whirl frequency = spin frequency.
        Returns the complex amplitudes X of every DOF of the full rotor
        (``q(t) = Re(X e^{i Omega t})``; m, rad).  Solves
        ``(K - Omega^2 M + i Omega (C + Omega G)) X = F``."""
        omega = speed_rpm * TWO_PI / 60
        M, C, K = self.system(speed_rpm, omega / TWO_PI)
        F = np.zeros(self.rotor.n_dof, complex)
        i = 4 * (node - 1)
        F[i] = unbalance_kgm * omega ** 2 * np.exp(1j * phase_rad)
        F[i + 1] = -1j * F[i]
        Z = K - omega ** 2 * M + 1j * omega * C
        if self.basis is None:
            return np.linalg.solve(Z, F)
        return self.basis @ np.linalg.solve(Z, self.basis.T @ F)

    def campbell(self, speeds_rpm, count: int = 8, progress=None, failures: list | None = None) -> list[list[Mode]]:
        """The modes at each speed.  ``failures``: a list that collects, instead of the
        run ending, each speed the bearings cannot be computed at (a film that cannot
        carry the rotor there) as ``{speed_rpm, reason}``, its modes an empty list."""
        res = []
        for i, s in enumerate(speeds_rpm):
            try:
                res.append(self.modes(float(s), count))
            except (BearingError, ModelError) as exc:
                if failures is None:
                    raise
                failures.append({'speed_rpm': float(s), 'reason': str(exc)})
                res.append([])
            if progress:
                progress(i + 1, len(speeds_rpm))
        return res
