"""Ground-truth signals for the identification tests: a linear gyroscopic 2-DOF rotor
M q'' + (C + Omega G) q' + K q = w, excited by white noise (and impacts), sampled
exactly (zero-order-hold discretisation: the discrete poles are exp(lambda T)),
plus synchronous harmonics and sensor noise.  The true modes are the eigenvalues of
the continuous system; with G = g [[0, 1], [-1, 0]], g > 0 (the spin's gyroscopic
stiffening), the higher of the two modes whirls forward."""
import numpy as np
from scipy.signal import cont2discrete, lfilter


def system(f_backward, f_forward, zeta):
    w0 = 2 * np.pi * np.sqrt(f_backward * f_forward)
    g = 2 * np.pi * (f_forward - f_backward)
    K, C = np.eye(2) * w0 ** 2, np.eye(2) * 2 * zeta * w0
    G = g * np.array([[0.0, 1.0], [-1.0, 0.0]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-K, -(C + G)]])
    B = np.vstack([np.zeros((2, 2)), np.eye(2)])
    return A, B


def true_modes(A):
    """(natural frequency Hz, damping factor, whirl), the higher frequency forward."""
    lam = np.linalg.eigvals(A)
    lam = sorted(lam[lam.imag > 0], key=abs)
    return [(abs(l) / (2 * np.pi), -l.real / abs(l), w) for l, w in zip(lam, ('backward', 'forward'))]


def record(A, B, fs, seconds, seed, harmonic_rpm=None, harmonic_ratio=3.0, noise_ratio=0.1, impacts=(),  # noqa: PLR0913 - a test case's parameters, each named
           impact_velocity=0.0, ambient=1.0):
    """x, y (m) and the true modes.  Harmonic amplitudes: ratio x the modal response rms at
    1x and a third of that at 2x; noise: noise_ratio x that rms."""
    rng = np.random.default_rng(seed)
    n = int(seconds * fs)
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(4), np.zeros((4, 2))), 1 / fs)
    mu, V = np.linalg.eig(Ad)
    Vi = np.linalg.inv(V)
    u = Vi @ Bd @ (ambient * rng.standard_normal((n, 2))).T
    for _k, t in enumerate(impacts):
        ang = rng.uniform(0, 2 * np.pi)
        u[:, int(t * fs)] += Vi @ np.array([0, 0, np.cos(ang), np.sin(ang)]) * impact_velocity
    q = np.empty((4, n), complex)
    for r in range(4):
        q[r] = lfilter([1.0], [1.0, -mu[r]], np.r_[0, u[r, :-1]])
    s = (V @ q).real
    x, y = s[0] * 1e-6, s[1] * 1e-6
    amp = np.std(x) if ambient > 0 else 1e-7
    t = np.arange(n) / fs
    if harmonic_rpm:
        w = 2 * np.pi * harmonic_rpm / 60
        a1, a2 = harmonic_ratio * amp, harmonic_ratio * amp / 3
        x = x + a1 * np.cos(w * t + 0.3) + a2 * np.cos(2 * w * t + 1.0)
        y = y + a1 * np.sin(w * t + 0.3) + a2 * np.sin(2 * w * t + 1.0)
    x = x + noise_ratio * amp * rng.standard_normal(n)
    y = y + noise_ratio * amp * rng.standard_normal(n)
    return x, y, true_modes(A)
