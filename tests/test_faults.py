"""Fault injection through the topics, against the installed executables: a source
that restarts, jumps, stops, clips, flat-lines or grows, malformed blocks, a NaN
speed; setpoints out of range; an injection node deactivated, terminated,
reconfigured or fed hostile commands.  Each node keeps running, says what is
wrong on /diagnostics (and keeps saying it), and never shows stale or unsafe
state as good."""
import signal

import numpy as np
import pytest
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
from paths import LAUNCH, SIM_PARAMS
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Float64MultiArray
from waits import EVENT_S, repeat_until, until

from hgb_bringup.graph import Monitor, read_nodes, ros_env, start_node, stop_node
from hgb_core import interfaces as itf
from hgb_core.probe_codec import ProbeBlock, encode_probe
from hgb_ros.common import qos, rclpy_types, setpoint_message
from hgb_sensors.simulator import Mode, RigSimulator

PACKAGES = {exe: pkg for pkg, exe, _ in read_nodes(LAUNCH)}
FS, BLOCK = 10000.0, 200
AMB = 101325.0
WARN, ERROR = 1, 2            # diagnostic levels as the monitor reads them


def status_of(mon, exe):
    return next((v for k, v in mon.status.items() if k.endswith(exe)), (None, '', {}))


class Source:
    """A probe source driven by the test: the simulated rig's signal, published as blocks
    (in bursts, faster than real time) with whatever index the test asks for."""

    def __init__(self, mon):
        self.mon = mon
        self.pub = mon.node.create_publisher(PointCloud2, itf.PROBE.name, qos(itf.PROBE))
        self.pub_joint = mon.node.create_publisher(JointState, itf.JOINT_STATE.name, qos(itf.JOINT_STATE))
        self.types = rclpy_types()
        self.sim = RigSimulator(FS, [Mode(120.0, 0.03, -1, 2e-6), Mode(130.0, 0.03, +1, 2e-6)],
                                noise_std=0.1e-6, encoder_counts=0, seed=3)
        self.index = 0
        assert until(mon, lambda: self.pub.get_subscription_count() > 0 and
                     self.pub_joint.get_subscription_count() > 0, 10), 'the node does not subscribe'

    def send(self, seconds, index=None, transform=None):
        if index is not None:
            self.index = index
        for k in range(int(seconds * FS / BLOCK)):
            x, y, _ = self.sim.step(BLOCK)
            if transform is not None:
                x, y = transform(x, y)
            b = ProbeBlock(stamp_ns=int(self.index * 1e9 / FS), fs=FS, first_index=self.index, x=x, y=y)
            self.pub.publish(encode_probe(b, self.types))
            self.index += BLOCK
            if k % 20 == 19:
                self.mon.spin(0.02)          # let the subscriber keep up: no overflow of its queue

    def raw(self, msg):
        self.pub.publish(msg)

    def speed(self, rad_s):
        m = JointState(name=[itf.ROTOR_JOINT], position=[0.0], velocity=[rad_s])
        self.pub_joint.publish(m)


def modes_rows(mon):
    t = mon.tables.get(itf.IDENTIFIED_MODES.name)
    return None if t is None else len(t['frequency_hz'])


@pytest.fixture
def graph(install_tree, domain_id):
    """Start one installed node with given parameter overrides; yields (start, mon)."""
    env = ros_env(install_tree, domain_id)
    mon = Monitor(domain_id)
    procs = []

    def start(exe, *overrides):
        extra = [a for o in overrides for a in ('-p', o)]
        p = start_node(install_tree, PACKAGES[exe], exe, env, [SIM_PARAMS], extra_args=extra)
        procs.append(p)
        assert until(mon, lambda: status_of(mon, exe)[0] is not None, 20), f'{exe}: no diagnostics'
        return p
    yield start, mon
    for p in procs:
        stop_node(p)
    mon.close()


