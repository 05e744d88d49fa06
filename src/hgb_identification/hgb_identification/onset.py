"""Onset of instability in a run-up, from the sub-synchronous whirl tracked at its own
frequency (ROS-free).

Below the stability threshold the least-damped mode's response to the ambient force
is a stationary narrow-band process: its envelope scatters (Rayleigh-like, about
50 % about its median, over the mode's correlation time 1 / (zeta omega)) and its
level rises only as the damping falls.  Past the threshold, with the real part
``sigma`` of the eigenvalue rising as the speed rises at the ramp's rate, the
envelope grows as ``exp(int sigma dt)``, a parabola in log amplitude whose vertex is
where ``sigma = 0``: the threshold.  The growth ends in one of three ways, each
reported (``kind``):

- ``limit_cycle``: the amplitude steps up and stays (steady to a few %, its
  frequency locked at the whirl's), bounded by a nonlinearity of the film;
- ``touchdown``: the same, with the journal on the bore (a touchdown reported by the
  acquisition at the time, or the orbit at the disc's touchdown limit when given);
- ``growth``: the record ends still growing.

The signal: synchronous harmonics (1x, 2x) removed by order tracking on the shaft's
phase, the band ``band_low`` .. ``sub_ratio`` x the running speed, z = x + i y; frames
of ``2 frame_s`` (Hann) every ``frame_s``; in each, the strongest line of the full
spectrum in the band (positive frequencies: forward whirl, negative: backward), its
amplitude (m, of that circular component) and frequency.

An event: from frame i on, the amplitude stays above ``jump`` x its median over the
``pre_s`` before i for ``hold_s`` (a stationary response does not: its envelope
falls back within its correlation time).  The onset is the event's first frame.  Near the threshold the
response is neither damped nor growing measurably for about ``T* = 1 / sqrt(kappa)``
either side of it (kappa = d sigma / dt, from a parabola fitted to the log amplitude
of the growth phase: from the departure, the last frame before i at or below 1.5 x
that median, to where the amplitude first reaches half the plateau's; the growth
phase's length where it is too short for the fit): the onset's sigma (rpm) is that
time and a frame's quantisation, times the ramp's rate.  On the twin's run-ups
(``benchmarks/bench_onset.py``) the event frame lands within 1.3 % of the threshold
and within about 2 sigma of it.  The first ``skip_s`` of the
record (the start's transient) are not searched.  Sub-threshold run-ups: no event,
``kind`` ``none``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.signal import butter, sosfiltfilt

from hgb_core.modal import TWO_PI

from .preprocess import detrend, remove_harmonics

KINDS = ('growth', 'limit_cycle', 'touchdown', 'none')
#: Hann's sum of squared spectral weights over its main lobe, per unit amplitude
#: (``nperseg * sum(w^2) / sum(w)^2``): a tone's power over the 5 bins around it.
HANN_POWER = 1.5


@dataclass
class Onset:
    speed_rpm: float | None        # speed at the onset (None: none found)
    time_s: float | None           # s from the record's start
    times_s: np.ndarray            # frame centres (s)
    level: np.ndarray              # amplitude of the tracked whirl per frame (m)
    speeds_rpm: np.ndarray         # speed per frame (rpm)
    whirl_track_hz: np.ndarray = field(default_factory=lambda: np.empty(0))   # signed: + forward (Hz)
    kind: str = 'none'
    sigma_rpm: float | None = None
    whirl_hz: float | None = None  # the whirl's frequency as it grows past the onset (Hz)
    whirl: str | None = None       # 'forward' or 'backward'
    growth_rate_per_s: float | None = None       # mean exponential growth rate of the growth phase (1/s)
    growth_rate_std_per_s: float | None = None
    amplitude_m: float | None = None             # the plateau's (limit cycle, touchdown) or the last (growth)
    note: str = ''

    def to_dict(self) -> dict:
        return {'onset_speed_rpm': self.speed_rpm, 'onset_sigma_rpm': self.sigma_rpm, 'onset_kind': self.kind,
                'onset_time_s': self.time_s, 'whirl_hz': self.whirl_hz, 'whirl': self.whirl,
                'growth_rate_per_s': self.growth_rate_per_s, 'growth_rate_std_per_s': self.growth_rate_std_per_s,
                'amplitude_m': self.amplitude_m, 'note': self.note}


def whirl_track(x, y, fs: float, speed_rpm, angle=None, band_low: float = 20.0, sub_ratio: float = 0.9,
                frame_s: float = 0.25):
    """Frame centres (s), speeds (rpm), the tracked whirl's signed frequency (Hz) and
    amplitude (m) per frame, and the whirl sense at its frequency: (forward - backward)
    / (forward + backward) power (-1..1; > 0 forward)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    speed = np.broadcast_to(np.asarray(speed_rpm, float), x.shape)
    if angle is not None and np.all(np.isfinite(angle)):
        phase = np.unwrap(np.asarray(angle, float))
    else:
        phase = np.cumsum(TWO_PI * speed / 60.0) / fs
    X = np.column_stack([detrend(x), detrend(y)])
    X = remove_harmonics(X, phase, (1, 2), block=int(0.5 * fs))
    f_hi = max(sub_ratio * float(speed.max()) / 60.0, band_low * 1.5)
    sos = butter(4, [band_low, min(f_hi, 0.45 * fs)], btype='bandpass', fs=fs, output='sos')
    Z = sosfiltfilt(sos, X, axis=0)
    z = Z[:, 0] + 1j * Z[:, 1]
    m = max(int(frame_s * fs), 8)
    nper = 2 * m
    k = max((z.size - nper) // m + 1, 0)
    win = np.hanning(nper)
    segs = np.lib.stride_tricks.sliding_window_view(z, nper)[::m][:k]
    F = np.fft.fft(segs * win, axis=1) / win.sum()
    f = np.fft.fftfreq(nper, 1 / fs)
    centres = np.arange(k) * m + m
    times = centres / fs
    speeds = speed[np.minimum(centres, speed.size - 1)]
    P = np.abs(F) ** 2
    inband = (np.abs(f)[None, :] >= band_low) & (np.abs(f)[None, :] <= sub_ratio * speeds[:, None] / 60.0)
    j = np.argmax(np.where(inband, P, -1.0), axis=1)
    rows = np.arange(k)[:, None]
    near = (j[:, None] + np.arange(-2, 3)[None, :]) % nper
    mirror = (-j[:, None] + np.arange(-2, 3)[None, :]) % nper
    own, opp = P[rows, near].sum(axis=1), P[rows, mirror].sum(axis=1)
    amp = np.sqrt(own / HANN_POWER)
    a, b, c = (np.log(P[np.arange(k), (j + d) % nper] + 1e-300) for d in (-1, 0, 1))
    den = a - 2 * b + c
    delta = np.where(den != 0, 0.5 * (a - c) / np.where(den != 0, den, 1), 0.0)
    freq = f[j] + np.clip(delta, -0.5, 0.5) * (fs / nper)
    sense = np.sign(freq) * (own - opp) / np.maximum(own + opp, 1e-300)
    return times, speeds, freq, amp, sense


def instability_onset(x, y, fs: float, speed_rpm, angle=None, band_low: float = 20.0, sub_ratio: float = 0.9,  # noqa: PLR0913 - keyword options of a public entry point, each documented
                      frame_s: float = 0.25, jump: float = 2.0, pre_s: float = 5.0, hold_s: float = 2.0,
                      skip_s: float = 1.0, steady: float = 0.15, growth: float = 10.0, touchdown_times_s=(),
                      touchdown_orbit_m: float | None = None) -> Onset:
    """The onset of instability in a run-up (see the module's text).  ``touchdown_times_s``:
    times (s from the record's start) at which the acquisition reported the journal on
    the bore; ``touchdown_orbit_m``: the whirl amplitude at the probes at which it is."""
    times, speeds, freq, amp, sense = whirl_track(x, y, fs, speed_rpm, angle, band_low, sub_ratio, frame_s)
    out = Onset(None, None, times, amp, speeds, freq)
    k = amp.size
    L = np.log(np.maximum(amp, 1e-30))
    npre, hold = max(int(round(pre_s / frame_s)), 2), max(int(round(hold_s / frame_s)), 2)
    start = max(int(round(skip_s / frame_s)), 0) + npre
    for i in range(start, k - hold + 1):
        pre = float(np.median(amp[i - npre:i]))
        if not np.all(amp[i:i + hold] >= jump * pre):
            continue
        g0 = i
        while g0 > 0 and amp[g0] > 1.5 * pre:
            g0 -= 1
        # the growth ends where the level first reaches half its end's; a plateau past it is
        # steady (a stationary response's log envelope scatters by ~0.5), a growth to the end rises
        top = float(np.median(L[-hold:]))
        g1 = max(i + int(np.argmax(L[i:] >= top - np.log(2.0))), g0 + 1)
        rest = slice(i + int(np.argmax(L[i:] >= top - np.log(1.25))), k)        # the plateau: from 80 % of its level
        if k - rest.start >= hold:
            trend = np.polyval(np.polyfit(times[rest], L[rest], 1), times[rest])
            if np.std(L[rest] - trend) < steady:
                return _classify(out, g0, i, g1, True, frame_s, touchdown_times_s, touchdown_orbit_m, sense)
        elif L[-1] - L[g0] >= np.log(growth) and _monotone(L[g0:], steady):
            return _classify(out, g0, i, k - 1, False, frame_s, touchdown_times_s, touchdown_orbit_m, sense)
    return out


def _monotone(L: np.ndarray, tol: float) -> bool:
    """Whether a log level rises throughout (no fall of more than ``tol`` below its running maximum)."""
    return bool(np.all(np.maximum.accumulate(L) - L <= tol))


def _classify(out: Onset, g0: int, i: int, g1: int, plateau: bool, frame_s: float, touchdown_times_s,  # noqa: PLR0913 - keyword options of a public entry point, each documented
              touchdown_orbit_m, sense) -> Onset:
    """Fill ``out`` for an event at frame i, its growth from frame g0 to g1, ending in a
    plateau or not."""
    times, speeds, amp, freq = out.times_s, out.speeds_rpm, out.level, out.whirl_track_hz
    k = amp.size
    L = np.log(np.maximum(amp, 1e-30))
    t_on = float(times[i])
    rate_rpm_s = float(np.polyfit(times, speeds, 1)[0]) if k >= 2 else 0.0
    out.time_s = t_on
    out.speed_rpm = float(np.interp(t_on, times, speeds))
    out.sigma_rpm = float(abs(rate_rpm_s) * np.hypot(_marginal_time(times[g0:g1 + 1], L[g0:g1 + 1]),
                                                     frame_s / np.sqrt(12)))
    if g1 - g0 >= 2:
        (slope, _), cov = np.polyfit(times[g0:g1 + 1], L[g0:g1 + 1], 1, cov=True)
        out.growth_rate_per_s, out.growth_rate_std_per_s = float(slope), float(np.sqrt(cov[0, 0]))
    else:
        out.growth_rate_per_s = float((L[g1] - L[g0]) / max(times[g1] - times[g0], frame_s))
    past = slice(g1, k) if plateau else slice(max(g1 - 3, g0), k)
    # the whirl as it grows, above the noise (the growth's upper half): the unstable mode's; on
    # a touchdown plateau the contact stiffens it (c on the twin: 122.6 Hz against the mode's 114.8)
    grow = slice((g0 + g1) // 2, g1 + 1) if g1 - g0 >= 2 else past
    out.whirl_hz = float(np.median(np.abs(freq[grow])))
    out.whirl = 'forward' if np.median(sense[grow]) >= 0 else 'backward'
    out.amplitude_m = float(np.median(amp[past]))
    if not plateau:
        out.kind, out.note = 'growth', 'the record ends still growing'
        return out
    touched = any(t >= times[g0] - frame_s for t in touchdown_times_s)
    if touched or (touchdown_orbit_m is not None and out.amplitude_m >= touchdown_orbit_m):
        out.kind = 'touchdown'
        out.note = ('touchdown reported by the acquisition' if touched else
                    f'whirl amplitude at the touchdown limit ({touchdown_orbit_m * 1e6:.1f} µm)')
    else:
        out.kind = 'limit_cycle'
    return out


def _marginal_time(t: np.ndarray, L: np.ndarray) -> float:
    """The time over which the whirl is marginal, neither damped nor growing measurably
    (s): ``1 / sqrt(kappa)``, kappa = d sigma / dt the growth rate's rise (1/s^2), from
    the parabola ``L = kappa / 2 (t - t0)^2 + c`` fitted to the growth phase's log
    amplitude; where it has fewer than 5 frames or opens downwards, the growth
    phase's own length."""
    span = float(t[-1] - t[0]) if t.size > 1 else 0.0
    if t.size >= 5:
        kappa = 2 * np.polyfit(t - t.mean(), L, 2)[0]
        if kappa > 0:
            return float(1 / np.sqrt(kappa))
    return span
