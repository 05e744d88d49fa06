"""dashboard_node (``hgb-dashboard``): the rig's live view in a browser.

Subscribes to every stream of the graph (docs/interfaces.md) with its documented
QoS, keeps what the page shows in a bounded :class:`~hgb_dashboard.state.DashboardState`
and serves the page (Bokeh server) on 127.0.0.1:5006 by default:

    hgb-dashboard [--port PORT] [--host ADDRESS] [--operator] [--ros-args ...]
    ros2 run hgb_dashboard dashboard_node [--port PORT] [--host ADDRESS] [--operator] [--ros-args ...]

The page is read-only: it sends no command to the rig, unless started with
``--operator`` (the node is then ``operator_dashboard``) under the operator's enclave
(``--ros-args --enclave /hgb/operator``): then it offers a strategy for the injection and a speed for a simulated rig, each
logged (:mod:`hgb_dashboard.controls`).  ``--host`` opens it to the lab network (logged
as a warning; the WebSocket accepts that origin only).
``GET /state.json`` returns what the page shows (docs/dashboard.md).  The node's
own status is on /diagnostics; an input that stops is marked STALE on the page.
"""
from __future__ import annotations

import argparse
import ipaddress
import signal
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from sensor_msgs.msg import FluidPressure, JointState, PointCloud2
from std_msgs.msg import Float64MultiArray, String

from hgb_core import interfaces as itf
from hgb_core.cli_common import ROS_ARGS_HELP, Parser, UsageError, split_ros_args, stop_signals
from hgb_core.probe_codec import CodecError, decode_probe, stamp_ns_of, table_columns
from hgb_core.state import InjectionState, SensorReadiness, StateError, decode
from hgb_ros.common import OK, WARN, Param, Status, clip, declare, double_parameters, hold_working_set, qos

from .controls import OPERATOR_NODE, Controls, enclave_refusal
from .server import DEFAULT_HOST, DEFAULT_PORT, LOOPBACK, make_server
from .state import DashboardState, Limits

PARAMS_DOC = 'parameters: share/hgb_bringup/config and share/hgb_dashboard/config/dashboard_node.yaml'

PARAMS = (
    Param('port', 5006, 'TCP port of the page (--port wins)', 1, 65535),
    Param('host', '127.0.0.1', 'address the page listens on (--host wins); not loopback: open to that network'),
    Param('update_rate', 10.0, 'page updates per second (Hz)', 1.0, 30.0),
    Param('trace_s', 2.0, 'probe samples kept for traces, orbit and spectrum (s)', 0.5, 60.0),
    Param('spectrogram_s', 300.0, 'waterfall history (s)', 10.0, 3600.0),
    Param('probe_stale_s', 1.0, 'probe silence after which the page says STALE (s)', 0.1, 60.0),
    Param('guard_damping', 0.02, "supervisor's guard level until its status gives it (-)", 0.0, 1.0),
    Param('clearance', 0.0, "the bearing's radial clearance, drawn as a circle on the orbit (m; 0: no circle; "
                            "hgb-graph passes the rig bearing's)", 0.0, 1e-3),
)


