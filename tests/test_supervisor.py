"""Closed-loop injection on the simulated rig driven by the model (the twin): a run-up
from 9000 rpm to 1.2x strategy a's threshold, starting with no injection, goes
unstable (touchdown) with the supervisor off, stays bounded with the guard on, and
the schedule alone keeps the least damping factor above its margin.  Damping factors
are those of the four lowest modes, the rotor-bearing modes the injection acts on (the
shaft's bending modes near 800 Hz have factors of 0.001-0.005 whatever the feed)."""
import json

import numpy as np
import pytest
import yaml
from paths import INSTALL, LAUNCH
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters

from hgb_bringup.graph import Monitor, read_nodes, ros_env, start_node, stop_node

THRESHOLD_A = 10161.0                    # hgb-model stability --strategy a (docs/fidelity.md)
MODES = 4                                # the rotor-bearing modes the injection acts on (below ~600 Hz)
TOP = 1.2 * THRESHOLD_A                  # below strategy c's threshold (15177 rpm), the guard's
RATE = 200.0                             # rpm/s
SCHEDULE_MARGIN = 0.005
#: the run-ups start here, with no injection: 2000 rpm below strategy a's threshold and past
#: the rotor's 7500 rpm critical speed (from 5000 rpm the first 20 s of each run-up only waited)
START = 9000.0


def status_of(mon, exe):
    return next((v for k, v in mon.status.items() if k.endswith(exe)), (None, '', {}))


def set_speed(mon, rpm):
    cli = mon.node.create_client(SetParameters, '/sensor_node/set_parameters')
    assert cli.wait_for_service(timeout_sec=10)
    fut = cli.call_async(SetParameters.Request(parameters=[Parameter(
        name='sim.speed_rpm', value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=rpm))]))
    while not fut.done():
        mon.spin(0.05)
    assert fut.result().results[0].successful


def run_up(tmp_path, domain_id, mode, schedule_file=''):
    params = tmp_path / f'{mode.replace("+", "_")}.yaml'
    params.write_text(yaml.safe_dump({
        'sensor_node': {'ros__parameters': {'backend': 'twin', 'sim.speed_rpm': START, 'twin.ramp_rpm_per_s': RATE,
                                            'twin.forcing': 0.02, 'sim.impact_period': 0.0}},
        'injection_node': {'ros__parameters': {'driver': 'sim', 'autostart': True, 'strategy': 'none'}},
        'identification_node': {'ros__parameters': {'window': 4.0, 'min_window': 3.0}},
        'supervisor_node': {'ros__parameters': {'mode': mode, 'schedule_file': schedule_file,
                                                'damping_margin': 0.04, 'guard_strategy': 'c'}}}))
    env = ros_env(INSTALL, domain_id)
    mon = Monitor(domain_id)
    nodes = [n for n in read_nodes(LAUNCH) if n[1] != 'model_node'] + [('hgb_injection', 'supervisor_node', False)]
    procs = [start_node(INSTALL, pkg, exe, env, [params]) for pkg, exe, _ in nodes]
    least, top, contact, tripped = [], 0.0, 0, False
    try:
        for _ in range(200):
            mon.spin(0.1)
            if status_of(mon, 'sensor_node')[0] is not None and status_of(mon, 'supervisor_node')[0] is not None:
                break
        set_speed(mon, TOP)
        for _ in range(int((TOP - START) / RATE * 10) + 150):
            mon.spin(0.1)
            v = status_of(mon, 'sensor_node')[2]
            if v.get('damping_factors'):
                least.append(min(json.loads(v['damping_factors'])[:MODES]))
                top = max(top, float(v['twin_speed_rpm']))
                contact = int(v['contact_samples'])
            tripped = tripped or status_of(mon, 'supervisor_node')[2].get('tripped') == 'True'
            if contact or top >= TOP - 1:
                break
        mon.spin(1.5)
        sup = status_of(mon, 'supervisor_node')
        inj = status_of(mon, 'injection_node')
    finally:
        for p in procs:
            stop_node(p)
        mon.close()
    return {'least': np.array(least), 'top': top, 'contact': contact, 'tripped': tripped, 'supervisor': sup,
            'injection': inj}


def test_supervisor_off_the_run_up_touches_down(tmp_path, domain_id):
    r = run_up(tmp_path, domain_id, 'off')
    assert r['contact'] > 0, r
    assert THRESHOLD_A * 0.97 < r['top'] < TOP, r['top']          # past the threshold, before the top speed
    assert not r['tripped']


def test_guard_keeps_the_run_up_bounded(tmp_path, domain_id):
    r = run_up(tmp_path, domain_id, 'guard')
    assert r['tripped'] and r['supervisor'][0] == 2, r['supervisor']    # ERROR on /diagnostics, held
    assert 'TRIPPED' in r['supervisor'][1]
    # it holds the injection: other commanders' topic commands are refused until reset
    assert r['injection'][2].get('held_by') == 'supervisor_node', r['injection']
    assert r['injection'][2].get('setpoints_pa') == '[101325, 400000, 101325, 400000]'    # strategy c
    assert r['contact'] == 0 and r['top'] >= TOP - 1, r
    assert r['least'][-1] > 0                                            # stable at the top speed


@pytest.fixture(scope='module')
def schedule_file(tmp_path_factory):
    from hgb_model.studies import Objective, schedule
    sch = schedule(Objective(count=MODES), np.arange(7500.0, 15001.0, 2500.0), (1, 2, 3, 4), hysteresis_rpm=250.0,
                   max_evaluations=6)
    path = tmp_path_factory.mktemp('schedule') / 'schedule.yaml'
    path.write_text(yaml.safe_dump({'schedule': sch}))
    return path


def test_schedule_alone_keeps_the_damping_above_its_margin(tmp_path, domain_id, schedule_file):
    r = run_up(tmp_path, domain_id, 'schedule', str(schedule_file))
    assert r['contact'] == 0 and r['top'] >= TOP - 1, r
    # once the first band is in force (the run starts without injection), the least damping
    # factor of the twin's modes stays above the margin all the way up
    settled = r['least'][20:]
    assert settled.size > 100 and settled.min() > SCHEDULE_MARGIN, (settled.min(), r['supervisor'])
    assert not r['tripped']
