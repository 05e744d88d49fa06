"""injection_node's policy without ROS (hgb_injection.controller): the lifecycle's
safe states, commands refused while held, inactive or calibrating, parameter rules,
the calibration gate, and the safe voltage live everywhere (the DAQ driver's open
and close, the voltages published while unconfigured)."""
import numpy as np
import pytest

from hgb_core.strategy import AMBIENT_PA
from hgb_injection.controller import CalibrationError, InjectionController
from hgb_injection.daqmx_driver import DaqmxDriver

PARAMS = {'driver': 'sim', 'strategy': 'none', 'ambient_pressure': AMBIENT_PA, 'supply_pressure': 851325.0,
          'slew_rate': 2.0e6, 'control_rate': 50.0, 'safe_voltage': 0.0,
          'piezo.table_pressure': [101325.0, 851325.0], 'piezo.table_voltage': [0.0, 120.0],
          'piezo.test_voltage': [0.0, 0.0], 'hold_by': '',
          'daqmx.ao_channels': ['Dev1/ao0', 'Dev1/ao1', 'Dev1/ao2', 'Dev1/ao3'], 'daqmx.min_voltage': -1.0,
          'daqmx.max_voltage': 10.0, 'daqmx.volts_per_volt': 0.05}


class FakeAO:
    """nidaqmx's surface DaqmxDriver uses, recording what reaches the outputs (DAQ V)."""

    def __init__(self):
        self.writes, self.closed = [], False
        outer = self

        class Task:
            def __init__(self):
                self.ao_channels = self

            def add_ao_voltage_chan(self, ch, min_val, max_val):
                pass

            def start(self):
                pass

            def write(self, values, auto_start=True):
                outer.writes.append(list(values))

            def stop(self):
                pass

            def close(self):
                outer.closed = True
        self.Task = Task


def controller(**over):
    return InjectionController({**PARAMS, **over})


def test_a_safe_voltage_set_before_configure_is_the_drivers_from_open_to_close():
    ao = FakeAO()
    ctl = InjectionController({**PARAMS, 'driver': 'daqmx'},
                              open_daqmx=lambda *a: DaqmxDriver(*a, module=ao))
    assert ctl.check_parameter('safe_voltage', 20.0) == (True, '')
    ctl.apply_parameter('safe_voltage', 20.0)                         # unconfigured: no driver yet
    assert ctl.written_voltages() == pytest.approx([20.0] * 4)        # what the node publishes now
    ctl.configure()
    assert ao.writes[0] == pytest.approx([1.0] * 4)                   # opened at 20 V x 0.05 V/V
    assert ctl.driver.daq.safe == pytest.approx(1.0)
    ctl.activate()
    assert ctl.command('b') == (True, '')
    for _ in range(50):
        ctl.step(0.02)
    assert ctl.written_voltages() == pytest.approx([np.interp(400e3, [101325.0, 851325.0], [0, 120])] * 4)
    ctl.apply_parameter('safe_voltage', 40.0)                          # live, while active
    ctl.stop('stopped')
    assert ao.writes[-1] == pytest.approx([2.0] * 4)
    ctl.close_driver()
    assert ao.closed and ao.writes[-1] == pytest.approx([2.0] * 4)    # close writes the live safe voltage


def test_a_safe_voltage_outside_the_daqs_range_is_refused():
    ao = FakeAO()
    ctl = InjectionController({**PARAMS, 'driver': 'daqmx'}, open_daqmx=lambda *a: DaqmxDriver(*a, module=ao))
    ctl.configure()
    ok, why = ctl.check_parameter('safe_voltage', 300.0)                # 15 V at the DAQ, range -1..10 V
    assert not ok and 'outside' in why


def test_commands_need_an_active_unheld_uncalibrating_node_and_a_good_strategy():
    ctl = controller()
    ok, why = ctl.command('b')
    assert not ok and 'unconfigured, not active' in why
    ctl.configure()
    assert not ctl.command('b')[0] and ctl.state == 'inactive'
    assert ctl.activate() is None
    assert ctl.command('b') == (True, '')
    ok, why = ctl.command('spiral')
    assert not ok and 'spiral' in why and ctl.strategy.name == 'b'      # the strategy in force stays
    ctl.apply_parameter('hold_by', 'supervisor_node')
    ok, why = ctl.command('d')
    assert not ok and 'held by supervisor_node' in why and ctl.strategy.name == 'b'
    ctl.apply_parameter('hold_by', '')
    assert ctl.command('d') == (True, '')
    assert ctl.refused == 4


def test_a_refused_initial_strategy_leaves_the_node_safe():
    ctl = controller(strategy='spiral')
    ctl.configure()
    why = ctl.activate()
    assert why and 'spiral' in why and ctl.active and ctl.strategy.name == 'none'
    assert ctl.voltages() == pytest.approx([0.0] * 4)


def test_the_supply_cannot_drop_below_the_strategy_in_force():
    ctl = controller()
    ctl.configure()
    ctl.activate()
    ctl.command('d')                                                   # 800.5 kPa
    ok, why = ctl.check_parameter('supply_pressure', 500e3)
    assert not ok and 'command a lower strategy first' in why
    assert ctl.check_parameter('supply_pressure', 900e3) == (True, '')
    ok, why = ctl.check_parameter('strategy', 'custom@900000,101325,101325,101325')
    assert not ok and 'refused' in why


def test_calibration_drives_one_orifice_and_ends_on_a_hold():
    ctl = controller()
    assert not ctl.check_parameter('piezo.test_voltage', [2, 60.0])[0]         # not active
    ctl.configure()
    ctl.activate()
    ctl.command('b')
    assert not ctl.check_parameter('piezo.test_voltage', [2, 500.0])[0]        # outside the table
    assert not ctl.check_parameter('piezo.test_voltage', [5, 60.0])[0]         # no orifice 5
    assert ctl.check_parameter('piezo.test_voltage', [2, 60.0]) == (True, '')
    ctl.apply_parameter('piezo.test_voltage', [2, 60.0])
    assert ctl.strategy.name == 'none'                                  # the strategy yields
    assert ctl.voltages() == pytest.approx([0.0, 60.0, 0.0, 0.0])
    assert ctl.setpoints()[1] == pytest.approx(np.interp(60.0, [0, 120], [101325.0, 851325.0]))
    ok, why = ctl.command('b')
    assert not ok and 'calibrating orifice 2' in why
    ctl.apply_parameter('hold_by', 'supervisor_node')
    assert ctl.test is None and ctl.voltages() == pytest.approx([0.0] * 4)
    assert not ctl.check_parameter('piezo.test_voltage', [2, 60.0])[0]         # held: no calibration


def test_every_way_out_is_safe():
    for label in ('inactive', 'unconfigured', 'finalized', 'error', 'stopped'):
        ctl = controller(safe_voltage=5.0)
        ctl.configure()
        ctl.activate()
        ctl.command('d')
        for _ in range(30):
            ctl.step(0.02)
        ctl.stop(label)
        assert ctl.state == label
        assert ctl.setpoints() == pytest.approx([AMBIENT_PA] * 4)
        assert ctl.driver.voltages == pytest.approx([5.0] * 4)


def test_a_bad_piezo_table_is_named_and_opens_no_driver():
    ctl = controller(**{'piezo.table_pressure': [851325.0, 101325.0]})
    with pytest.raises(CalibrationError, match='piezo calibration'):
        ctl.configure()
    assert ctl.driver is None and ctl.state == 'unconfigured'