class DashboardNode(Node):
    def __init__(self, operator: bool = False):
        super().__init__(OPERATOR_NODE if operator else 'dashboard_node')
        self.p = declare(self, PARAMS)
        self.status = Status(self, 'hgb_dashboard: dashboard_node')
        p = self.p
        # before the subscriptions: latched messages arrive as soon as they exist
        self.state = DashboardState(limits=Limits(probe_stale_s=p['probe_stale_s'], trace_s=p['trace_s'],
                                                  spectrogram_s=p['spectrogram_s']),
                                    guard_damping=p['guard_damping'])
        self.server = None
        self.bad = 0
        self.clearance_m = p['clearance'] or None
        if self.clearance_m is None:
            self.get_logger().info('no clearance circle on the orbit (parameter clearance is 0)')
        sub = self.create_subscription
        sub(PointCloud2, itf.PROBE.name, self.on_probe, qos(itf.PROBE, True))
        sub(JointState, itf.JOINT_STATE.name, self.on_joint, qos(itf.JOINT_STATE, True))
        sub(Float64MultiArray, itf.INJECTION_SETPOINT.name, self.on_setpoint, qos(itf.INJECTION_SETPOINT, True))
        sub(Float64MultiArray, itf.INJECTION_VOLTAGE.name, self.on_voltage, qos(itf.INJECTION_VOLTAGE, True))
        for k, s in enumerate(itf.ORIFICE_PRESSURE, start=1):
            sub(FluidPressure, s.name, lambda m, k=k: self._feed(self.state.set_pressure, k, m.fluid_pressure),
                qos(s, True))
        sub(PointCloud2, itf.MODEL_PREDICTION.name, lambda m: self.on_table('predicted', m),
            qos(itf.MODEL_PREDICTION, True))
        sub(PointCloud2, itf.IDENTIFIED_MODES.name, lambda m: self.on_table('identified', m),
            qos(itf.IDENTIFIED_MODES, True))
        sub(DiagnosticArray, itf.DIAGNOSTICS.name, self.on_diagnostics, qos(itf.DIAGNOSTICS, True))
        sub(String, itf.INJECTION_COMMAND.name,     # two arguments: rclpy passes the message's info
            lambda m, info: self._feed(self.state.set_command, m.data, sent_s=info['source_timestamp'] * 1e-9),
            qos(itf.INJECTION_COMMAND, True))
        sub(String, itf.INJECTION_STATE.name, self.on_injection_state, qos(itf.INJECTION_STATE, True))
        sub(String, itf.CAMPAIGN_STEP.name, lambda m: self._feed(self.state.set_campaign, m.data),
            qos(itf.CAMPAIGN_STEP, True))
        self.backend = ''
        sub(String, itf.SENSOR_READINESS.name, self.on_readiness, qos(itf.SENSOR_READINESS, True))
        self.controls = self._controls() if operator else None
        self.status.update(WARN, 'starting: page not served yet')
        self.create_timer(1.0, self.on_timer)

    def _controls(self) -> Controls:
        """The operator's controls: strategy commands on the injection's topic, the simulated
        rig's speed through sensor_node's parameter service (as hgb-campaign sets it)."""
        from rcl_interfaces.srv import SetParameters
        pub = self.create_publisher(String, itf.INJECTION_COMMAND.name, qos(itf.INJECTION_COMMAND))
        client = self.create_client(SetParameters, '/sensor_node/set_parameters')

        def request_speed(rpm: float, done) -> None:
            if not client.service_is_ready():
                done(False, 'sensor_node\'s parameter service is not there')
                return
            req = SetParameters.Request(parameters=double_parameters({'twin.ramp_rpm_per_s': 0.0,
                                                                       'sim.speed_rpm': rpm}))

            def answer(fut) -> None:
                try:
                    results = fut.result().results
                except Exception as exc:  # noqa: BLE001 - the service failed: say so on the page
                    done(False, f'{type(exc).__name__}: {clip(exc, 200)}')
                    return
                bad = [r.reason for r in results if not r.successful]
                done(not bad, '; '.join(bad))
            client.call_async(req).add_done_callback(answer)

        def refusal() -> str | None:
            return enclave_refusal(self.get_name(), self.get_namespace(),
                                   self.get_node_names_and_namespaces_with_enclaves())

        def log(line: str) -> None:
            self.get_logger().warning(line)
            self.status.values['last_operator_command'] = clip(line, 200)
        def publish(spec: str) -> bool:
            if pub.get_subscription_count() == 0:
                return False
            pub.publish(String(data=spec))
            return True
        controls = Controls(publish, request_speed, refusal,
                            lambda: self.backend, log)
        why = refusal()
        if why is None:
            self.get_logger().warning('operator controls on: the page may command the injection and the '
                                      'simulated rig\'s speed')
        else:
            self.get_logger().error(f'--operator: the controls stay off: {why}')
            self.status.problem('operator', WARN, f'operator controls off: {why}')
        return controls

    def on_readiness(self, msg: String) -> None:
        try:
            self.backend = decode(msg.data, SensorReadiness).backend
        except StateError as exc:
            self.failed(exc)

    def _feed(self, fn, *args, **kw) -> None:
        fn(*args, now=time.monotonic(), **kw)

    def failed(self, exc: Exception) -> None:
        self.bad += 1
        self.status.problem('input', WARN, f'input not shown: {type(exc).__name__}: {clip(exc, 200)}')

    def on_probe(self, msg: PointCloud2) -> None:
        try:
            b = decode_probe(msg)
        except CodecError as exc:
            self.failed(exc)
            return
        self._feed(self.state.add_probe, b.stamp_ns * 1e-9, b.fs, b.x, b.y, angle=b.angle)

    def on_joint(self, msg: JointState) -> None:
        v = itf.rotor_speed_rpm(msg)
        if v is not None:
            self._feed(self.state.set_speed, v)

    def on_setpoint(self, msg: Float64MultiArray) -> None:
        if len(msg.data) == itf.N_ORIFICES:
            self._feed(self.state.set_setpoints, list(msg.data))

    def on_voltage(self, msg: Float64MultiArray) -> None:
        if len(msg.data) == itf.N_ORIFICES:
            self._feed(self.state.set_voltages, list(msg.data))

    def on_table(self, kind: str, msg: PointCloud2) -> None:
        try:
            cols = table_columns(msg)
        except CodecError as exc:
            self.failed(exc)
            return
        self._feed(self.state.set_modes, kind, cols, stamp_ns_of(msg) * 1e-9)

    def on_injection_state(self, msg: String) -> None:
        try:
            st = decode(msg.data, InjectionState)
        except StateError as exc:
            self.failed(exc)
            return
        self._feed(self.state.set_injection_state, st)

    def on_diagnostics(self, msg: DiagnosticArray) -> None:
        for s in msg.status:
            level = int.from_bytes(s.level, 'little') if isinstance(s.level, bytes) else int(s.level)
            self._feed(self.state.set_diagnostics, s.name, level, s.message, {k.key: k.value for k in s.values})

    def serving(self, url: str, server) -> None:
        self.server = server
        self.status.update(OK, f'serving {url}', url=url)

    def on_timer(self) -> None:
        if self.server is None:
            return
        now = time.monotonic()
        sessions = len(self.server.get_sessions('/')) if hasattr(self.server, 'get_sessions') else -1
        stale = self.state.stale('probe', now)
        self.status.update(WARN if stale else OK, f'serving {self.status.values.get("url")}'
                           + ('; probe stream STALE' if stale else ''),
                           sessions=sessions, bad_inputs=self.bad)