def test_identification_node_survives_a_hostile_source(graph):
    start, mon = graph
    start('identification_node', 'window:=4.0', 'min_window:=3.0', 'stale_after:=1.0')
    src = Source(mon)
    exe = 'identification_node'

    def fresh_modes(timeout=EVENT_S):
        mon.tables.pop(itf.IDENTIFIED_MODES.name, None)
        return until(mon, lambda: (modes_rows(mon) or 0) > 0, timeout)

    # a good stream: modes, OK
    src.send(4.5)
    assert fresh_modes(), 'no modes from a good stream'
    # the source restarts (index back to 0): a new record, modes again, nothing "repeated"
    src.send(4.5, index=0)
    assert fresh_modes(), 'no modes after a source restart'
    assert until(mon, lambda: int(status_of(mon, exe)[2]['source_restarts']) == 1, 3)
    vals = status_of(mon, exe)[2]
    assert int(vals['repeated_samples']) == 0 and int(vals['lost_samples']) == 0
    # one block with a far-off index, then the stream continues: two resynchronisations, modes again
    src.send(BLOCK / FS, index=10**12)
    src.send(4.5, index=src.index - 10**12 + 45000)
    assert fresh_modes(), 'no modes after a far-off index'
    assert until(mon, lambda: int(status_of(mon, exe)[2]['source_restarts']) == 3, 3)
    assert int(status_of(mon, exe)[2]['repeated_samples']) == 0
    # a short overlap counts repeated samples, in samples
    src.send(0.1, index=src.index - 50)
    assert until(mon, lambda: int(status_of(mon, exe)[2].get('repeated_samples', 0)) == 50, 3)
    # the stream stops: the modes are withdrawn (an empty table), WARN says so
    assert until(mon, lambda: modes_rows(mon) == 0, 4), 'stale modes still offered after the stream stopped'
    assert until(mon, lambda: 'no probe data' in status_of(mon, exe)[1], 3)
    assert status_of(mon, exe)[0] == WARN

    # clipped probes (an amplifier at its rail) and a flat-lined one: skipped, WARN, no modes
    def clipped(x, y):
        r = 1.0e-6
        return np.clip(x, -r, r), np.clip(y, -r, r)
    src.send(4.5, transform=clipped)
    assert until(mon, lambda: 'clipped' in status_of(mon, exe)[1], 4), status_of(mon, exe)
    assert modes_rows(mon) == 0 and status_of(mon, exe)[0] == WARN
    src.send(4.5, transform=lambda x, y: (x, np.full_like(y, 3e-6)))
    assert until(mon, lambda: 'y probe is flat' in status_of(mon, exe)[1], 4), status_of(mon, exe)
    assert modes_rows(mon) == 0
    # out of the configured probe range
    src.send(4.5, transform=lambda x, y: (x + 2e-3, y))
    assert until(mon, lambda: 'out of range' in status_of(mon, exe)[1], 4), status_of(mon, exe)

    # a NaN speed is "speed unknown", not an error: modes still come
    src.speed(float('nan'))
    src.send(4.5)
    assert fresh_modes()
    level, msg, vals = status_of(mon, exe)
    assert level != ERROR and vals['speed_known'] == 'False' and 'treated as unknown' in msg

    # malformed blocks: each dropped with a WARN naming the problem; the node never errs
    good = ProbeBlock(0, FS, src.index, np.zeros(BLOCK), np.zeros(BLOCK))
    types = rclpy_types()
    bad_index = encode_probe(good, types)
    data = np.frombuffer(bytes(bad_index.data), '<f8').reshape(BLOCK, 5).copy()
    data[:, 4] = np.nan
    bad_index.data = data.tobytes()
    slow = encode_probe(ProbeBlock(0, 0.01, src.index, np.zeros(BLOCK), np.zeros(BLOCK)), types)
    past = encode_probe(good, types)
    past.fields[1].offset = 36
    for msg, text in ((bad_index, 'index'), (slow, 'sample rate'), (past, 'past point_step')):
        src.raw(msg)
        assert until(mon, lambda: text in status_of(mon, exe)[1], 3), (text, status_of(mon, exe))  # noqa: B023 - called at once, in the loop
        assert status_of(mon, exe)[0] == WARN
    src.send(4.5, index=src.index)
    assert fresh_modes(), 'no modes after malformed blocks'

    # a response growing at 0.6 1/s (the envelope of a whirl past its threshold): never a
    # damped mode; WARN names the cause, the table is withdrawn
    start_index = src.index

    def growing(x, y):
        g = np.exp(0.6 * (src.index - start_index) / FS)
        return g * x, g * y
    src.send(4.5, transform=growing)
    # WARN naming the growth, and the table withdrawn: the empty table comes on its own topic,
    # published before the status, but two topics' messages reach a subscriber in either order
    # (a loaded CI run saw the status first), so the two are waited for together
    def growing_and_withdrawn():
        level, msg, _ = status_of(mon, exe)
        return level == WARN and 'growing response' in msg and modes_rows(mon) == 0
    assert until(mon, growing_and_withdrawn, 6), (status_of(mon, exe), modes_rows(mon))


