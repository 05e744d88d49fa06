"""Is a probe window one operating point of a stationary response? (ROS-free)

Both identification methods assume it: SSI-cov that the output is a stationary
response to a stationary force (its covariances then factor through a fixed
state matrix), the free-decay fit that the rotor's modes are fixed over the decay.
A run-up window violates the first at the operating point's level (the modes move
with the speed), a window past the stability threshold at the signal's (the
response grows, then locks into a limit cycle), and neither shows in a
stabilisation diagram: both give poles that are stable across model orders.

Two tests per window, each a warning naming the cause:

- **speed**: the running speed from the shaft's phase in each of ``parts`` parts;
  a span over :data:`SPEED_SPAN_RPM` (or :data:`SPEED_SPAN_REL` of the speed, the
  larger) is "speed ramps LO-HI rpm in the window";
- **amplitude**: the rms of the (harmonic-free, band-limited) response in each
  part; a largest-to-smallest ratio over ``AMPLITUDE_RATIO x exp(2.5 sqrt(tau / T))``
  is "amplitude not stationary", and "growing response" where it rises part after
  part.  A stationary narrow-band response's mean square over a part of length T
  scatters by ``sqrt(tau / T)`` (relative standard deviation, T >> tau, tau = 1 /
  (zeta omega) its slowest mode's correlation time), its rms by half that: the limit
  widens by 2.5 such deviations either way (a mode of damping 0.0013 at 14 Hz in
  15 s parts: tau / T = 0.58, the limit 13x).

And one test of the strongest line (:func:`limit_cycle`): a rotor past its threshold
whirls in a limit cycle (the film's nonlinearity or the touchdown bounds the orbit),
a sinusoid of steady amplitude that SSI fits as a pole of damping near zero, with its
harmonics.  A damped mode driven by a random force has a Rayleigh envelope (the
one-sided narrow-band part of a Gaussian process), whose coefficient of variation is
sqrt(4 / pi - 1) = 0.52; a limit cycle's is the noise's and the drift's, a few
percent.  Below :data:`LIMIT_CYCLE_CV`, over a part of the window at least
:data:`LIMIT_CYCLE_SPAN` correlation times of the line long (enough independent looks at
a Rayleigh envelope that it cannot come out so steady: over 12 correlation times the
coefficient's 1 % quantile in 60 simulated forced records was 0.28, its least 0.27; over
8 it was 0.22 and 0.17), the window is "limit cycle".
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .preprocess import running_speed_hz

SPEED_SPAN_RPM = 100.0
SPEED_SPAN_REL = 0.02
AMPLITUDE_RATIO = 2.0
#: a forced damped mode's envelope varies by sqrt(4 / pi - 1) = 0.52 of its mean (Rayleigh):
#: below this, the strongest line is a self-sustained oscillation
LIMIT_CYCLE_CV = 0.15
#: ... judged only over this many correlation times of the line, 1 / (zeta omega)
LIMIT_CYCLE_SPAN = 12.0
#: the line's band: this fraction of its frequency either way (a whirl drifts with the speed)
LIMIT_CYCLE_BAND = 0.08


@dataclass
class Stationarity:
    speeds_rpm: list[float] = field(default_factory=list)      # per part (empty: no phase known)
    rms_m: list[float] = field(default_factory=list)           # per part
    warnings: list[str] = field(default_factory=list)

    @property
    def growing(self) -> bool:
        return any(w.startswith('growing response') for w in self.warnings)

    @property
    def stationary(self) -> bool:
        return not self.warnings

    def to_dict(self) -> dict:
        return {'speeds_rpm': self.speeds_rpm, 'rms_m': self.rms_m, 'stationary': self.stationary,
                'warnings': self.warnings}


def check(X: np.ndarray, fs: float, phase: np.ndarray | None = None, parts: int = 4, tau_s: float = 0.0
          ) -> Stationarity:
    """The two tests on a window X (N x 2, harmonics removed, band-limited) sampled at
    fs; ``phase`` (rad, unwrapped, at fs) when the shaft's angle is known; ``tau_s``
    the response's correlation time (s; 0: short against the parts)."""
    X = np.asarray(X, float)
    n = X.shape[0] // parts
    out = Stationarity()
    if n < 2:
        return out
    if phase is not None:
        out.speeds_rpm = [60 * running_speed_hz(phase[k * n:(k + 1) * n], fs) for k in range(parts)]
        lo, hi = min(out.speeds_rpm), max(out.speeds_rpm)
        if hi - lo > max(SPEED_SPAN_RPM, SPEED_SPAN_REL * abs(hi)):
            out.warnings.append(f'speed ramps {lo:.0f}-{hi:.0f} rpm in the window')
    rms = np.sqrt((X[:parts * n].reshape(parts, n, -1) ** 2).sum(axis=2).mean(axis=1))
    out.rms_m = [float(v) for v in rms]
    limit = AMPLITUDE_RATIO * np.exp(2.5 * np.sqrt(max(tau_s, 0.0) * fs / n))
    if rms.min() > 0 and rms.max() / rms.min() > limit:
        ratio = rms.max() / rms.min()
        if np.all(np.diff(rms) > 0):
            out.warnings.append(f'growing response: the rms rises {rms[-1] / rms[0]:.1f}x part after part over '
                                'the window')
        else:
            out.warnings.append(f'amplitude not stationary: the rms of its {parts} parts spans {ratio:.1f}x')
    return out


