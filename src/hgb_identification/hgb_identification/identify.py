"""Identification of the rotor's modes from a probe record (ROS-free): the one entry
point the CLI and the node share.

Steps: detrend; synchronous harmonics (1x, 2x) removed by order tracking when the
shaft phase is known (encoder angle, or a given speed), else found in the data
as narrow spectral lines in a 1 : 2 ratio; anti-alias filter and decimation to
the band; then SSI-cov, or matrix-pencil fits of free decays (impacts), or
``auto``: SSI-cov, with the decays fitted beside it as a cross-check where at least
two impacts are found.  SSI-cov needs a white input, not an ambient one: impacts at
distinct times are uncorrelated at its lags (milliseconds), so a record with
impacts and the ambient force is one for it, and its estimate does not take the
ambient response that goes on during a decay for a slower decay (on the twin at
e@4000, eight seeds: damping within 10 % against the decays' 21-39 %).  Poles at
k x running speed with near-zero damping are excluded: they are what is left of
the harmonics, not modes.

Every window is tested for stationarity (:mod:`.stationarity`: the speed's span,
the amplitude's trend), each failure a warning naming it.  One whose amplitude
grows or is unsteady, or whose SSI finds a growing mode, reports only its growing
modes (negative damping) and its damped poles as ``refused``: never a damped mode
from a growing response.  A speed ramp alone is reported with its warning (the
modes averaged over the ramp's speeds: a guard on a run-up needs them as the
damping falls).  (With impacts the amplitude varies by design: only the speed's
test.)
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from hgb_core.errors import IdentificationError  # noqa: F401  (the layer's error: input that cannot be identified)
from hgb_core.modal import TWO_PI
from hgb_identification import decay as dk

from . import stationarity
from .preprocess import (
    decimate,
    decimation_factor,
    detrend,
    estimate_line,
    remove_harmonics,
    running_speed_hz,
    shaft_phase,
)
from .ssi import IdentifiedMode, SSIResult, averaged_spectrum, clusters, dominant_lines, ssi_cov

METHODS = ('auto', 'ssi', 'decay')


@dataclass
class Result:
    modes: list[IdentifiedMode]
    method: str
    excluded_harmonics_hz: list[float]
    running_speed_hz: float | None
    fs_used: float
    seconds: float = 0.0
    ssi: SSIResult | None = None
    impacts: list[int] = field(default_factory=list)
    decays: list[list] = field(default_factory=list)
    log_decrement: list[float] = field(default_factory=list)
    z: np.ndarray | None = None
    stationarity: stationarity.Stationarity | None = None
    warnings: list[str] = field(default_factory=list)
    refused: list[IdentifiedMode] = field(default_factory=list)     # damped modes of a non-stationary window
    decay_modes: list[IdentifiedMode] = field(default_factory=list)  # auto: the decays' cross-check

    def to_dict(self) -> dict:
        return {'modes': [m.to_dict() for m in self.modes], 'method': self.method, 'warnings': self.warnings,
                'refused_modes': [m.to_dict() for m in self.refused],
                'decay_modes': [m.to_dict() for m in self.decay_modes],
                'stationarity': None if self.stationarity is None else self.stationarity.to_dict(),
                'excluded_harmonics_hz': self.excluded_harmonics_hz, 'running_speed_hz': self.running_speed_hz,
                'sample_rate_used_hz': self.fs_used, 'impacts': len(self.impacts),
                'log_decrement_damping': self.log_decrement, 'seconds': self.seconds}


def identify(x, y, fs: float, speed_rpm: float | None = None, angle=None, method: str = 'auto',  # noqa: C901, PLR0913 - the entry point of a run: its options and its cases
             band: tuple[float, float] = (20.0, 400.0), harmonics=(1, 2), max_order: int = 30,
             block_rows: int | None = None) -> Result:
    t0 = time.perf_counter()
    x, y = np.asarray(x, float), np.asarray(y, float)
    if method not in METHODS:
        raise IdentificationError(f'unknown method {method!r} (known: {", ".join(METHODS)})')
    if x.shape != y.shape or x.ndim != 1:
        raise IdentificationError('x and y must be 1-D and of equal length')
    for name, v in (('x', x), ('y', y)):
        bad = np.nonzero(~np.isfinite(v))[0]
        if bad.size:
            raise IdentificationError(f'{name} holds NaN or infinite samples (first at sample {bad[0]})')
    lo, hi = band
    if not (0 < lo < hi < fs / 2):
        raise IdentificationError(f'band {lo:g}:{hi:g} Hz must lie inside 0..{fs / 2:g} Hz (half the sample rate)')
    need = int(np.ceil(50 * fs / lo))
    if x.size < need:
        raise IdentificationError(f'record too short for the band: {x.size / fs:.2f} s, need >= '
                                  f'{need / fs:.2f} s (50 periods of {lo:g} Hz)')
    X = np.column_stack([detrend(x), detrend(y)])
    q = decimation_factor(fs, hi)
    has_angle = angle is not None and bool(np.all(np.isfinite(angle)))
    no_rotor = speed_rpm == 0 and not has_angle
    phase = None if no_rotor else shaft_phase(X.shape[0], fs, speed_rpm, angle, fit_step=q)
    f_run = None
    excluded = []
    notes = []
    measured_phase = phase if has_angle else None                # the speed's stationarity test
    if no_rotor:
        pass                                    # speed 0, no angle: no rotor, no harmonics to remove
    elif phase is None:
        f_run, phase, pair = _speed_from_lines(X, fs, band)
        if f_run is not None:
            notes.append(f'running speed {f_run * 60:.1f} rpm found in the data ' +
                         ('(two spectral lines at a 2:1 ratio)' if pair else '(the strongest spectral line)') +
                         ', with no encoder angle and no speed given: its lines were removed; a record with no '
                         'rotor turning needs --no-rotor (--speed 0)')
    else:
        f_run = running_speed_hz(phase[::q], fs / q)
    if phase is not None:
        # the fit notches out a band ~1/block wide around each harmonic: long blocks keep
        # the modes' own response there; with the encoder, 10 s blocks follow amplitude drift
        block = int(10.0 * fs) if angle is not None else None
        X = remove_harmonics(X, phase, harmonics, block=block)
        excluded = [k * f_run for k in harmonics if k * f_run < fs / 2]
    Xd, fsd, _ = decimate(X, fs, hi)
    z = Xd[:, 0] + 1j * Xd[:, 1]

    def veto(f, zeta):
        return any(abs(f - h) < max(0.005 * h, 0.5) and zeta < 0.01 for h in excluded)

    impacts = dk.detect_impacts(z, fsd) if method in ('auto', 'decay') else []
    use = 'ssi' if method == 'auto' else method
    res = Result([], use, excluded, f_run, fsd, z=z, impacts=impacts)
    if use == 'decay' and not impacts:
        raise IdentificationError('no impacts found in the record (method decay)')
    if len(impacts) >= 2 or use == 'decay':
        decay_modes, res.decays, res.log_decrement = _decays(z, fsd, impacts, band, veto)
        if use == 'decay':
            res.modes = decay_modes
        else:
            res.decay_modes = decay_modes
    if use == 'ssi':
        res.ssi = ssi_cov(Xd, fsd, block_rows=block_rows, max_order=max_order, band=band, excluded=veto)
        res.modes = res.ssi.modes
    # the amplitude's test at the scatter of the slowest damped mode found
    damped = [m for m in res.modes if m.damping_factor > 0]
    tau = max((_correlation_time(m) for m in damped), default=0.0)
    res.stationarity = st = stationarity.check(Xd, fsd, None if measured_phase is None else
                                               measured_phase[::q][:Xd.shape[0]], tau_s=tau)
    # impacts make the level vary by design: then only the speed's test applies
    res.warnings = [w for w in st.warnings if not impacts or w.startswith('speed')]
    if not impacts and not any(m.damping_factor < 0 for m in res.modes):
        # the least damped pole is a limit cycle's line, if any; with none (SSI keeps no pole of a
        # pure sinusoid) the steadiest line is named alone, its window in four parts
        line = min(damped, key=lambda m: m.damping_factor, default=None)
        span = z.size / fsd / (4 * stationarity.LIMIT_CYCLE_SPAN)
        cycle = stationarity.limit_cycle(z, fsd, band, span if line is None else _correlation_time(line))
        if cycle:
            res.warnings.append(cycle)
    if not res.modes:
        notes += _outside(X, fs, band)
    for m in res.modes:
        if m.damping_factor < 0:
            res.warnings.append(f'growing response: the mode at {m.frequency_hz:.2f} Hz has damping '
                                f'{m.damping_factor:.4f} (it grows at {-m.damping_factor * TWO_PI * m.frequency_hz:.2f} 1/s)')
    if any(not w.startswith('speed') for w in res.warnings):
        # a growing or unsteady response: no damped mode is reported from it.  (A speed ramp alone
        # is reported, with its warning: its modes are averages over the ramp's speeds, and a
        # guard watching a run-up needs them as the damping falls.)
        res.refused = [m for m in res.modes if m.damping_factor >= 0]
        res.modes = [m for m in res.modes if m.damping_factor < 0]
    res.warnings += notes
    res.seconds = time.perf_counter() - t0
    return res


def _correlation_time(m) -> float:
    """A damped mode's correlation time 1 / (zeta omega) (s)."""
    return 1 / (m.damping_factor * TWO_PI * m.frequency_hz)


