"""hgb-piezo-map on the twin (sensor_node's twin backend) with simulated valves of a known true map (not
the injection node's table): the fitted table reproduces the true map, is written
into a copy of rig.yaml with every other line kept, and the tool's guards hold (a
supervisor hold refuses it, the supply limit stops it, the test voltage is cleared)."""
import json

import numpy as np
import pytest
import yaml
from paths import INSTALL, RIG_PARAMS

from hgb_bringup.graph import Monitor, ros_env, start_node, stop_node
from hgb_injection.piezo_map import fit_map
from hgb_injection.piezo_map import main as piezo_main

AMB = 101325.0
TRUE_V = np.arange(0.0, 121.0, 10.0)
TRUE_P = AMB + 750000.0 * (TRUE_V / 120.0) ** 1.5          # a valve that opens progressively


@pytest.fixture
def valves(domain_id, tmp_path):
    params = tmp_path / 'valves.yaml'
    params.write_text(
        'sensor_node:\n  ros__parameters:\n    backend: twin\n    sim.piezo_valves: true\n'
        f'    sim.piezo_true_voltage: {TRUE_V.tolist()}\n    sim.piezo_true_pressure: {TRUE_P.tolist()}\n'
        'injection_node:\n  ros__parameters:\n    driver: sim\n    autostart: true\n    strategy: b\n')
    env = ros_env(INSTALL, domain_id)
    procs = [start_node(INSTALL, 'hgb_sensors', 'sensor_node', env, [params]),
             start_node(INSTALL, 'hgb_injection', 'injection_node', env, [params])]
    yield domain_id
    for p in procs:
        stop_node(p)


def test_fit_recovers_a_cubic_exactly_and_keeps_the_table_increasing():
    v = np.linspace(0, 120, 9)
    p = AMB + 10 * v + 40 * v ** 2 + 0.1 * v ** 3
    fit = fit_map(v, p)
    assert fit['residual_max_pa'] < 1e-6 * p.max()
    assert np.all(np.diff(fit['table_pressure']) > 0)
    assert np.allclose(np.interp(v, fit['table_voltage'], fit['table_pressure']), p, rtol=5e-3)


def test_piezo_map_recovers_the_valves_true_map_and_writes_it(valves, tmp_path, capsys):
    rig = tmp_path / 'rig.yaml'
    rig.write_text(RIG_PARAMS.read_text())
    code = piezo_main(['--orifice', '2', '--voltages', '0:120:10', '--settle', '0.6', '--dwell', '0.4',
                       '--write', str(rig), '--domain-id', str(valves), '--json'])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    out = json.loads(cap.out)
    assert code == 0 and out['stopped'] is None and len(out['fit']['points']) == 13
    fit = out['fit']
    # the table, read as the node reads it, gives the true map within 1.5 % of the span
    got = np.interp(TRUE_V, fit['table_voltage'], fit['table_pressure'])
    assert np.max(np.abs(got - TRUE_P)) < 0.015 * (TRUE_P[-1] - AMB), (got - TRUE_P)
    assert fit['residual_rms_pa'] < 5000.0
    # written into the copy: the two tables changed, every other line kept
    new, old = yaml.safe_load(rig.read_text()), yaml.safe_load(RIG_PARAMS.read_text())
    inj = new['injection_node']['ros__parameters']
    assert inj['piezo.table_pressure'] == fit['table_pressure'] and inj['piezo.table_voltage'] == fit['table_voltage']
    for k in ('piezo.table_pressure', 'piezo.table_voltage'):
        inj.pop(k), old['injection_node']['ros__parameters'].pop(k)
    assert new == old
    kept = [ln for ln in RIG_PARAMS.read_text().splitlines() if 'piezo.table_' not in ln]
    assert kept == [ln for ln in rig.read_text().splitlines() if 'piezo.table_' not in ln]


def test_piezo_map_guards(valves, capsys):
    # the supply limit stops it at the first step above it
    code = piezo_main(['--orifice', '4', '--voltages', '0:120:20', '--settle', '0.4', '--dwell', '0.3',
                       '--supply-limit', '500000', '--domain-id', str(valves), '--json'])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    out = json.loads(cap.out)
    assert code == 0 and 'passes the supply limit' in out['stopped']
    pts = out['fit']['points']
    assert pts[-1]['pressure_pa'] > 500000 and all(p['pressure_pa'] <= 500000 for p in pts[:-1])
    # the test voltage is cleared: the actuator is back at its safe voltage, the strategy none
    mon = Monitor(valves)
    try:
        def inj():
            return next((v for k, v in mon.status.items() if k.endswith('injection_node')), (None, '', {}))
        end = __import__('time').monotonic() + 5
        while inj()[2].get('test_voltage') != '-' and __import__('time').monotonic() < end:
            mon.spin(0.2)
        assert inj()[2]['test_voltage'] == '-' and inj()[2]['voltages_v'] == '[0.0, 0.0, 0.0, 0.0]'
        from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
        from rcl_interfaces.srv import SetParameters
        cli = mon.node.create_client(SetParameters, '/injection_node/set_parameters')
        assert cli.wait_for_service(timeout_sec=5)

        def set_param(name, value):
            v = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value) if isinstance(value, str) \
                else ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=value)
            fut = cli.call_async(SetParameters.Request(parameters=[Parameter(name=name, value=v)]))
            while not fut.done():
                mon.spin(0.05)
            return fut.result().results[0].successful
        # while calibrating, a strategy command is refused (and audited), the test voltage stays
        assert set_param('piezo.test_voltage', [2.0, 50.0])
        mon.send_command('b')
        end = __import__('time').monotonic() + 5
        while inj()[2].get('last_command_result') != 'refused' and __import__('time').monotonic() < end:
            mon.spin(0.2)
        assert inj()[2]['last_command_result'] == 'refused' and 'calibrating orifice 2' in inj()[1]
        assert inj()[2]['test_voltage'] == 'orifice 2 at 50 V'
        assert set_param('piezo.test_voltage', [0.0, 0.0])
        # a supervisor hold refuses the calibration
        assert set_param('hold_by', 'supervisor_node')
        end = __import__('time').monotonic() + 5
        while inj()[2].get('held_by') != 'supervisor_node' and __import__('time').monotonic() < end:
            mon.spin(0.2)
    finally:
        mon.close()
    code = piezo_main(['--orifice', '2', '--domain-id', str(valves)])
    assert code == 2 and 'held by supervisor_node' in capsys.readouterr().err