def limit_cycle(z: np.ndarray, fs: float, band: tuple[float, float], tau_s: float, parts: int = 4) -> str | None:
    """The limit-cycle test (module text) on z = x + i y (harmonic-free, at fs), in each
    of up to ``parts`` parts of the window that span :data:`LIMIT_CYCLE_SPAN`
    correlation times ``tau_s`` (s, the line's, from its identified damping): the
    strongest line of the part's full spectrum within ``band`` (Hz), its one-sided
    component within :data:`LIMIT_CYCLE_BAND` of it, and that component's envelope (a
    run-up past the threshold locks into its limit cycle in its last part).  A warning
    naming the steadiest such line, or None."""
    z = np.asarray(z, complex)
    if not np.isfinite(tau_s) or tau_s <= 0:
        return None
    k = min(int(parts), int(z.size / fs / (LIMIT_CYCLE_SPAN * tau_s)))
    found = [_line_envelope(piece, fs, band) for piece in np.array_split(z, k)] if k >= 1 else []
    found = [f for f in found if f is not None]
    if not found:
        return None
    f0, amplitude, cv = min(found, key=lambda f: f[2])
    if cv >= LIMIT_CYCLE_CV:
        return None
    return (f'limit cycle: a self-sustained {"forward" if f0 > 0 else "backward"} whirl at {abs(f0):.2f} Hz, '
            f'{2 * amplitude * 1e6:.1f} µm peak to peak, its envelope steady to {100 * cv:.0f} % where a damped '
            f'mode\'s under a random force varies by 52 %: an undamped line, not a linear mode (or a steady '
            f'forced line the harmonics\' removal missed)')


def _line_envelope(z: np.ndarray, fs: float, band) -> tuple[float, float, float] | None:
    """The strongest line of z's full spectrum in ``band``: its signed frequency (Hz), its
    one-sided component's mean envelope (m) and the envelope's coefficient of variation
    (its first and last tenth left out: the band-pass's edges)."""
    n = z.size
    if n < 64:
        return None
    f = np.fft.fftfreq(n, 1 / fs)
    inside = (np.abs(f) >= band[0]) & (np.abs(f) <= band[1])
    if not inside.any():
        return None
    Z = np.fft.fft(z)
    f0 = f[inside][np.argmax(np.abs(np.fft.fft(z * np.hanning(n))[inside]))]
    keep = np.abs(f - f0) <= max(LIMIT_CYCLE_BAND * abs(f0), 2 * fs / n)
    env = np.abs(np.fft.ifft(np.where(keep, Z, 0.0)))[n // 10:n - n // 10]
    mean = env.mean()
    return (float(f0), float(mean), float(env.std() / mean)) if mean > 0 else None
