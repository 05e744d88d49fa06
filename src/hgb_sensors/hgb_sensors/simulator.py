"""The simulated rig: probe, encoder and pressure signals of a whirling rotor (ROS-free).

The disc's displacement is written as the complex coordinate ``z = x + i y``
(x horizontal, y vertical, rotation from +x towards +y is the spin direction).
Each mode r is a first-order complex system ``dq_r/dt = lambda_r q_r + w_r`` with
``lambda_r = omega_n (-zeta + s_r i sqrt(1 - zeta^2))``, s_r = +1 for forward and
-1 for backward whirl; its real form in (x, y) is a damped 2-DOF whirl with
natural frequency |lambda_r| / 2 pi and damping factor zeta.  It is discretised
exactly (``q[k+1] = exp(lambda T) q[k] + b w[k]``), so the sampled signal is the
true linear system's, not an approximation of it.  On top: synchronous unbalance
(1x, 2x the running speed, forward), white sensor noise and optional impacts
(an instantaneous jump of the modal states: free decays).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import RegularGridInterpolator
from scipy.signal import lfilter

from hgb_core.backend import BackendBase
from hgb_core.errors import SensorError


def pace(due: float, block: int, buffer: float, most: int) -> tuple[int, float]:
    """A simulated acquisition's pacing: ``due`` samples are owed by the clock, served in
    blocks of ``block``.  Up to ``buffer`` samples owed (a stalled process, as a DAQ's
    buffer holds them) are all served, in order, at most ``most`` blocks per call; past
    it, the samples but one block are skipped (as a DAQ overrun loses them: a gap in
    the sample index).  Returns (samples to skip, samples to serve now)."""
    skipped = int(due) - block if due > buffer else 0
    return skipped, min(due - skipped, most * block)


@dataclass(frozen=True)
class Mode:
    """A whirling mode: natural frequency (Hz), damping factor (-), whirl (+1 forward,
    -1 backward), rms amplitude of its ambient response (m)."""

    frequency_hz: float
    damping_factor: float
    whirl: int = 1
    amplitude: float = 1e-6

    @property
    def eigenvalue(self) -> complex:
        """Continuous-time eigenvalue of the z = x + i y response (1/s)."""
        wn = 2 * np.pi * self.frequency_hz
        z = self.damping_factor
        return wn * complex(-z, self.whirl * np.sqrt(1 - z * z))


class RigSimulator:
    """Sample-by-sample generator of the rig's probe and encoder signals.

    Parameters: ``fs`` sample rate (Hz), ``modes``, ``unbalance_1x`` and
    ``unbalance_2x`` amplitudes of the synchronous response (m), ``noise_std``
    sensor noise per channel (m), ``speed_rpm``, ``encoder_counts`` per revolution
    (0: no encoder, angle not sampled), ``seed``.
    """

    def __init__(self, fs: float, modes: list[Mode], unbalance_1x: float = 0.0,
                 unbalance_2x: float = 0.0, noise_std: float = 0.0, speed_rpm: float = 0.0,
                 encoder_counts: int = 1024, seed: int | None = None):
        if not fs > 0:
            raise SensorError(f'sample rate must be positive, got {fs}')
        self.fs = float(fs)
        self.rng = np.random.default_rng(seed)
        self.unbalance_1x = unbalance_1x
        self.unbalance_2x = unbalance_2x
        self.noise_std = noise_std
        self.speed_rpm = speed_rpm
        self.encoder_counts = int(encoder_counts)
        self.phase = 0.0          # shaft angle (rad), continuous
        self.index = 0            # samples produced
        self._pending_kick = 0j
        self.set_modes(modes)

    def set_modes(self, modes: list[Mode]) -> None:
        """Change the modal parameters; the modal states carry over."""
        old = getattr(self, '_q', None)
        self.modes = list(modes)
        lam = np.array([m.eigenvalue for m in self.modes], dtype=complex)
        self._a = np.exp(lam / self.fs)
        amp = np.array([m.amplitude for m in self.modes])
        self._b = amp * np.sqrt(1 - np.abs(self._a) ** 2)
        self._q = np.zeros(len(self.modes), complex) if old is None or old.size != lam.size else old

    def impact(self, amplitude: float, direction_rad: float = 0.0) -> None:
        """An impact at the next sample: every mode's state jumps by amplitude e^{i direction} (m)."""
        self._pending_kick += amplitude * np.exp(1j * direction_rad)

    def step(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """The next n samples: x, y (m) and encoder angle (rad, None without encoder)."""
        n = int(n)
        z = np.zeros(n, complex)
        for r in range(len(self.modes)):
            w = (self.rng.standard_normal(n) + 1j * self.rng.standard_normal(n)) / np.sqrt(2)
            u = self._b[r] * w
            u[0] += self._pending_kick
            out, zf = lfilter([1.0], [1.0, -self._a[r]], u, zi=[self._a[r] * self._q[r]])
            z += out
            self._q[r] = out[-1]
        self._pending_kick = 0j
        omega = 2 * np.pi * self.speed_rpm / 60.0
        phi = self.phase + omega * np.arange(n) / self.fs
        z += self.unbalance_1x * np.exp(1j * phi) + self.unbalance_2x * np.exp(2j * phi)
        self.phase = float((self.phase + omega * n / self.fs) % (2 * np.pi))
        x = z.real + self.noise_std * self.rng.standard_normal(n)
        y = z.imag + self.noise_std * self.rng.standard_normal(n)
        self.index += n
        if self.encoder_counts > 0:
            step = 2 * np.pi / self.encoder_counts
            angle = np.floor((phi % (2 * np.pi)) / step) * step
        else:
            angle = None
        return x, y, angle


class ModeTable:
    """Natural frequency and damping factor of the rig's first mode over injection
    pressure (Pa, absolute) and speed (rpm), linearly interpolated, clamped at the edges."""

    def __init__(self, pressures_pa, speeds_rpm, frequency_hz, damping_factor):
        p = np.asarray(pressures_pa, float)
        s = np.asarray(speeds_rpm, float)
        f = np.asarray(frequency_hz, float)
        z = np.asarray(damping_factor, float)
        pu, su = np.unique(p), np.unique(s)
        pairs = {(a, b) for a, b in zip(p, s)}
        if not (p.size == s.size == f.size == z.size == pu.size * su.size == len(pairs)) \
                or pu.size < 2 or su.size < 2:
            raise SensorError('mode table must be a full grid of pressure x speed, '
                             f'got {p.size} rows for {pu.size} pressures x {su.size} speeds')
        grid_f = np.empty((pu.size, su.size))
        grid_z = np.empty_like(grid_f)
        for pi, si, fi, zi in zip(p, s, f, z):
            grid_f[np.searchsorted(pu, pi), np.searchsorted(su, si)] = fi
            grid_z[np.searchsorted(pu, pi), np.searchsorted(su, si)] = zi
        self._pu, self._su = pu, su
        kw = dict(method='linear', bounds_error=False, fill_value=None)
        self._f = RegularGridInterpolator((pu, su), grid_f, **kw)
        self._z = RegularGridInterpolator((pu, su), grid_z, **kw)

    def __call__(self, pressure_pa: float, speed_rpm: float) -> tuple[float, float]:
        pt = np.array([[np.clip(pressure_pa, self._pu[0], self._pu[-1]),
                        np.clip(speed_rpm, self._su[0], self._su[-1])]])
        return float(self._f(pt)[0]), float(self._z(pt)[0])


class PressureLag:
    """First-order lag of the orifice pressures to their setpoints (time constant tau, s)."""

    def __init__(self, initial, tau: float):
        self.value = np.array(initial, float)
        self.tau = float(tau)

    def update(self, setpoint, dt: float) -> np.ndarray:
        alpha = 1.0 if self.tau <= 0 else 1 - np.exp(-dt / self.tau)
        self.value += alpha * (np.asarray(setpoint, float) - self.value)
        return self.value


class TableSource(BackendBase):
    """The ``table`` backend: :class:`RigSimulator` with modes from the measured table at
    the mean fed pressure."""

    def __init__(self, p: dict, fs: float):
        self.p = p
        self.table = ModeTable(p['sim.table_pressure'], p['sim.table_speed'], p['sim.table_frequency'],
                               p['sim.table_damping'])
        self.ambient = p['ambient_pressure']
        self.fed = self.ambient
        self.sim = RigSimulator(fs, self._modes(self.ambient, p['sim.speed_rpm']), p['sim.unbalance_1x'],
                                p['sim.unbalance_2x'], p['sim.noise_std'], p['sim.speed_rpm'], p['sim.encoder_counts'],
                                p['sim.seed'])
        self.next_impact = p['sim.impact_period']

    @classmethod
    def create(cls, p: dict, fs: float, ambient_pa: float) -> 'TableSource':
        return cls(p, fs)

    def _modes(self, fed, speed) -> list[Mode]:
        f, zeta = self.table(fed, speed)
        amp, split = self.p['sim.mode_amplitude'], self.p['sim.backward_split']
        return [Mode(f * (1 - split), zeta, -1, amp), Mode(f, zeta, +1, amp)]

    index = property(lambda self: self.sim.index)
    served = property(lambda self: self.sim.index)
    phase = property(lambda self: self.sim.phase)
    speed_rpm = property(lambda self: self.sim.speed_rpm)

    def skip(self, n: int) -> None:
        self.sim.index += n

    def block(self, n, pressures, speed_rpm, setpoint=None):
        sim = self.sim
        fed = pressures[pressures > self.ambient + 1e3]
        self.fed = float(fed.mean()) if fed.size else self.ambient
        sim.speed_rpm = speed_rpm
        sim.set_modes(self._modes(self.fed, speed_rpm))
        period = self.p['sim.impact_period']
        if self.next_impact > 0 and sim.index / sim.fs >= self.next_impact:
            sim.impact(self.p['sim.impact_amplitude'], float(sim.rng.uniform(0, 2 * np.pi)))
            self.next_impact += period
        first = sim.index
        return (first, *sim.step(n))

    def apply(self, name, value) -> None:
        if name == 'sim.impact_period':
            self.p['sim.impact_period'] = float(value)
            self.next_impact = self.sim.index / self.sim.fs + value if value > 0 else 0.0

    def values(self) -> dict:
        return {'fed_pressure_pa': self.fed, 'mode_frequencies_hz': [m.frequency_hz for m in self.sim.modes],
                'damping_factor': self.sim.modes[0].damping_factor}