def _set(mon, node, name, value):
    cli = mon.node.create_client(SetParameters, f'/{node}/set_parameters')
    assert until(mon, cli.service_is_ready, 10)
    if isinstance(value, str):
        pv = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
    else:
        pv = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(value))
    fut = cli.call_async(SetParameters.Request(parameters=[Parameter(name=name, value=pv)]))
    assert until(mon, fut.done, 10)
    return fut.result().results[0]


def _transition(mon, transition_id):
    cli = mon.node.create_client(ChangeState, '/injection_node/change_state')
    assert until(mon, cli.service_is_ready, 10)
    fut = cli.call_async(ChangeState.Request(transition=Transition(id=transition_id)))
    assert until(mon, fut.done, 10)
    return fut.result().success


def test_injection_node_publishes_its_safe_state_and_guards_its_parameters(graph):
    start, mon = graph
    proc = start('injection_node')
    exe = 'injection_node'
    safe = [AMB] * 4
    e = [AMB, 800.5e3, AMB, 800.5e3]
    assert repeat_until(mon, lambda: mon.send_command('e'), lambda: mon.setpoint == pytest.approx(e), 10), \
        mon.setpoint
    # who changed what: the command, its result, the publishers of the command topic (by name
    # once discovery has told the node the monitor's; until then DDS says _NODE_NAME_UNKNOWN_:
    # the same command again, which changes nothing, until the audit names it)
    assert repeat_until(mon, lambda: mon.send_command('e'),
                        lambda: 'hgb_graph_monitor' in status_of(mon, exe)[2].get('command_publishers', ''), 60,
                        every=1.5), status_of(mon, exe)
    vals = status_of(mon, exe)[2]
    assert vals['last_command'] == 'e' and vals['last_command_result'] == 'accepted'
    # a lower supply limit than the strategy in force: refused, saying why; e stays driven
    r = _set(mon, exe, 'supply_pressure', 200000.0)
    assert not r.successful and 'strategy in force' in r.reason
    # read-only parameters are refused, not silently ignored
    r = _set(mon, exe, 'ambient_pressure', 90000.0)
    assert not r.successful
    # a live parameter applies: with a supply of 600 kPa, 800.5 kPa is refused
    mon.send_command('c')
    assert until(mon, lambda: mon.setpoint == pytest.approx([AMB, 400e3, AMB, 400e3]), 5)
    assert _set(mon, exe, 'supply_pressure', 600000.0).successful
    mon.send_command('e')
    assert until(mon, lambda: 'above the supply 600000' in status_of(mon, exe)[1], 3), status_of(mon, exe)
    mon.spin(0.5)
    assert mon.setpoint == pytest.approx([AMB, 400e3, AMB, 400e3])
    # a preset with a pressure names the problem; a huge command is echoed bounded, once
    mon.send_command('b@400000')
    assert until(mon, lambda: 'takes no pressure' in status_of(mon, exe)[1], 3), status_of(mon, exe)
    mon.send_command('x' * 100_000)
    assert until(mon, lambda: 'chars)' in status_of(mon, exe)[1], 3), status_of(mon, exe)
    level, msg, vals = status_of(mon, exe)
    assert len(msg) <= 400 and msg.count('xxxxxxxxxx') <= 6 and all(len(v) <= 400 for v in vals.values())
    # held: the WARN is still there two diagnostics later
    mon.spin(2.2)
    assert status_of(mon, exe)[0] == WARN
    # deactivate: the latched setpoint and the diagnostics say "safe"
    assert _transition(mon, Transition.TRANSITION_DEACTIVATE)
    assert until(mon, lambda: mon.setpoint == pytest.approx(safe), 3), mon.setpoint
    assert until(mon, lambda: status_of(mon, exe)[2].get('voltages_v') == '[0.0, 0.0, 0.0, 0.0]', 3)
    assert status_of(mon, exe)[2]['state'] == 'inactive'
    mon.send_command('e')
    assert until(mon, lambda: 'not active' in status_of(mon, exe)[1], 3)
    assert mon.setpoint == pytest.approx(safe)
    # a late joiner gets the safe setpoint, not the last strategy
    late = Monitor(mon.ctx.get_domain_id())
    try:
        assert until(late, lambda: late.setpoint == pytest.approx(safe), 5)
    finally:
        late.close()
    # active again, e, then SIGTERM: the safe setpoint goes out before the node exits
    assert _transition(mon, Transition.TRANSITION_ACTIVATE)
    assert _set(mon, exe, 'supply_pressure', 851325.0).successful
    mon.send_command('e')
    assert until(mon, lambda: mon.setpoint == pytest.approx(e), 5)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(5) == 0
    mon.spin(0.5)
    assert mon.setpoint == pytest.approx(safe)
    assert status_of(mon, exe)[1].startswith('stopped: actuators safe')


