"""Acquisition with NI-DAQmx (the official ``nidaqmx`` Python API over NI's driver),
ROS-free: the ``daqmx`` backend of sensor_node.

One hardware clock for everything: an analog-input task samples the two probes
(and the pressure transducers) continuously at ``sample_rate``; a counter-input
task reads the shaft encoder (angular encoder, X4 decoding, in ticks) on the
analog task's sample clock (``/<device>/ai/SampleClock``), so x, y and the angle
are synchronous sample by sample.  The driver's every-N-samples event hands each
block to :meth:`DaqAcquisition.on_samples`, which reads it with the stream readers
straight into preallocated numpy arrays (no per-sample Python), scales it
(volts to SI per channel), unwraps the 32-bit encoder count and queues a probe
block.  A buffer overrun or any device error is an ERROR, the tasks are
restarted, and the block index jumps by the samples the restart cost: a gap in
``index``, never a silent resample.

The ``nidaqmx`` module is injected (``module=``), so the tests drive this code with a
fake at the task boundary that replays recorded voltage arrays; without NI's
driver the real module raises ``DaqNotFoundError``, reported in one line.
"""
from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from hgb_core.backend import BackendBase
from hgb_core.errors import SensorError
from hgb_core.interfaces import N_ORIFICES
from hgb_core.modal import TWO_PI

#: The counter register's wrap (32-bit counters of NI's devices).
COUNTER_WRAP = 2 ** 32
#: DAQmx errors that mean "samples were lost" (buffer overrun).
OVERRUN_CODES = {-200279, -200361, -200010, -200141}


class DaqConfigError(SensorError):
    """A DAQ configuration that cannot be used; the message names the parameter."""


@dataclass(frozen=True)
class DaqConfig:
    """What to acquire and how to scale it (SI; pressures absolute after scaling)."""

    device: str = 'Dev1'
    sample_rate: float = 10000.0
    block_size: int = 200
    probe_channels: tuple[str, str] = ('Dev1/ai0', 'Dev1/ai1')
    probe_sensitivity: tuple[float, float] = (2624.67, 2624.67)  # V/m: 7.874 V/mm behind a 3:1 divider
    probe_offset: tuple[float, float] = (-3.3333, -3.3333)      # V at zero displacement (-10 V / 3)
    probe_range_v: float = 10.0                                  # channel limit, +- V (X-series AI: +-10 V)
    encoder_counter: str = 'Dev1/ctr0'                           # '' : no encoder
    encoder_pulses: int = 1024                                   # per revolution (X4: 4x counts)
    pressure_channels: tuple[str, ...] = ('', '', '', '', '')    # supply, orifice 1..4; '' : not wired
    pressure_scale: tuple[float, ...] = (1e5,) * 5               # Pa/V
    pressure_offset: tuple[float, ...] = (0.0,) * 5              # Pa at 0 V
    pressure_gauge: bool = True                                  # transducers read gauge pressure
    ambient_pressure: float = 101325.0
    buffer_s: float = 2.0

    @classmethod
    def from_params(cls, p: dict) -> 'DaqConfig':
        """From sensor_node's ``daqmx.*`` parameters (and sample_rate, block_size, ambient)."""
        def pair(name):
            v = tuple(p[name])
            if len(v) != 2:
                raise DaqConfigError(f'{name} needs 2 values (x, y), got {len(v)}')
            return v
        press = tuple(p['daqmx.pressure_channels'])
        n = 1 + N_ORIFICES
        for name in ('daqmx.pressure_channels', 'daqmx.pressure_scale', 'daqmx.pressure_offset'):
            if len(p[name]) != n:
                raise DaqConfigError(f'{name} needs {n} values (supply, orifice 1..{N_ORIFICES}), got {len(p[name])}')
        c = cls(device=p['daqmx.device'], sample_rate=float(p['sample_rate']), block_size=int(p['block_size']),
                probe_channels=pair('daqmx.probe_channels'), probe_sensitivity=pair('daqmx.probe_sensitivity'),
                probe_offset=pair('daqmx.probe_offset'), probe_range_v=float(p['daqmx.probe_range_v']),
                encoder_counter=p['daqmx.encoder_counter'], encoder_pulses=int(p['daqmx.encoder_pulses']),
                pressure_channels=press, pressure_scale=tuple(p['daqmx.pressure_scale']),
                pressure_offset=tuple(p['daqmx.pressure_offset']), pressure_gauge=bool(p['daqmx.pressure_gauge']),
                ambient_pressure=float(p['ambient_pressure']), buffer_s=float(p['daqmx.buffer_s']))
        c.check()
        return c

    def check(self) -> None:
        if any(not np.isfinite(s) or s == 0 for s in self.probe_sensitivity):
            raise DaqConfigError('daqmx.probe_sensitivity must be finite and non-zero (V/m)')
        if any(not ch for ch in self.probe_channels):
            raise DaqConfigError('daqmx.probe_channels must name two analog inputs, e.g. Dev1/ai0, Dev1/ai1')
        if self.encoder_counter and self.encoder_pulses < 1:
            raise DaqConfigError('daqmx.encoder_pulses must be >= 1 (pulses per revolution)')

    @property
    def analog_channels(self) -> list[str]:
        """The analog-input channels in task order: probes x, y, then the wired transducers."""
        return list(self.probe_channels) + [c for c in self.pressure_channels if c]

    @property
    def clock(self) -> str:
        return f'/{self.device}/ai/SampleClock'

    @property
    def counts_per_rev(self) -> int:
        return 4 * self.encoder_pulses                       # X4 decoding


