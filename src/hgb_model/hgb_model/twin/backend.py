"""The ``twin`` backend of sensor_node: the twin session fed with the node's lagged
orifice pressures and speed, its modal points computed by a worker thread (ROS-free;
the node wires it to its topics and /diagnostics)."""
from __future__ import annotations

import numpy as np

from hgb_core.backend import BackendBase
from hgb_core.errors import ModelError
from hgb_core.state import SensorReadiness

from .contact import warm_up
from .model import TwinConfig, TwinModel
from .session import PointWorker, TwinSession

#: While the pressures move, the twin's operating point follows them in steps of this (Pa).
PRESSURE_STEP = 20e3
#: Within this of the setpoint the twin uses the setpoint itself (Pa).
SETTLED = 1e3


class TwinSource(BackendBase):
    """Probe, encoder and contact signals of the twin, block by block."""

    @classmethod
    def create(cls, p: dict, fs: float, ambient_pa: float) -> 'TwinSource':
        return cls(p, fs, ambient_pa)

    def __init__(self, p: dict, fs: float, ambient: float):
        warm_up()                       # the touchdown kernel compiled before the stream starts
        self.model = TwinModel(p['twin.rotor_file'] or None, p['twin.bearing_file'] or None)
        self.ambient = ambient
        self.worker = PointWorker(self.model, max_pending=64)
        self._prefetch: list = []
        self._prefetch_to = 0.0
        self.config = TwinConfig(fs=fs, unbalance_gmm=p['twin.unbalance_gmm'], harmonic_2x_m=p['twin.harmonic_2x'],
                                 forcing=p['twin.forcing'], noise_m=p['sim.noise_std'],
                                 probe_range_m=p['twin.probe_range'], encoder_counts=p['sim.encoder_counts'],
                                 seed=p['sim.seed'])
        self.p = p
        self.pressures = (float(ambient),) * len(self.model.bm.bearing.orifices)
        speed = p['sim.speed_rpm']
        self.session = TwinSession(self.model, self.config, speed, self.pressures, p['twin.ramp_rpm_per_s'], speed,
                                   p['sim.impact_period'], p['twin.impulse'], points=self.worker.get)
        self.touched = False
        self._contacts = 0
        self.fault: str | None = None               # the twin's model failed (a diverged touchdown)
        self._saturated = 0

    index = property(lambda self: self.session.rig.index)
    served = property(lambda self: self.session.rig.index)
    phase = property(lambda self: self.session.rig.phase)
    speed_rpm = property(lambda self: self.session.rig.speed_rpm)

    def skip(self, n: int) -> None:
        self.session.rig.index += n

    def operating_pressures(self, lagged, setpoint) -> tuple[float, ...]:
        """The pressures the twin's modes are computed at: the setpoint once the lagged
        pressure is within SETTLED of it, else the lagged pressure in PRESSURE_STEP steps."""
        lagged, setpoint = np.asarray(lagged, float), np.asarray(setpoint, float)
        q = np.where(np.abs(lagged - setpoint) <= SETTLED, setpoint,
                     np.maximum(np.round(lagged / PRESSURE_STEP) * PRESSURE_STEP, self.ambient))
        return tuple(float(v) for v in q)

    def block(self, n, pressures, speed_rpm, setpoint=None):
        s = self.session
        s.set_pressures(self.operating_pressures(pressures, pressures if setpoint is None else setpoint))
        s.target = float(speed_rpm)
        if s.ramp == 0:
            s.rig.speed_rpm = float(speed_rpm)
        if self.fault:
            return None                             # the twin has failed: no more samples (the stream goes stale)
        first = s.rig.index
        try:
            x, y, angle, _, touched = s.step(n)
        except ModelError as exc:
            self.fault = str(exc)
            return None
        self.touched = touched
        return first, x, y, angle

    def prefetch(self, to_rpm: float) -> None:
        """Ask for every grid point between the speed now and ``to_rpm``, nearest last
        (the worker serves the newest request first), so that a run-up there runs on
        the model's modes from its first block: a real rig has no lag to model."""
        s = self.session
        lo, hi = sorted((s.rig.speed_rpm, float(to_rpm)))
        step = s.step_rpm
        grid = np.arange(np.floor(lo / step) * step, np.ceil(hi / step) * step + step / 2, step)
        if s.rig.speed_rpm > to_rpm:
            grid = grid[::-1]
        self._prefetch = [(float(v), s.pressures) for v in grid]
        self._prefetch_to = float(to_rpm)
        for v in reversed(self._prefetch):
            self.worker.get(*v)

    @property
    def prefetched(self) -> bool:
        """Every point of the last :meth:`prefetch` is computed."""
        return all(self.model.cached(v, p) is not None for v, p in self._prefetch)

    def apply(self, name, value) -> None:
        """Parameters that apply live: the ramp rate, the impact period, a prefetch."""
        s = self.session
        if name == 'twin.prefetch_to_rpm' and value > 0:
            self.prefetch(float(value))
            return
        if name == 'twin.ramp_rpm_per_s':
            s.ramp = abs(float(value))
        elif name == 'sim.impact_period':
            s.impact_period = float(value)
            s.next_impact = s.rig.index / self.config.fs + value if value > 0 else np.inf

    def values(self) -> dict:
        ready = self.readiness()                     # the diagnostics say what the readiness topic says
        cur = self.session.current
        rig = self.session.rig
        return {'mode_frequencies_hz': [round(float(abs(l)) / (2 * np.pi), 2) for l in cur.lam],
                'damping_factors': [round(float(-l.real / abs(l)), 4) for l in cur.lam],
                'twin_speed_rpm': cur.speed_rpm, 'twin_pressures_pa': [round(v) for v in cur.pressures],
                'contact_samples': rig.contact_samples, 'saturated_samples': rig.saturated_samples,
                'max_orbit_um': round(rig.max_orbit * 1e6, 2), 'clearance_um': round(self.model.clearance * 1e6, 2),
                'points_pending': ready.points_pending, 'twin_up_to_date': ready.up_to_date,
                'twin_prefetched': ready.prefetched}

    def readiness(self) -> SensorReadiness:
        return SensorReadiness(up_to_date=bool(self.session.up_to_date), prefetched=self.prefetched,
                               prefetch_to_rpm=self._prefetch_to, points_pending=int(self.worker.pending))

    def condition(self) -> str | None:
        """What is not right now (not a fault to hold): the modes lag the operating point."""
        if self.session.up_to_date:
            return None
        cur = self.session.current
        return (f'twin modes lag the operating point: running on the point of '
                f'{[round(v / 1e3) for v in cur.pressures]} kPa, {cur.speed_rpm:.0f} rpm while the next is computed')

    def problems(self):
        """(key, 'error' or 'warn', message) of what went wrong since the last call."""
        rig = self.session.rig
        out = []
        if rig.contact_samples > self._contacts:
            out.append(('contact', 'error', f'journal touchdown: orbit {rig.max_orbit * 1e6:.1f} µm at the '
                                           f'{self.model.clearance * 1e6:.1f} µm clearance '
                                           f'({rig.contact_samples} samples in contact)'))
        self._contacts = rig.contact_samples
        if rig.saturated_samples > self._saturated:
            out.append(('saturation', 'error', f'probes saturated in {rig.saturated_samples} samples '
                                              f'(range +-{self.config.probe_range_m * 1e3:g} mm)'))
        self._saturated = rig.saturated_samples
        if self.fault:
            out.append(('model', 'error', f'the twin stopped: {self.fault}'))
        if self.worker.last_error:
            out.append(('model', 'warn', f'twin model point failed: {self.worker.last_error}'))
        return out

    def close(self) -> None:
        self.worker.close()
