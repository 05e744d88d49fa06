"""Identification of the rotor's modes from a probe record (ROS-free): the one entry
point the CLI and the node share.

Steps: detrend; synchronous harmonics (1x, 2x) removed by order tracking when the
shaft phase is known (encoder angle, or a given speed), else found in the data
as narrow spectral lines in a 1 : 2 ratio; anti-alias filter and decimation to
the band; then SSI-cov (ambient excitation) or matrix-pencil fits of free decays
(impacts), or ``auto``: decays where at least two impacts are found, SSI
otherwise.  Poles at k x running speed with near-zero damping are excluded:
they are what is left of the harmonics, not modes.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from hgb_identification import decay as dk
from .preprocess import (decimate, decimation_factor, detrend, estimate_line, remove_harmonics, running_speed_hz,
                         shaft_phase)
from hgb_core.errors import IdentificationError  # noqa: F401  (the layer's error: input that cannot be identified)
from .ssi import IdentifiedMode, SSIResult, clusters, dominant_lines, ssi_cov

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

    def to_dict(self) -> dict:
        return {'modes': [m.to_dict() for m in self.modes], 'method': self.method,
                'excluded_harmonics_hz': self.excluded_harmonics_hz, 'running_speed_hz': self.running_speed_hz,
                'sample_rate_used_hz': self.fs_used, 'impacts': len(self.impacts),
                'log_decrement_damping': self.log_decrement, 'seconds': self.seconds}


def identify(x, y, fs: float, speed_rpm: float | None = None, angle=None, method: str = 'auto',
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
    phase = shaft_phase(X.shape[0], fs, speed_rpm, angle, fit_step=q)
    f_run = None
    excluded = []
    if phase is None:
        f_run, phase = _speed_from_lines(X, fs, band)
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
    use = method if method != 'auto' else ('decay' if len(impacts) >= 2 else 'ssi')
    res = Result([], use, excluded, f_run, fsd, z=z, impacts=impacts)
    if use == 'ssi':
        res.ssi = ssi_cov(Xd, fsd, block_rows=block_rows, max_order=max_order, band=band, excluded=veto)
        res.modes = res.ssi.modes
    else:
        if not impacts:
            raise IdentificationError('no impacts found in the record (method decay)')
        res.modes, res.decays, res.log_decrement = _decays(z, fsd, impacts, band, veto)
    res.seconds = time.perf_counter() - t0
    return res


def _speed_from_lines(X, fs, band):
    """Running speed from the data: the strongest narrow line whose double is also a
    line (or the strongest line), refined to sub-bin precision; None if no line."""
    lines = dominant_lines(X, fs, n_lines=6)
    if not lines:
        return None, None
    f1 = lines[0]
    for f in lines:
        if any(abs(g - 2 * f) < 0.01 * f for g in lines) and f < band[1] * 2:
            f1 = f
            break
    z = X[:, 0] + 1j * X[:, 1]
    f1, _ = estimate_line(z if np.abs(z).any() else X[:, 0], fs, f1, 2 * fs / len(z))
    t = np.arange(X.shape[0]) / fs
    return f1, 2 * np.pi * f1 * t


def _decays(z, fs, impacts, band, veto):
    per = []
    for s in impacts:
        poles = [p for p in dk.fit_decay(z, fs, s, band=band) if not veto(p.frequency_hz, p.damping_factor)]
        per.append(poles)
    modes = []
    for g in clusters([p for ps in per for p in ps], 0.02, lambda p: p.whirl):
        if len(g) < max(2, len(impacts) // 2):
            continue
        f = np.array([p.frequency_hz for p in g])
        zt = np.array([p.damping_factor for p in g])
        fd = np.array([abs(p.damped_frequency_hz) for p in g])
        n, whirl = len(g), g[0].whirl
        shape = np.array([1.0, -1j if whirl == 'forward' else 1j])
        modes.append(IdentifiedMode(float(np.median(f)), float(np.median(fd)), float(np.median(zt)), whirl,
                                    float(f.std(ddof=1) / np.sqrt(n)) if n > 1 else float('nan'),
                                    float(zt.std(ddof=1) / np.sqrt(n)) if n > 1 else float('nan'),
                                    shape, 0, n))
    modes.sort(key=lambda m: m.frequency_hz)
    logdec = []
    if modes:
        dom = max(modes, key=lambda m: m.support)
        logdec = [dk.log_decrement_damping(z, fs, s, dom.damped_frequency_hz) for s in impacts
                  if s + 7 * int(fs / dom.damped_frequency_hz) < z.size]
    return modes, per, logdec