def parse(argv) -> tuple[argparse.Namespace, list[str]]:
    """(our options, the ``--ros-args ...`` part for rclpy)."""
    own, ros = split_ros_args(argv)
    ap = Parser(prog='hgb-dashboard', description=__doc__.split('\n\n')[0], epilog=ROS_ARGS_HELP + ' ' + PARAMS_DOC)
    ap.add_argument('--port', type=int, default=None, help=f'TCP port of the page (default {DEFAULT_PORT})')
    ap.add_argument('--operator', action='store_true',
                    help='offer operator controls on the page (a strategy; a simulated rig\'s speed), each logged; '
                         'enabled only under the enclave /hgb/operator (--ros-args --enclave /hgb/operator)')
    ap.add_argument('--host', default=None,
                    help=f'address to listen on (default {DEFAULT_HOST}: this machine only); another '
                         'address opens the read-only page to that network')
    a = ap.parse_args(own)
    if a.port is not None and not 1 <= a.port <= 65535:
        raise UsageError(f'--port must be 1..65535, got {a.port}')
    if a.host is not None:
        check_address(a.host, '--host')
    return a, ros


def check_address(host: str, what: str) -> None:
    """An address to serve on: loopback's names, or one IP address of this machine (not
    0.0.0.0 or ::, every interface: the server answers only requests whose Host names the
    one address it serves)."""
    if host in LOOPBACK:
        return
    try:
        ip = ipaddress.ip_address(host)
    except ValueError:
        raise UsageError(f'{what} wants an IP address of this machine, got {host!r}') from None
    if ip.is_unspecified:
        raise UsageError(f'{what} {host}: every interface; give the one address the page is opened on (the '
                         'server answers only requests that name it)')