def _outside(X: np.ndarray, fs: float, band, n: int = 3) -> list[str]:
    """Where no mode was found in the band: the ``n`` strongest peaks of the record's
    spectrum (X: harmonic-free, at fs) outside it, named in a warning (empty where
    there are none)."""
    from scipy.signal import find_peaks
    f, P = averaged_spectrum(X, fs)
    peaks, _ = find_peaks(P, prominence=0.1 * P.max())
    out = [k for k in peaks if f[k] > 0 and not band[0] <= f[k] <= band[1]]
    out = sorted(out, key=lambda k: -P[k])[:n]
    if not out:
        return []
    return [f'no mode found in {band[0]:g}-{band[1]:g} Hz; the record\'s strongest peaks outside it lie at '
            + ', '.join(f'{f[k]:.2f}' for k in sorted(out)) + ' Hz (widen --band to identify them)']


def _speed_from_lines(X, fs, band):
    """Running speed from the data: the strongest narrow line whose double is also a
    line (or the strongest line), refined to sub-bin precision; None if no line.  And
    whether it came from such a 2:1 pair."""
    lines = dominant_lines(X, fs, n_lines=6)
    if not lines:
        return None, None, False
    f1, pair = lines[0], False
    for f in lines:
        if any(abs(g - 2 * f) < 0.01 * f for g in lines) and f < band[1] * 2:
            f1, pair = f, True
            break
    z = X[:, 0] + 1j * X[:, 1]
    f1, _ = estimate_line(z if np.abs(z).any() else X[:, 0], fs, f1, 2 * fs / len(z))
    t = np.arange(X.shape[0]) / fs
    return f1, 2 * np.pi * f1 * t, pair