def test_injection_node_safe_on_sigint(graph):
    start, mon = graph
    proc = start('injection_node')
    assert repeat_until(mon, lambda: mon.send_command('d'), lambda: mon.setpoint == pytest.approx([800.5e3] * 4), 10)
    # SIGINT, and again every 20 ms until it has exited (a terminal's Ctrl-C reaches the
    # node and its launcher, which signals it too): one lands in its teardown, still exit 0
    proc.send_signal(signal.SIGINT)
    while proc.poll() is None:
        mon.spin(0.02)
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    assert proc.returncode == 0
    mon.spin(0.5)
    assert mon.setpoint == pytest.approx([AMB] * 4)


def test_sensor_node_refuses_setpoints_out_of_range(graph):
    start, mon = graph
    start('sensor_node')
    exe = 'sensor_node'
    pub = mon.node.create_publisher(Float64MultiArray, itf.INJECTION_SETPOINT.name, qos(itf.INJECTION_SETPOINT))
    good = [AMB, 400e3, AMB, 400e3]
    assert repeat_until(mon, lambda: pub.publish(setpoint_message(good)),
                        lambda: status_of(mon, exe)[2].get('setpoint_pa') == str([round(v) for v in good]), 10)
    for bad, text in (([-1e6] * 4, 'below ambient'), ([1e12] * 4, 'above the supply'),
                      ([float('nan')] * 4, 'not a finite number')):
        pub.publish(setpoint_message(bad))
        assert until(mon, lambda: text in status_of(mon, exe)[1], 3), (text, status_of(mon, exe))  # noqa: B023 - called at once, in the loop
        assert status_of(mon, exe)[0] == WARN
        assert status_of(mon, exe)[2]['setpoint_pa'] == str([round(v) for v in good])
    # the WARN lasts: still there 3 s later, through three routine status updates
    mon.spin(3.0)
    level, msg, _ = status_of(mon, exe)
    assert level == WARN and 'not a finite number' in msg
    assert int(status_of(mon, exe)[2]['bad_setpoints']) == 3


