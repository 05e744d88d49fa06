"""The injection node's policy (ROS-free): what ``injection_node`` decides, apart from
how it is told and how it reports.

* lifecycle: ``configure`` opens the driver and makes the actuators safe, ``activate``
  takes the ``strategy`` parameter, ``stop`` makes them safe again (deactivate,
  cleanup, shutdown, error, a signal), ``close_driver`` releases the outputs;
* commands: refused while held by a commander (``hold_by``), while not active, while
  calibrating; else resolved within the supply and ambient limits (a bad one keeps
  the strategy in force);
* parameters: validated (``check_parameter``) before any is applied, then applied live
  (``apply_parameter``): strategy, supply pressure, slew rate, safe voltage,
  the calibration's test voltage, the hold;
* what the actuators get: ``setpoints`` (Pa, absolute; ambient unless active) and
  ``voltages`` (V; the safe voltage, the strategy's, or the calibration's test voltage).

Every read of a parameter is of its live value (``params``): a ``safe_voltage`` set
before ``configure`` is the one the DAQ driver opens with, writes on ``close`` and the
node publishes while unconfigured.
"""
from __future__ import annotations

from typing import Any, Callable

import numpy as np

from hgb_core.cli_common import clip
from hgb_core.errors import InjectionError
from hgb_core.strategy import N_ORIFICES, Strategy, StrategyError, check_pressures, resolve

from .actuator import AmplifierDriver, Injection, PiezoMap, SimDriver

#: Longest echo of a command in a message (characters).
ECHO = 60


class CalibrationError(InjectionError):
    """The piezo calibration table is not one (its pairs, its order)."""