def scale_probes(volts: np.ndarray, config: DaqConfig) -> tuple[np.ndarray, np.ndarray]:
    """Probe volts (2, n) -> x, y displacements (m): (v - offset) / sensitivity."""
    s = np.asarray(config.probe_sensitivity, float)[:, None]
    o = np.asarray(config.probe_offset, float)[:, None]
    xy = (volts - o) / s
    return xy[0], xy[1]


def scale_pressures(volts: np.ndarray, config: DaqConfig) -> np.ndarray:
    """Transducer volts (k, n) of the wired channels -> absolute pressures (Pa), as
    (supply, orifice 1..4) with NaN where a channel is not wired."""
    out = np.full(len(config.pressure_channels), np.nan)
    j = 0
    for k, ch in enumerate(config.pressure_channels):
        if not ch:
            continue
        pa = config.pressure_scale[k] * float(np.mean(volts[j])) + config.pressure_offset[k]
        out[k] = pa + (config.ambient_pressure if config.pressure_gauge else 0.0)
        j += 1
    return out


class EncoderUnwrap:
    """Encoder counts (the 32-bit register, read as ticks) -> shaft angle: continuous
    (rad, unwrapped across register wraps) and wrapped to [0, 2 pi)."""

    def __init__(self, counts_per_rev: int):
        self.cpr = int(counts_per_rev)
        self.last = None
        self.total = 0                                   # unwrapped count of the last sample

    def __call__(self, ticks: np.ndarray) -> np.ndarray:
        t = np.asarray(ticks, float) % COUNTER_WRAP
        prev = t[0] if self.last is None else self.last
        d = np.diff(np.concatenate([[prev], t]))
        d = (d + COUNTER_WRAP / 2) % COUNTER_WRAP - COUNTER_WRAP / 2    # a wrap is a small step, not 2^32
        counts = self.total + np.cumsum(d)
        self.total, self.last = float(counts[-1]), float(t[-1])
        return counts * TWO_PI / self.cpr

    def reset(self):
        self.last = None


@dataclass
class DaqBlock:
    first_index: int
    x: np.ndarray
    y: np.ndarray
    angle: np.ndarray | None
    pressures: np.ndarray                     # (supply, orifice 1..4) Pa abs, NaN not wired
    speed_rpm: float | None
    t_monotonic: float