def decay_modes(poles, n_impacts: int, rel: float = 0.02, k_sigma: float = 2.5) -> list[dict]:
    """The decays' poles (forward and backward parts, see :mod:`.decay`) grouped into
    physical modes: each whirl's parts clustered by frequency (single linkage within
    ``rel``), a cluster found in at least half the impacts (and two) kept; then a
    forward and a backward cluster are one elliptical mode's two parts where their
    median frequency and damping agree within ``k_sigma`` of their combined standard
    errors over the impacts (plus 0.5 % and 10 %): two modes of opposite whirl stay
    two where their eigenvalues differ beyond their scatter.  Per mode: its parts'
    poles (``forward``, ``backward``: lists, one possibly empty)."""
    def stats(g):
        f = np.array([p.frequency_hz for p in g])
        z = np.array([p.damping_factor for p in g])
        n = len(g)
        def se(v):
            return float(v.std(ddof=1) / np.sqrt(n)) if n > 1 else float('inf')
        return float(np.median(f)), se(f), float(np.median(z)), se(z)
    kept = [g for g in clusters(poles, rel, lambda p: p.whirl) if len(g) >= max(2, n_impacts // 2)]
    fwd = [g for g in kept if g[0].whirl == 'forward']
    bwd = [g for g in kept if g[0].whirl == 'backward']
    out = []
    for g in sorted(fwd, key=len, reverse=True):
        f, sf, z, sz = stats(g)
        best = None
        for k, h in enumerate(bwd):
            f2, sf2, z2, sz2 = stats(h)
            if (abs(f - f2) < k_sigma * np.hypot(sf, sf2) + 0.005 * f
                    and abs(z - z2) < k_sigma * np.hypot(sz, sz2) + 0.1 * z
                    and (best is None or abs(f - f2) < best[1])):
                best = (k, abs(f - f2))
        out.append({'forward': g, 'backward': bwd.pop(best[0]) if best else []})
    out += [{'forward': [], 'backward': h} for h in bwd]
    return out


def _wmedian(v: np.ndarray, w: np.ndarray) -> float:
    """The weighted median of v (weights w >= 0)."""
    order = np.argsort(v)
    c = np.cumsum(w[order])
    return float(v[order][np.searchsorted(c, 0.5 * c[-1])])


def _decays(z, fs, impacts, band, veto):
    per = []
    for k, s in enumerate(impacts):
        poles = [p for p in dk.fit_decay(z, fs, s, band=band) if not veto(p.frequency_hz, p.damping_factor)]
        for p in poles:
            p.impact = k
        per.append(poles)
    modes = []
    for parts in decay_modes([p for ps in per for p in ps], len(impacts)):
        g = parts['forward'] + parts['backward']
        # one eigenvalue: the parts' estimates weighted by their power (the stronger part is the better fit)
        w = np.array([p.amplitude ** 2 for p in g])
        f = np.array([p.frequency_hz for p in g])
        zt = np.array([p.damping_factor for p in g])
        fd = np.array([p.damped_frequency_hz for p in g])
        n = max(len(parts['forward']), len(parts['backward']))
        fwd_power = sum(p.amplitude ** 2 for p in parts['forward'])
        sense = float((2 * fwd_power - w.sum()) / w.sum())
        # its shape (u, v): the two parts of one decay (their relative phase is the mode's), the strongest
        best = max({p.impact for p in g}, key=lambda k: sum(p.amplitude for p in g if p.impact == k))
        shape = sum(p.shape for p in g if p.impact == best)
        modes.append(IdentifiedMode(_wmedian(f, w), _wmedian(fd, w), _wmedian(zt, w),
                                    'forward' if sense >= 0 else 'backward',
                                    float(f.std(ddof=1) / np.sqrt(n)) if len(g) > 1 else float('nan'),
                                    float(zt.std(ddof=1) / np.sqrt(n)) if len(g) > 1 else float('nan'),
                                    shape / np.linalg.norm(shape), 0, n, sense))
    modes.sort(key=lambda m: m.frequency_hz)
    logdec = []
    if modes:
        dom = max(modes, key=lambda m: m.support)
        logdec = [dk.log_decrement_damping(z, fs, s, dom.damped_frequency_hz) for s in impacts
                  if s + 7 * int(fs / dom.damped_frequency_hz) < z.size]
    return modes, per, logdec