class InjectionController:
    """The injection's state and rules over live parameter values ``params`` (name ->
    value, as the node declares them); ``open_daqmx`` makes the NI-DAQmx output
    driver (injected by tests; default :class:`hgb_injection.daqmx_driver.DaqmxDriver`)."""

    def __init__(self, params: dict, open_daqmx: Callable[..., Any] | None = None):
        self.params = dict(params)
        self.open_daqmx = open_daqmx
        self.state = 'unconfigured'
        self.injection: Injection | None = None
        self.piezo: PiezoMap | None = None
        self.driver: Any = None
        self.test: tuple[int, float] | None = None     # (orifice 1..4, piezo V) while calibrating
        self.refused = 0

    # --- state ------------------------------------------------------------------
    @property
    def active(self) -> bool:
        return self.state == 'active' and self.injection is not None

    @property
    def holder(self) -> str:
        return str(self.params.get('hold_by') or '')

    @property
    def strategy(self) -> Strategy | None:
        return self.injection.strategy if self.injection is not None else None

    def setpoints(self) -> np.ndarray:
        """What the actuators are driven to (Pa, absolute): ambient unless configured;
        while calibrating, the table's pressure at the test voltage on that orifice."""
        if self.injection is None:
            return np.full(N_ORIFICES, float(self.params['ambient_pressure']))
        sp = np.array(self.injection.setpoint, float)
        if self.test is not None and self.piezo is not None:
            sp[self.test[0] - 1] = float(self.piezo.pressure(self.test[1]))
        return sp

    def voltages(self) -> np.ndarray:
        """The piezo voltages to write (V)."""
        if self.injection is None:
            return np.full(N_ORIFICES, float(self.params['safe_voltage']))
        v = np.array(self.injection.voltages(), float)
        if self.test is not None:
            v[:] = self.injection.safe_voltage
            v[self.test[0] - 1] = self.test[1]
        return v

    def written_voltages(self) -> np.ndarray:
        """The voltages last written (V): the driver's, or the safe voltage without one."""
        if self.driver is None:
            return np.full(N_ORIFICES, float(self.params['safe_voltage']))
        return np.nan_to_num(np.asarray(self.driver.voltages, float), nan=float(self.params['safe_voltage']))

    # --- lifecycle ----------------------------------------------------------------
    def open_driver(self):
        """The driver the ``driver`` parameter names, opened safe (at the live safe voltage)."""
        name = {'hardware': 'daqmx'}.get(self.params['driver'], self.params['driver'])
        if name == 'sim':
            return SimDriver()
        if name == 'daqmx':
            k = float(self.params['daqmx.volts_per_volt'])
            make = self.open_daqmx
            if make is None:
                from .daqmx_driver import DaqmxDriver as make
            return AmplifierDriver(make(self.params['daqmx.ao_channels'], self.params['daqmx.min_voltage'],
                                        self.params['daqmx.max_voltage'], float(self.params['safe_voltage']) * k), k)
        raise InjectionError(f'driver {self.params["driver"]!r} unknown (sim, daqmx)')

    def configure(self) -> None:
        """Open the driver and make the actuators safe.  Raises :class:`CalibrationError`
        (the piezo table), ImportError (a driver's library missing) or the driver's own
        error; the state is then unchanged and no driver is left open."""
        try:
            piezo = PiezoMap(self.params['piezo.table_pressure'], self.params['piezo.table_voltage'])
        except ValueError as exc:
            raise CalibrationError(f'piezo calibration: {exc}') from None
        driver = self.open_driver()
        self.piezo, self.driver = piezo, driver
        self.injection = Injection(piezo, float(self.params['supply_pressure']), float(self.params['ambient_pressure']),
                                   float(self.params['slew_rate']), float(self.params['safe_voltage']))
        self.driver.write(self.voltages())
        self.state = 'inactive'

    def activate(self) -> str | None:
        """Into the active state with the ``strategy`` parameter's strategy; the reason
        when that strategy is refused (then none, safe), else None."""
        assert self.injection is not None, 'configure first'
        self.state = 'active'
        try:
            self.injection.request(str(self.params['strategy']))
        except StrategyError as exc:
            return f'initial strategy refused: {exc}; staying safe'
        return None

    def stop(self, label: str) -> None:
        """Actuators safe, the calibration ended, the state ``label``."""
        self.test = None
        if self.injection is not None:
            self.injection.safe()
            if self.driver is not None:
                self.driver.write(self.injection.voltages())
        self.state = label

    def close_driver(self) -> None:
        """Release the outputs (a DAQ driver writes the live safe voltage as it closes)."""
        close = getattr(self.driver, 'close', None)
        if close is not None:
            close()
        self.driver = None

    def cleanup(self) -> None:
        self.stop('unconfigured')
        self.close_driver()
        self.injection = None

    def step(self, dt: float) -> None:
        """One control period: the setpoints slewed, the voltages written."""
        if self.injection is None or self.driver is None:
            return
        self.injection.step(dt)
        self.driver.write(self.voltages())

    # --- commands -----------------------------------------------------------------
    def command(self, spec: str) -> tuple[bool, str]:
        """A command from the topic: (accepted, why refused)."""
        if self.holder:
            self.refused += 1
            return False, f'held by {self.holder} (its guard tripped; reset it to release the injection)'
        return self.request(spec)

    def request(self, spec: str) -> tuple[bool, str]:
        """A strategy request (the topic's, or the strategy parameter's): (accepted, why)."""
        shown = clip(spec, ECHO)
        if not self.active or self.test is not None:
            self.refused += 1
            why = (f'node is {self.state}, not active' if not self.active else
                   f'calibrating orifice {self.test[0]} (hgb-piezo-map) until it ends')   # type: ignore[index]
            return False, f'command {shown!r} refused: {why}'
        try:
            self.injection.request(spec)                                               # type: ignore[union-attr]
        except StrategyError as exc:
            self.refused += 1
            return False, f'command {shown!r} refused: {exc}'
        return True, ''

    # --- parameters -----------------------------------------------------------------
    def check_parameter(self, name: str, value) -> tuple[bool, str]:
        """Whether a new value may be applied now: (ok, why not)."""
        if name == 'strategy':
            try:
                resolve(value, float(self.params['ambient_pressure']), float(self.params['supply_pressure']))
            except StrategyError as exc:
                return False, f'strategy {clip(value, ECHO)!r} refused: {exc}'
        if name == 'piezo.test_voltage':
            return self._check_test(value)
        if name == 'supply_pressure' and self.active:
            inj = self.injection
            try:
                check_pressures(inj.strategy.pressures, inj.ambient, float(value))                # type: ignore[union-attr]
            except StrategyError as exc:
                return False, (f'the strategy in force ({inj.strategy.name}) exceeds a supply of '         # type: ignore[union-attr]
                               f'{float(value):.0f} Pa ({exc}); command a lower strategy first')
        if name == 'safe_voltage' and isinstance(self.driver, AmplifierDriver):
            daq = self.driver.daq
            volts = float(value) * self.driver.k
            lo, hi = getattr(daq, 'lo', -np.inf), getattr(daq, 'hi', np.inf)
            if not lo <= volts <= hi:
                return False, (f'safe voltage {float(value):g} V is {volts:g} V at the DAQ, outside its '
                               f'[{lo:g}, {hi:g}] V')
        return True, ''

    def _check_test(self, value) -> tuple[bool, str]:
        v = list(value)
        if len(v) != 2 or not all(np.isfinite(x) for x in v) or v[0] not in (0, 1, 2, 3, 4):
            return False, 'piezo.test_voltage wants [orifice 1..4 (0: off), piezo volts]'
        if not v[0]:
            return True, ''
        if self.holder:
            return False, f'held by {self.holder}: no calibration while the supervisor holds the injection'
        if not self.active or self.piezo is None:
            return False, f'node is {self.state}, not active: no calibration'
        lo, hi = float(np.min(self.piezo.v)), float(np.max(self.piezo.v))
        if not lo <= v[1] <= hi:
            return False, f'test voltage {v[1]:g} V outside the piezo table\'s [{lo:g}, {hi:g}] V'
        return True, ''

    def apply_parameter(self, name: str, value) -> tuple[bool, str] | None:
        """Apply a checked value live; a strategy change returns its request's (ok, why)."""
        self.params[name] = value
        inj = self.injection
        if name == 'piezo.test_voltage':
            k = int(value[0])
            self.test = (k, float(value[1])) if k else None
            if k and inj is not None:
                inj.request('none')                       # the strategy yields to the calibration
            return None
        if name == 'hold_by' and value:
            self.test = None
        if name == 'strategy' and self.active:
            return self.request(value)
        if name == 'supply_pressure' and inj is not None:
            inj.supply = float(value)
        elif name == 'slew_rate' and inj is not None:
            inj.slew = float(value)
        elif name == 'safe_voltage':
            if inj is not None:
                inj.safe_voltage = float(value)
            if isinstance(self.driver, AmplifierDriver):
                self.driver.daq.safe = float(value) * self.driver.k
            if self.driver is not None:
                self.driver.write(self.voltages())
        return None