@dataclass
class DaqStatus:
    running: bool = False
    error: str | None = None                 # the last device error
    errors: int = 0
    restarts: int = 0
    lost_samples: int = 0
    overruns: int = 0
    blocks: int = 0
    events: list = field(default_factory=list)


class DaqAcquisition:
    """Continuous acquisition on one clock, block by block, with restart on errors."""

    def __init__(self, config: DaqConfig, module=None):
        if module is None:
            import nidaqmx as module  # the optional extra: pip install nidaqmx
        self.nd = module
        self.c = config
        self.status = DaqStatus()
        self.queue: deque[DaqBlock] = deque(maxlen=int(max(config.buffer_s, 1.0) * config.sample_rate
                                                       / config.block_size) + 1)
        self.index = 0
        self.encoder = EncoderUnwrap(config.counts_per_rev)
        self._lock = threading.Lock()
        self._ai = self._ci = None
        n, k = config.block_size, len(config.analog_channels)
        self._volts = np.zeros((k, n))
        self._ticks = np.zeros(n)
        self._t_stop = None

    # --- tasks ---------------------------------------------------------------------
    def start(self) -> None:
        nd, c = self.nd, self.c
        from_c = nd.constants
        ai = nd.Task()
        try:
            for ch in c.probe_channels:
                ai.ai_channels.add_ai_voltage_chan(ch, min_val=-c.probe_range_v, max_val=c.probe_range_v)
            for ch in c.pressure_channels:
                if ch:
                    ai.ai_channels.add_ai_voltage_chan(ch, min_val=-10.0, max_val=10.0)
            buffer = int(c.buffer_s * c.sample_rate)
            ai.timing.cfg_samp_clk_timing(c.sample_rate, sample_mode=from_c.AcquisitionType.CONTINUOUS,
                                          samps_per_chan=buffer)
            ci = None
            if c.encoder_counter:
                ci = nd.Task()
                ci.ci_channels.add_ci_ang_encoder_chan(c.encoder_counter, decoding_type=from_c.EncoderType.X_4,
                                                       units=from_c.AngleUnits.TICKS, pulses_per_rev=c.encoder_pulses)
                ci.timing.cfg_samp_clk_timing(c.sample_rate, source=c.clock,
                                              sample_mode=from_c.AcquisitionType.CONTINUOUS, samps_per_chan=buffer)
            readers = nd.stream_readers
            self._ai_reader = readers.AnalogMultiChannelReader(ai.in_stream)
            self._ci_reader = None if ci is None else readers.CounterReader(ci.in_stream)
            ai.register_every_n_samples_acquired_into_buffer_event(c.block_size, self._event)
            if ci is not None:
                ci.start()                                   # armed first: it waits for the AI clock
            ai.start()
        except Exception:
            ai.close()
            raise
        self._ai, self._ci = ai, ci
        self.encoder.reset()
        self.status.running = True

    def stop(self) -> None:
        for t in (self._ai, self._ci):
            if t is not None:
                try:
                    t.stop()
                finally:
                    t.close()
        self._ai = self._ci = None
        self.status.running = False
        self._t_stop = time.monotonic()

    def restart(self, why: str) -> None:
        """Stop, start again; the samples the restart cost become a gap in ``index``."""
        t0 = time.monotonic()
        self.status.restarts += 1
        self.status.events.append(f'restart: {why}')
        try:
            self.stop()
        except Exception:  # noqa: BLE001 - a task that failed may not stop cleanly
            pass
        self.start()
        lost = int(round((time.monotonic() - t0) * self.c.sample_rate)) + self.c.block_size
        self.index += lost
        self.status.lost_samples += lost

    # --- the driver's event -----------------------------------------------------
    def _event(self, task_handle, event_type, n, callback_data) -> int:
        self.on_samples(int(n))
        return 0

    def on_samples(self, n: int) -> None:
        """Read n samples of every channel, scale, queue a block; errors restart the tasks."""
        c = self.c
        try:
            if n != c.block_size:
                raise self.nd.errors.DaqError(f'event for {n} samples, expected {c.block_size}', -1)
            self._ai_reader.read_many_sample(self._volts, number_of_samples_per_channel=n, timeout=1.0)
            if self._ci_reader is not None:
                self._ci_reader.read_many_sample_double(self._ticks, number_of_samples_per_channel=n, timeout=1.0)
        except self.nd.errors.DaqError as exc:
            code = getattr(exc, 'error_code', None)
            kind = 'buffer overrun' if code in OVERRUN_CODES else 'device error'
            self.status.errors += 1
            if code in OVERRUN_CODES:
                self.status.overruns += 1
            self.status.error = f'{kind} ({code}): {" ".join(str(exc).split())[:160]}'
            with self._lock:
                self.restart(kind)
            return
        x, y = scale_probes(self._volts[:2], c)
        angle = None
        speed = None
        if self._ci_reader is not None:
            cont = self.encoder(self._ticks)
            angle = np.mod(cont, TWO_PI)
            speed = float((cont[-1] - cont[0]) / ((n - 1) / c.sample_rate) * 60 / TWO_PI) if n > 1 else None
        press = scale_pressures(self._volts[2:], c)
        with self._lock:
            self.queue.append(DaqBlock(self.index, x.copy(), y.copy(), None if angle is None else angle.copy(),
                                       press, speed, time.monotonic()))
            self.index += n
            self.status.blocks += 1

    def take(self) -> list[DaqBlock]:
        """The blocks acquired since the last call, oldest first."""
        with self._lock:
            out = list(self.queue)
            self.queue.clear()
        return out


