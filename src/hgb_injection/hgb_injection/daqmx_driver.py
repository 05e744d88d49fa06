"""The ``daqmx`` actuator driver of injection_node: the piezo amplifiers' inputs on
NI-DAQmx analog outputs (ROS-free; the ``nidaqmx`` module is injected for tests).

Two guards on every voltage: the channels are created with the driver's
``[min_voltage, max_voltage]`` (DAQmx itself refuses to drive outside them) and
each write is clamped to the same range first, so a wrong calibration table
cannot reach the amplifier as an error mid-run.  ``close()`` writes the safe
voltages before the task is released; injection_node calls it on every exit
path (deactivate, cleanup, shutdown, error, SIGINT, SIGTERM).
"""
from __future__ import annotations

import numpy as np

from hgb_core.errors import InjectionError
from hgb_core.strategy import N_ORIFICES


class DaqmxDriver:
    """On-demand (software-timed) analog outputs, one per orifice's piezo amplifier."""

    def __init__(self, channels, min_voltage: float, max_voltage: float, safe_voltage: float, module=None):
        if module is None:
            import nidaqmx as module  # the optional extra: pip install nidaqmx
        channels = [str(c) for c in channels]
        if len(channels) != N_ORIFICES or not all(channels):
            raise InjectionError(f'daqmx.ao_channels needs {N_ORIFICES} analog outputs (orifices 1..{N_ORIFICES}), '
                             f'got {channels}')
        if not (min_voltage < max_voltage and min_voltage <= safe_voltage <= max_voltage):
            raise InjectionError(f'need daqmx.min_voltage < daqmx.max_voltage with the safe voltage {safe_voltage:g} V '
                             f'inside, got [{min_voltage:g}, {max_voltage:g}] V')
        self.lo, self.hi, self.safe = float(min_voltage), float(max_voltage), float(safe_voltage)
        self.task = module.Task()
        try:
            for ch in channels:
                self.task.ao_channels.add_ao_voltage_chan(ch, min_val=self.lo, max_val=self.hi)
            self.task.start()
        except Exception:
            self.task.close()
            raise
        self.voltages = np.full(N_ORIFICES, np.nan)
        self.writes = 0
        self.clamped = 0
        self.write(np.full(N_ORIFICES, self.safe))

    def write(self, voltages) -> None:
        v = np.asarray(voltages, float)
        c = np.clip(np.nan_to_num(v, nan=self.safe), self.lo, self.hi)
        if np.any(c != v):
            self.clamped += 1
        self.task.write([float(x) for x in c], auto_start=True)
        self.voltages = c
        self.writes += 1

    def close(self) -> None:
        try:
            self.write(np.full(N_ORIFICES, self.safe))
        finally:
            self.task.stop()
            self.task.close()
