"""Covariance-driven stochastic subspace identification (SSI-cov) of the probe
signals, with a stabilisation diagram, automatic selection of physical poles and
block-jackknife uncertainties (ROS-free).

For outputs y_t = [x_t, y_t] of a linear system driven by white noise, the
output covariances R_k = E[y_{t+k} y_t^T] factor as R_k = C A^{k-1} G.  The block
Toeplitz matrix of R_1 .. R_{2i-1} has rank n (the model order); its SVD gives
the observability matrix O = U_n S_n^{1/2}, from which A (shift invariance) and C
(first block row).  The discrete poles mu = eig(A) map to lambda = fs ln(mu);
natural frequency |lambda| / 2 pi, damping factor -Re(lambda) / |lambda|, mode
shape phi = C psi (complex x, y amplitudes) and whirl from phi (forward: the
x + i y response turns from +x towards +y).

Physical poles are those stable across model orders (frequency within 1%,
damping within 10% + 0.005, MAC above 0.95 against a pole of the next lower order) with
|damping| inside [zeta_min, zeta_max] (a negative damping is a growing mode, reported
as such); stable poles are clustered by frequency and a cluster that holds at least
``min_fraction`` of the orders is a mode.  Its
estimate is the median over the cluster's poles (all its model orders) of the
frequency, damped frequency, damping factor and whirl sense; its uncertainty is the block
jackknife: the record is cut into ``n_blocks`` blocks, and the identification at
that order is repeated with each block's covariance left out.  A cluster that
carries less than ``min_contribution`` of the output covariance is noise fitted at
a few orders, unless the record's blocks agree on it: pole r's share of R_1 = C G is
``|| (C psi_r) (psi^-1 G)_r ||_F / || R_1 ||_F`` (G the last block column of the
controllability matrix S^1/2 V^T).  On the simulated rig real modes carry 0.37-0.6
of it, the noise clusters that pass the stability checks 0.003-0.015.  But the share
is relative to the strongest mode, not to the noise: on displacement probes the first
mode dominates, and a second mode 30 dB under it and 15 dB over the noise carries
1e-4-1e-3 (ROSS-made records, ``benchmarks/bench_identification_ross.py``).  So a
cluster under ``min_contribution`` (down to ``min_share``) is kept where the
jackknife's deviations of its frequency and damping are under ``max_jackknife`` x its
half-power half-bandwidth (zeta f) and x its damping: a mode the data determine
better than its own bandwidth (the ROSS records' weak modes: at most 0.3; the
simulated rig's noise clusters: 1.1 and more).  A growing mode (negative damping)
must carry ``min_contribution``: it dominates the record it grows in, and the SSI's
noise poles past a few orders are as often growing as damped.  A nearly
planar mode's poles fall on either side of the whirl split from order to order:
:func:`merge_planar` joins its two clusters, and its whirl is the sign of the
median whirl sense (hgb_core.modal.whirl_sense) of its poles.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hgb_core.modal import EigenvalueMode, whirl, whirl_sense


@dataclass
class Pole(EigenvalueMode):
    order: int
    eigenvalue: complex          # continuous time, 1/s (Im > 0)
    shape: np.ndarray            # complex amplitudes at the outputs (x, y)
    stable: bool = False
    contribution: float = float('nan')   # share of the lag-1 output covariance (see the module's text)


@dataclass
class IdentifiedMode:
    frequency_hz: float
    damped_frequency_hz: float
    damping_factor: float
    whirl: str
    frequency_std_hz: float
    damping_std: float
    shape: np.ndarray = field(repr=False, default=None)
    order: int = 0
    support: int = 0             # model orders at which the pole was stable
    whirl_sense: float = float('nan')   # median (fwd - bwd) / (fwd + bwd) of its poles (SSI)

    def to_dict(self) -> dict:
        return {'frequency_hz': self.frequency_hz, 'damped_frequency_hz': self.damped_frequency_hz,
                'damping_factor': self.damping_factor, 'whirl': self.whirl, 'whirl_sense': self.whirl_sense,
                'frequency_std_hz': self.frequency_std_hz, 'damping_std': self.damping_std}


def whirl_of(shape: np.ndarray) -> str:
    """Whirl of a pole with Im(lambda) > 0 from its shape (phi_x, phi_y): hgb_core.modal.whirl."""
    return whirl(shape[0], shape[1])


def mac(a: np.ndarray, b: np.ndarray) -> float:
    return float(abs(np.vdot(a, b)) ** 2 / (np.vdot(a, a).real * np.vdot(b, b).real))


def covariances(y: np.ndarray, lags: int, n_blocks: int = 1) -> np.ndarray:
    """Output covariances R_k, k = 0..lags, per block: array (n_blocks, lags + 1, l, l).

    Computed by FFT (unbiased within each block): y is (N, l).
    """
    N, l = y.shape
    size = N // n_blocks
    nfft = 1 << int(np.ceil(np.log2(2 * size)))
    F = np.fft.rfft(y[:n_blocks * size].reshape(n_blocks, size, l), nfft, axis=1)     # all blocks at once
    r = np.fft.irfft(F[:, :, :, None] * np.conj(F[:, :, None, :]), nfft, axis=1)[:, :lags + 1]
    return r / (size - np.arange(lags + 1))[None, :, None, None]


def toeplitz(R: np.ndarray, i: int) -> np.ndarray:
    """Block Toeplitz matrix T with block (r, c) = R_{i + r - c}, r, c = 0..i-1 (lags 1..2i-1)."""
    l = R.shape[1]
    lag = i + np.arange(i)[:, None] - np.arange(i)[None, :]          # (r, c) -> i + r - c
    return R[lag].transpose(0, 2, 1, 3).reshape(l * i, l * i)


def poles_at_order(U, S, n: int, l: int, fs: float, Vt=None) -> list[Pole]:
    """Poles of the order-n model; with ``Vt`` (the SVD's right factor) each pole's
    contribution to R_1 as well."""
    O = U[:, :n] * np.sqrt(S[:n])
    A = np.linalg.lstsq(O[:-l], O[l:], rcond=None)[0]
    Cm = O[:l]
    mu, psi = np.linalg.eig(A)
    gamma = None
    if Vt is not None:
        G = (np.sqrt(S[:n])[:, None] * Vt[:n])[:, -l:]
        try:
            gamma = np.linalg.solve(psi, G)
        except np.linalg.LinAlgError:           # defective A: no modal split, no contributions
            gamma = None
        R1 = np.linalg.norm(Cm @ G)
    out = []
    for k in range(mu.size):
        if mu[k].imag <= 0 or abs(mu[k]) == 0:
            continue
        lam = np.log(mu[k]) * fs
        p = Pole(n, complex(lam), Cm @ psi[:, k])
        if gamma is not None and R1 > 0:
            p.contribution = float(np.linalg.norm(np.outer(p.shape, gamma[k])) / R1)
        out.append(p)
    return out


@dataclass
class SSIResult:
    modes: list[IdentifiedMode]
    poles: list[Pole]            # the stabilisation diagram
    orders: list[int]
    fs: float


def ssi_cov(y: np.ndarray, fs: float, block_rows: int | None = None, max_order: int = 30,  # noqa: C901, PLR0913 - the entry point of a run: its options and its cases
            band: tuple[float, float] | None = None, zeta_bounds=(0.001, 0.4), min_fraction: float = 0.4,
            n_blocks: int = 10, excluded=None, min_contribution: float = 0.02, min_share: float = 1e-4,
            max_jackknife: float = 0.8) -> SSIResult:
    """Identify modes from outputs y (N x l, zero-mean) sampled at fs.

    ``block_rows`` (i) sets the lags used (2i - 1); default: a quarter period of
    the lowest band frequency, at least max_order / l + 2 (few lags keep the
    variance of the damping estimates low: late lags are mostly noise).  ``excluded(f_hz, zeta)``
    may veto poles (synchronous harmonics).
    """
    y = np.asarray(y, float)
    N, l = y.shape
    lo = band[0] if band else fs / 200
    i = block_rows or int(max(max_order // l + 2, np.ceil(fs / (4 * max(lo, 1e-9)))))
    i = min(i, N // (4 * n_blocks))
    if i * l < max_order + l:
        max_order = i * l - l
    Rb = covariances(y, 2 * i, n_blocks)
    R = Rb.mean(axis=0)
    U, S, Vt = np.linalg.svd(toeplitz(R, i))
    orders = list(range(2, max_order + 1, 2))
    diagram: list[Pole] = []
    prev: list[Pole] = []
    for n in orders:
        cur = poles_at_order(U, S, n, l, fs, Vt)
        for p in cur:
            ok = zeta_bounds[0] <= abs(p.damping_factor) <= zeta_bounds[1]      # growing poles too
            if band:
                ok &= band[0] <= p.frequency_hz <= band[1]
            if not ok:
                continue
            for q in prev:
                if (abs(q.frequency_hz - p.frequency_hz) < 0.01 * p.frequency_hz
                        and abs(q.damping_factor - p.damping_factor) < 0.1 * abs(p.damping_factor) + 0.005
                        and mac(q.shape, p.shape) > 0.95):
                    p.stable = True
                    break
        diagram += cur
        prev = cur
    stable = [p for p in diagram if p.stable and (excluded is None or not excluded(p.frequency_hz, p.damping_factor))]
    replicates = None

    def mode_of(cluster):
        nonlocal replicates
        support = len({p.order for p in cluster})
        cluster.sort(key=lambda p: p.order)
        rep = cluster[len(cluster) // 2]
        # the estimate: medians over the cluster's model orders (robust to the order chosen)
        f_med = float(np.median([p.frequency_hz for p in cluster]))
        fd_med = float(np.median([p.damped_frequency_hz for p in cluster]))
        z_med = float(np.median([p.damping_factor for p in cluster]))
        if replicates is None and Rb.shape[0] >= 3:
            replicates = _leave_one_out(Rb, i)
        f_std, z_std = _jackknife(Rb, i, rep, fs, l, replicates)
        sense = float(np.median([whirl_sense(*p.shape) for p in cluster]))
        return IdentifiedMode(f_med, fd_med, z_med, 'forward' if sense >= 0 else 'backward', f_std, z_std,
                              rep.shape, rep.order, support, sense)
    kept = []
    for cluster in merge_planar(clusters(stable)):
        support = len({p.order for p in cluster})
        if support < min_fraction * len(orders):
            continue
        share = float(np.median([p.contribution for p in cluster]))
        if share < min_share:
            continue                                # noise fitted at a few orders
        mode = mode_of(cluster)
        if mode.damping_factor < 0 and share < min_contribution:
            continue                                # a growing mode dominates the record it grows in
        if share < min_contribution and not _determined(mode, max_jackknife):
            continue                                # a weak cluster the blocks do not agree on
        kept.append((cluster, mode))
    # one mode that the frequency gaps cut in two: neighbours of one whirl whose
    # frequencies differ by less than twice their combined jackknife deviation (a
    # heavily damped mode's poles scatter over the model orders by more than 1 %)
    merged = True
    while merged:
        merged = False
        kept.sort(key=lambda cm: cm[1].frequency_hz)
        for k in range(len(kept) - 1):
            (ca, a), (cb, b) = kept[k], kept[k + 1]
            spread = np.hypot(a.frequency_std_hz, b.frequency_std_hz)
            if a.whirl == b.whirl and np.isfinite(spread) and b.frequency_hz - a.frequency_hz < 2 * spread:
                kept[k:k + 2] = [(ca + cb, mode_of(ca + cb))]
                merged = True
                break
    modes = [m for _, m in kept]
    modes.sort(key=lambda m: m.frequency_hz)
    return SSIResult(modes, diagram, orders, fs)


def _determined(mode: IdentifiedMode, max_jackknife: float) -> bool:
    """Whether the record's blocks agree on a mode: its jackknife deviations of frequency
    and damping under ``max_jackknife`` x its half-power half-bandwidth (zeta f) and x its
    damping (a mode known better than its own bandwidth; a noise cluster's pole moves
    by more from block to block)."""
    z = abs(mode.damping_factor)
    return bool(np.isfinite(mode.frequency_std_hz) and np.isfinite(mode.damping_std) and z > 0
                and mode.frequency_std_hz < max_jackknife * z * mode.frequency_hz
                and mode.damping_std < max_jackknife * z)


def clusters(poles, rel: float = 0.01, direction=lambda p: whirl_of(p.shape)) -> list[list]:
    """Group poles whose frequencies lie within ``rel`` of their neighbours:
    single-linkage on the sorted frequencies, separately for each whirl direction
    (``direction(pole)`` gives it)."""
    out = []
    for d in ('forward', 'backward'):
        ps = sorted((p for p in poles if direction(p) == d), key=lambda p: p.frequency_hz)
        group: list = []
        for p in ps:
            if group and p.frequency_hz - group[-1].frequency_hz > rel * p.frequency_hz:
                out.append(group)
                group = []
            group.append(p)
        if group:
            out.append(group)
    return out


def merge_planar(groups: list[list], rel: float = 0.01, max_sense: float = 0.3) -> list[list]:
    """One cluster for a nearly planar mode that the whirl split cut in two: a forward
    and a backward cluster whose median frequencies lie within ``rel`` and whose poles
    are nearly planar (median |whirl_sense| below ``max_sense``) are the same pole, its
    shape's forward and backward parts too close for the noise to tell apart.  Two
    circular modes at one frequency (an isotropic rotor's pair) stay two."""
    def summary(g):
        return (float(np.median([p.frequency_hz for p in g])),
                float(np.median([abs(whirl_sense(*p.shape)) for p in g])), whirl_of(g[0].shape))
    out = [list(g) for g in groups]
    merged = True
    while merged:
        merged = False
        info = [summary(g) for g in out]
        for a in range(len(out)):
            for b in range(a + 1, len(out)):
                (fa, sa, wa), (fb, sb, wb) = info[a], info[b]
                if wa != wb and abs(fa - fb) < rel * max(fa, fb) and sa < max_sense and sb < max_sense:
                    out[a] += out.pop(b)
                    merged = True
                    break
            if merged:
                break
    return out


def _leave_one_out(Rb: np.ndarray, i: int) -> list:
    """The SVD of the block Toeplitz matrix of the covariances without each block in
    turn (the jackknife's replicates; computed once for all the modes)."""
    nb = Rb.shape[0]
    total = Rb.sum(axis=0)
    return [np.linalg.svd(toeplitz((total - Rb[b]) / (nb - 1), i))[:2] for b in range(nb)]


def _jackknife(Rb: np.ndarray, i: int, rep: Pole, fs: float, l: int, replicates=None) -> tuple[float, float]:
    """Block-jackknife standard deviations of a pole's frequency and damping factor
    (``replicates``: :func:`_leave_one_out`'s, else computed here)."""
    nb = Rb.shape[0]
    if nb < 3:
        return float('nan'), float('nan')
    f, z = [], []
    for U, S in (replicates if replicates is not None else _leave_one_out(Rb, i)):
        cand = poles_at_order(U, S, rep.order, l, fs)
        if not cand:
            continue
        q = min(cand, key=lambda q: abs(q.eigenvalue - rep.eigenvalue))
        f.append(q.frequency_hz)
        z.append(q.damping_factor)
    if len(f) < 3:
        return float('nan'), float('nan')
    f, z = np.array(f), np.array(z)
    k = len(f)
    return float(np.sqrt((k - 1) / k * np.sum((f - f.mean()) ** 2))), \
        float(np.sqrt((k - 1) / k * np.sum((z - z.mean()) ** 2)))


def averaged_spectrum(y: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """Welch's averaged periodogram of a record (N, or N x channels, summed over them):
    Hann segments of about an eighth of it (a power of two, 256 at least), not detrended
    per segment (the records reaching here are detrended already: a third of the cost)."""
    from scipy.signal import welch
    nper = min(len(y), 1 << int(np.log2(max(len(y) // 8, 256))))
    f, P = welch(y, fs, nperseg=nper, axis=0, window='hann', detrend=False)
    return f, (P.sum(axis=1) if P.ndim > 1 else P)


def dominant_lines(y: np.ndarray, fs: float, n_lines: int = 4, min_ratio: float = 30.0) -> list[float]:
    """Frequencies (Hz) of narrow spectral lines: peaks of the averaged periodogram that
    stand ``min_ratio`` above the local median and are no wider than the resolution;
    refined by parabolic interpolation of the log spectrum."""
    from scipy.signal import find_peaks
    f, P = averaged_spectrum(y, fs)
    med = _running_median(P, 31)
    peaks, _ = find_peaks(P, height=min_ratio * med)
    lines = []
    for k in peaks:
        if k <= 0 or k >= len(P) - 1:
            continue
        # a line is at most about 3 bins wide at half height (Hann window)
        half = P[k] / 2
        width = np.sum(P[max(k - 6, 0):k + 7] > half)
        if width > 4:
            continue
        a, b, c = np.log(P[k - 1]), np.log(P[k]), np.log(P[k + 1])
        delta = 0.5 * (a - c) / (a - 2 * b + c)
        lines.append((P[k], f[k] + delta * (f[1] - f[0])))
    lines.sort(reverse=True)
    return [fr for _, fr in lines[:n_lines]]


def _running_median(x, w):
    from scipy.ndimage import median_filter
    return median_filter(x, size=w, mode='nearest')