def test_model_node_refuses_an_unbounded_grid_and_stays_up(graph):
    start, mon = graph
    proc = start('model_node', 'grid:=3000x1000')
    assert until(mon, lambda: 'limit of' in status_of(mon, 'model_node')[1], 5), status_of(mon, 'model_node')
    assert status_of(mon, 'model_node')[0] == ERROR
    mon.spin(1.0)
    assert proc.poll() is None, 'model_node exited on a bad grid'


def test_model_node_predicts_at_the_measured_pressures_where_published(graph):
    """Setpoints of b (400 kPa at every orifice); transducers at orifices 2 and 4 only.
    Reading 600 kPa (a valve far off its setpoint): the prediction's feed is 400, 600,
    400, 600 kPa and /diagnostics say so; reading 400.5 kPa (within pressure_tolerance):
    the setpoints, noise-free; transducers silent: the setpoints within the timeout."""
    from sensor_msgs.msg import FluidPressure
    start, mon = graph
    start('model_node', 'grid:=36x12', 'measured_timeout:=1.0')
    n = mon.node
    pub_sp = n.create_publisher(Float64MultiArray, itf.INJECTION_SETPOINT.name, qos(itf.INJECTION_SETPOINT))
    pub_j = n.create_publisher(JointState, itf.JOINT_STATE.name, qos(itf.JOINT_STATE))
    pub_p = [n.create_publisher(FluidPressure, itf.ORIFICE_PRESSURE[k - 1].name, qos(itf.ORIFICE_PRESSURE[k - 1]))
             for k in (2, 4)]
    reading = [6e5]

    def feed():
        t = mon.tables.get(itf.BEARING_COEFFICIENTS.name)
        return None if t is None else [float(t[f'feed_{k}'][0]) for k in range(1, 5)]

    def source():
        return status_of(mon, 'model_node')[2].get('pressure_source', '')

    def send():
        pub_sp.publish(setpoint_message([4e5] * 4))
        pub_j.publish(JointState(name=[itf.ROTOR_JOINT], position=[0.0], velocity=[2 * np.pi * 4000 / 60]))
        for p in pub_p:
            if reading[0] is not None:
                p.publish(FluidPressure(fluid_pressure=reading[0]))
    assert repeat_until(mon, send, lambda: feed() == [4e5, 6e5, 4e5, 6e5], 30, every=0.2), feed()
    assert repeat_until(mon, send, lambda: source() == 'measured at orifice(s) 2,4; off the setpoint at 2,4, used '
                        'there; setpoints elsewhere', 3, every=0.2), source()
    reading[0] = 4e5 + 500.0
    assert repeat_until(mon, send, lambda: feed() == [4e5] * 4, 10, every=0.2), feed()
    assert repeat_until(mon, send, lambda: source() == 'measured at orifice(s) 2,4: on the setpoints; setpoints '
                        'elsewhere', 3, every=0.2), source()
    reading[0] = None
    assert repeat_until(mon, send, lambda: source() == 'setpoints', 4, every=0.2), source()


def test_twin_past_its_threshold_touches_down_and_says_so(graph):
    """The twin at 13000 rpm without injection (above the strategy-a threshold): the
    forward mode grows until the journal touches down; ERROR on /diagnostics, the
    probe stream goes on, finite."""
    start, mon = graph
    mon.keep_samples = True
    start('sensor_node', 'backend:=twin', 'sim.speed_rpm:=13000.0', 'twin.forcing:=0.05')
    exe = 'sensor_node'
    assert until(mon, lambda: 'touchdown' in status_of(mon, exe)[1], 30), status_of(mon, exe)
    level, msg, vals = status_of(mon, exe)
    assert level == ERROR and int(vals['contact_samples']) > 0
    assert float(vals['max_orbit_um']) < 1.2 * float(vals['clearance_um'])
    n = mon.probe_blocks
    mon.spin(1.0)
    assert mon.probe_blocks > n + 20 and mon.continuity.lost_samples == 0
    assert all(np.all(np.isfinite(b.x)) for b in mon.samples[-50:])


