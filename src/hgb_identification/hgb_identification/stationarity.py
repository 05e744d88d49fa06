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
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .preprocess import running_speed_hz

SPEED_SPAN_RPM = 100.0
SPEED_SPAN_REL = 0.02
AMPLITUDE_RATIO = 2.0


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