def main(argv=None) -> int:
    try:
        a, ros = parse(argv)
    except UsageError as exc:
        print(f'hgb-dashboard: error: {exc}', file=sys.stderr)
        return 2
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from tornado.ioloop import IOLoop

    try:
        rclpy.init(args=['hgb-dashboard', *ros], signal_handler_options=SignalHandlerOptions.NO)
        node = DashboardNode(operator=a.operator)
    except Exception as exc:  # noqa: BLE001 - bad --ros-args or parameters: one line, exit 2
        print(f'hgb-dashboard: error: {type(exc).__name__}: {" ".join(str(exc).split())[:300]}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    host = a.host or node.p['host']
    port = a.port or node.p['port']
    try:
        check_address(host, 'parameter host')
        if a.operator and host not in LOOPBACK:
            raise UsageError(f'--operator serves its controls on this machine only, not on {host}: from another '
                             'machine open them through an SSH tunnel (docs/dashboard.md)')
    except UsageError as exc:
        print(f'hgb-dashboard: error: {exc}', file=sys.stderr)
        node.destroy_node()
        rclpy.try_shutdown()
        return 2
    state = node.state
    url = f'http://[{host}]:{port}/' if ':' in host else f'http://{host}:{port}/'
    loop = IOLoop.current()
    hold_working_set()          # a page update's temporaries kept for the next: the RSS flat, not +-2 MB
    try:
        server = make_server(state, host, port, node.clearance_m, node.p['update_rate'], io_loop=loop,
                             controls=node.controls)
        server.start()
    except OSError as exc:
        node.get_logger().error(f'cannot serve the dashboard on {host}:{port}: {exc}')
        print(f'hgb-dashboard: error: cannot listen on {host}:{port}: {exc}', file=sys.stderr, flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
        return 2
    if host not in LOOPBACK:
        node.get_logger().warning(f'the dashboard is open to the network at {url} (read-only; WebSocket origin '
                                  f'{host}:{port} only): anyone who can reach it sees the rig')

    def on_signal(signum, frame):
        loop.add_callback_from_signal(loop.stop)
    # Ctrl-C, SIGTERM and SIGHUP (its terminal closed) stop it alike, after its cleanup (exit 0, as every node),
    # from before the address is printed: whoever read it may stop it at once
    previous = {s: signal.signal(s, on_signal) for s in stop_signals()}
    node.serving(url, server)
    print(f'dashboard at {url}', flush=True)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    stop = threading.Event()

    def spin():
        while rclpy.ok() and not stop.is_set():
            try:
                executor.spin_once(timeout_sec=0.1)
            except Exception as exc:  # noqa: BLE001 - a bad message must not stop the view
                node.failed(exc)
    thread = threading.Thread(target=spin, name='ros', daemon=True)
    thread.start()
    try:
        loop.start()
    finally:
        stop.set()
        thread.join(2.0)
        server.stop()
        node.destroy_node()
        rclpy.try_shutdown()
        for s, h in previous.items():
            signal.signal(s, h)
    return 0


if __name__ == '__main__':
    sys.exit(main())
