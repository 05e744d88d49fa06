"""Actuator logic of the piezo-controlled injection (ROS-free).

Each orifice's feed pressure is set by a piezo actuator pushing a pin (seed,
section 2.2.1, Fig. 5).  :class:`Injection` turns a strategy into what the
drivers get: setpoints checked against ambient and supply, moved at a bounded
rate (Pa/s) towards their target, and converted to a piezo voltage (V) through a
monotone calibration table.  ``safe()`` drops every actuator to its safe voltage
(de-energised by default: the Belleville washer pulls the pin back).
"""
from __future__ import annotations

import numpy as np

from hgb_core.errors import InjectionError
from hgb_core.strategy import AMBIENT_PA, N_ORIFICES, Strategy, StrategyError, check_pressures, resolve


class PiezoMap:
    """Feed pressure (Pa, absolute) -> piezo voltage (V): linear interpolation of a
    measured, strictly increasing calibration table, clamped at its ends."""

    def __init__(self, pressures_pa, voltages_v):
        self.p = np.asarray(pressures_pa, float)
        self.v = np.asarray(voltages_v, float)
        if self.p.size < 2 or self.p.size != self.v.size:
            raise InjectionError('piezo calibration needs >= 2 (pressure, voltage) pairs of equal length')
        if np.any(np.diff(self.p) <= 0):
            raise InjectionError('piezo calibration pressures must increase strictly')

    def __call__(self, pressure_pa) -> np.ndarray:
        return np.interp(pressure_pa, self.p, self.v)

    def pressure(self, voltage_v) -> np.ndarray:
        """The table read backwards: the feed pressure (Pa) it expects at a voltage (V)."""
        return np.interp(voltage_v, self.v, self.p)


class Injection:
    """Per-orifice setpoints with limits, slew rate and a safe state."""

    def __init__(self, piezo: PiezoMap, supply_pa: float, ambient_pa: float = AMBIENT_PA,
                 slew_pa_per_s: float = 2e6, safe_voltage: float = 0.0):
        self.piezo = piezo
        self.supply = float(supply_pa)
        self.ambient = float(ambient_pa)
        self.slew = float(slew_pa_per_s)
        self.safe_voltage = float(safe_voltage)
        self.strategy = Strategy('none', (self.ambient,) * N_ORIFICES)
        self.target = np.full(N_ORIFICES, self.ambient)
        self.setpoint = self.target.copy()
        self.is_safe = True

    def preview(self, spec: str) -> Strategy:
        """The strategy a command would resolve to within the limits (StrategyError if none)."""
        return resolve(spec, self.ambient, self.supply)

    def request(self, spec: str) -> Strategy:
        """Take a strategy command; raises StrategyError (and keeps the old one) on bad input."""
        strategy = self.preview(spec)
        self.strategy = strategy
        self.target = np.array(strategy.pressures)
        self.is_safe = False
        return strategy

    def request_pressures(self, pressures) -> Strategy:
        p = check_pressures(pressures, self.ambient, self.supply)
        return self.request('custom@' + ','.join(f'{v:.1f}' for v in p))

    def step(self, dt: float) -> np.ndarray:
        """Advance the setpoints by dt seconds towards the target; returns them (Pa)."""
        if self.is_safe:
            return self.setpoint
        limit = self.slew * dt
        self.setpoint = self.setpoint + np.clip(self.target - self.setpoint, -limit, limit)
        return self.setpoint

    def voltages(self) -> np.ndarray:
        """Piezo drive voltages (V) for the current setpoints; the safe voltage where not fed."""
        if self.is_safe:
            return np.full(N_ORIFICES, self.safe_voltage)
        v = self.piezo(self.setpoint)
        return np.where(self.setpoint > self.ambient, v, self.safe_voltage)

    def safe(self) -> None:
        """Safe state: actuators de-energised, setpoints back to ambient (not fed)."""
        self.is_safe = True
        self.strategy = Strategy('none', (self.ambient,) * N_ORIFICES)
        self.target = np.full(N_ORIFICES, self.ambient)
        self.setpoint = self.target.copy()


class SimDriver:
    """Driver of the simulated rig: keeps the last voltages written (V)."""

    def __init__(self):
        self.voltages = np.zeros(N_ORIFICES)
        self.writes = 0

    def write(self, voltages) -> None:
        self.voltages = np.array(voltages, float)
        self.writes += 1


class AmplifierDriver:
    """A DAQ output driver seen through the piezo amplifiers: piezo volts in, DAQ volts
    (piezo volts x ``volts_per_volt``, 1 / the amplifier's gain) out; ``voltages``
    reports what the piezos get (V)."""

    def __init__(self, daq, volts_per_volt: float):
        self.daq, self.k = daq, float(volts_per_volt)

    @property
    def voltages(self) -> np.ndarray:
        return np.asarray(self.daq.voltages, float) / self.k

    def write(self, voltages) -> None:
        self.daq.write(np.asarray(voltages, float) * self.k)

    def close(self) -> None:
        self.daq.close()


__all__ = ['AmplifierDriver', 'Injection', 'PiezoMap', 'SimDriver', 'StrategyError']