class DaqmxSource(BackendBase):
    """sensor_node's ``daqmx`` backend: the acquisition's blocks as the node publishes
    them, the speed from the encoder, the pressures from the transducers."""

    timed = True

    @classmethod
    def create(cls, p: dict, fs: float, ambient_pa: float) -> 'DaqmxSource':
        return cls(p)

    def __init__(self, p: dict, module=None):
        self.config = DaqConfig.from_params(p)
        self.acq = DaqAcquisition(self.config, module)
        self.acq.start()
        self.speed_rpm = 0.0
        self.phase = 0.0
        self.last_pressures = np.full(1 + N_ORIFICES, np.nan)
        self.fs = self.config.sample_rate
        self._errors = 0

    index = property(lambda self: self.acq.index)
    served = property(lambda self: self.acq.index)

    def take(self) -> list[DaqBlock]:
        blocks = self.acq.take()
        for b in blocks:
            if b.speed_rpm is not None:
                self.speed_rpm = abs(b.speed_rpm)
            if b.angle is not None:
                self.phase = float(b.angle[-1])
            self.last_pressures = b.pressures
        return blocks

    def measured_pressures(self, default) -> np.ndarray:
        """Orifice pressures (Pa abs) measured by the transducers; NaN where none is wired
        (nothing is published for those: a simulated value is never passed off as measured)."""
        return np.array(self.last_pressures[1:], float)

    def supply_pressure(self, default: float) -> float:
        return float(self.last_pressures[0])

    def values(self) -> dict:
        s = self.acq.status
        return {'daq_running': s.running, 'daq_errors': s.errors, 'daq_overruns': s.overruns,
                'daq_restarts': s.restarts, 'daq_lost_samples': s.lost_samples}

    def problems(self):
        s = self.acq.status
        out = []
        if s.errors > self._errors:
            out.append(('daq', 'error', f'DAQ {s.error}; tasks restarted ({s.restarts} restarts, '
                                        f'{s.lost_samples} samples lost: a gap in index)'))
        self._errors = s.errors
        return out

    def close(self) -> None:
        self.acq.stop()