def test_sensor_node_catches_up_a_stall_inside_its_buffer_and_says_a_longer_one(graph):
    """The simulated acquisition as a DAQ with a buffer of sim.buffer_s: the node stopped
    (SIGSTOP, as a loaded machine stalls it) for 3 s of its 4 s buffer serves every sample
    it owes, in order, once it runs again, and a subscriber gets them all (300 blocks of
    100 at once: more than a probe history of 200 held, which lost 15600 samples of a 6 s
    stall at 200 a block); stopped for 7 s, it skips what overflowed, the monitor sees
    exactly that gap in index, and /diagnostics says it (ERROR)."""
    start, mon = graph
    exe = 'sensor_node'
    proc = start(exe, 'sim.buffer_s:=4.0', 'block_size:=100')
    assert until(mon, lambda: mon.probe_blocks > 20)

    def stall(seconds):
        proc.send_signal(signal.SIGSTOP)
        mon.spin(seconds)                      # the stimulus: the node stopped this long
        proc.send_signal(signal.SIGCONT)
        n = mon.probe_blocks
        assert until(mon, lambda: mon.probe_blocks > n + 100)
    stall(3.0)
    assert mon.continuity.lost_samples == 0
    assert until(mon, lambda: status_of(mon, exe)[2].get('skipped_samples') == '0')
    stall(7.0)
    lost = mon.continuity.lost_samples
    assert lost > 2.0 * FS
    assert until(mon, lambda: 'samples skipped' in status_of(mon, exe)[1]), status_of(mon, exe)
    level, msg, vals = status_of(mon, exe)
    assert level == ERROR and int(vals['skipped_samples']) == lost, (msg, vals)


@pytest.mark.parametrize('exe, overrides, text', [
    ('sensor_node', ['backend:=daqmx'], 'Could not find an installation of NI-DAQmx'),
    ('injection_node', ['driver:=daqmx'], 'Could not find an installation of NI-DAQmx'),
], ids=['sensor_node', 'injection_node'])
def test_daqmx_backends_without_nis_driver_say_so_and_stay_up(graph, exe, overrides, text):
    """On a machine without NI-DAQmx (CI) the hardware backends report ERROR in one line,
    publish nothing, and the node keeps running."""
    start, mon = graph
    proc = start(exe, *overrides)
    assert until(mon, lambda: text in status_of(mon, exe)[1], 10), status_of(mon, exe)
    level, msg, _ = status_of(mon, exe)
    assert level == ERROR and '\n' not in msg
    mon.spin(1.5)
    assert proc.poll() is None and mon.probe_blocks == 0


def test_injection_held_by_a_commander_refuses_topic_commands(graph):
    """While a supervisor holds the injection (hold_by), commands on the topic are refused
    and audited; the holder drives the strategy parameter; released, commands work again."""
    start, mon = graph
    start('injection_node')
    exe = 'injection_node'
    assert repeat_until(mon, lambda: mon.send_command('c'),
                        lambda: mon.setpoint == pytest.approx([AMB, 400e3, AMB, 400e3]), 10)
    assert _set(mon, exe, 'hold_by', 'supervisor_node').successful
    assert _set(mon, exe, 'strategy', 'b').successful                    # the holder's command
    assert until(mon, lambda: mon.setpoint == pytest.approx([400e3] * 4), 5)
    mon.send_command('e')
    assert until(mon, lambda: 'held by supervisor_node' in status_of(mon, exe)[1], 3), status_of(mon, exe)
    mon.spin(0.5)
    assert mon.setpoint == pytest.approx([400e3] * 4)
    assert until(mon, lambda: status_of(mon, exe)[2].get('last_command_result') == 'refused', 3)
    assert status_of(mon, exe)[2]['held_by'] == 'supervisor_node'
    assert _set(mon, exe, 'hold_by', '').successful
    assert repeat_until(mon, lambda: mon.send_command('e'),
                        lambda: mon.setpoint == pytest.approx([AMB, 800.5e3, AMB, 800.5e3]), 10)
