"""A fake of the ``nidaqmx`` module at the task boundary (the way ros2_control tests
against mock hardware): Task with its channel collections, timing and the
every-N-samples event; the stream readers; the errors.  Analog inputs replay
recorded voltage arrays, the counter replays recorded tick counts; the test
drives the clock with :meth:`FakeDevice.tick` and injects faults."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np


class DaqError(Exception):
    def __init__(self, message, error_code, task_name=''):
        super().__init__(message)
        self.error_code = error_code


class DaqNotFoundError(Exception):
    pass


#: What NI-DAQmx itself accepts on a device, per product (from the product's
#: specifications): physical channels and the analog ranges (V).  With a product, the
#: fake refuses what the real driver refuses: a channel the device lacks (-200170) or a
#: range beyond its largest (-200077).
PRODUCTS = {
    'PCIe-6363': {'ai': 32, 'ao': 4, 'ctr': 4, 'ai_max_v': 10.0, 'ao_max_v': 10.0},
    'USB-6363': {'ai': 32, 'ao': 4, 'ctr': 4, 'ai_max_v': 10.0, 'ao_max_v': 10.0},
}


class FakeDevice:
    """The recorded signals and the tasks that read them; ``product``/``name``: check the
    channels against that product's (:data:`PRODUCTS`) as the driver does."""

    def __init__(self, volts: dict[str, np.ndarray] | None = None, ticks: np.ndarray | None = None,
                 product: str | None = None, name: str = 'Dev1'):
        self.product = None if product is None else PRODUCTS[product]
        self.name = name
        self.volts = volts or {}
        self.ticks = ticks
        self.pos = 0                       # samples the hardware clock has produced
        self.tasks: list[FakeTask] = []
        self.fail_next_read = None         # error code raised by the next AI read
        self.ao_writes: list[list[float]] = []
        self.ao_limits: dict[str, tuple[float, float]] = {}
        self.starts = 0

    def module(self):
        dev = self

        class Task(FakeTask):
            def __init__(self):
                super().__init__(dev)
        return SimpleNamespace(
            Task=Task, errors=SimpleNamespace(DaqError=DaqError, DaqNotFoundError=DaqNotFoundError),
            constants=SimpleNamespace(AcquisitionType=SimpleNamespace(CONTINUOUS='continuous'),
                                      EncoderType=SimpleNamespace(X_4='x4'),
                                      AngleUnits=SimpleNamespace(TICKS='ticks')),
            stream_readers=SimpleNamespace(AnalogMultiChannelReader=AnalogReader, CounterReader=CounterReader))

    def tick(self, n: int) -> None:
        """The sample clock advances by n: every running AI task's event fires per block
        (a task started during this call begins at the clock's new position)."""
        self.pos += n
        for t in list(self.tasks):
            if t.running and t.ai and t.event:
                t.pending += n
                while t.running and t.pending >= t.every:
                    t.pending -= t.every
                    t.event[1](None, 1, t.every, None)


class _Chans:
    def __init__(self, task, kind):
        self.task, self.kind = task, kind

    def _check(self, ch: str, kind: str, lo: float | None = None, hi: float | None = None) -> None:
        prod = self.task.dev.product
        if prod is None:
            return
        dev, _, port = ch.partition('/')
        num = port[len(kind):]
        if dev != self.task.dev.name or not port.startswith(kind) or not num.isdigit() or int(num) >= prod[kind]:
            raise DaqError(f'Physical channel specified does not exist on this device: {ch}', -200170)
        top = prod.get(f'{kind}_max_v')
        if top is not None and (lo < -top - 1e-12 or hi > top + 1e-12):
            raise DaqError(f'{ch}: requested range [{lo}, {hi}] V is not supported (largest +-{top} V)', -200077)

    def add_ai_voltage_chan(self, ch, min_val=-10.0, max_val=10.0, **kw):
        self._check(ch, 'ai', min_val, max_val)
        self.task.ai.append(ch)

    def add_ci_ang_encoder_chan(self, counter, decoding_type=None, units=None, pulses_per_rev=24, **kw):
        assert decoding_type == 'x4' and units == 'ticks'
        self._check(counter, 'ctr')
        self.task.ci.append((counter, pulses_per_rev))

    def add_ao_voltage_chan(self, ch, min_val=-10.0, max_val=10.0, **kw):
        self._check(ch, 'ao', min_val, max_val)
        self.task.ao.append(ch)
        self.task.dev.ao_limits[ch] = (min_val, max_val)


class FakeTask:
    def __init__(self, dev: FakeDevice):
        self.dev = dev
        self.ai, self.ci, self.ao = [], [], []
        self.ai_channels, self.ci_channels, self.ao_channels = _Chans(self, 'ai'), _Chans(self, 'ci'), _Chans(self, 'ao')
        self.timing = SimpleNamespace(cfg_samp_clk_timing=self._timing)
        self.clock_source = None
        self.running = False
        self.event = None
        self.every = 0
        self.pending = 0
        self.read_pos = None
        self.in_stream = self
        dev.tasks.append(self)

    def _timing(self, rate, source='', sample_mode=None, samps_per_chan=1000):
        prod = self.dev.product
        if prod is not None and source and source != f'/{self.dev.name}/ai/SampleClock':
            raise DaqError(f'{source}: no such terminal on {self.dev.name}', -89120)
        self.rate, self.clock_source = rate, source

    def register_every_n_samples_acquired_into_buffer_event(self, n, cb):
        self.every, self.event = n, (n, cb)

    def start(self):
        self.running = True
        self.read_pos = self.dev.pos
        self.dev.starts += 1

    def stop(self):
        self.running = False

    def close(self):
        self.running = False
        if self in self.dev.tasks:
            self.dev.tasks.remove(self)

    def write(self, values, auto_start=True):
        for ch, v in zip(self.ao, values):
            lo, hi = self.dev.ao_limits[ch]
            if not lo <= v <= hi:
                raise DaqError(f'{ch}: {v} V outside [{lo}, {hi}] V', -200077)
        self.dev.ao_writes.append(list(values))


class AnalogReader:
    def __init__(self, stream):
        self.task = stream

    def read_many_sample(self, data, number_of_samples_per_channel, timeout=10.0):
        t, dev = self.task, self.task.dev
        if dev.fail_next_read is not None:
            code, dev.fail_next_read = dev.fail_next_read, None
            raise DaqError('Attempted to read samples that are no longer available (buffer overrun)', code)
        n = number_of_samples_per_channel
        for k, ch in enumerate(t.ai):
            data[k, :n] = dev.volts[ch][t.read_pos:t.read_pos + n]
        t.read_pos += n
        return n


class CounterReader:
    def __init__(self, stream):
        self.task = stream

    def read_many_sample_double(self, data, number_of_samples_per_channel, timeout=10.0):
        t, dev = self.task, self.task.dev
        n = number_of_samples_per_channel
        data[:n] = dev.ticks[t.read_pos:t.read_pos + n]
        t.read_pos += n
        return n
