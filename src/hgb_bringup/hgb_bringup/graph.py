"""hgb-graph: run the whole node graph from the colcon install tree for a bounded
time, watch it, stop it, and report (``make demo``; the graph tests).

The PyPI ROS has no ``ros2 launch``, so this runner starts the executables that
``ros2 run`` would start (``install/<pkg>/lib/<pkg>/<exe>``), with the parameter
files the launch file gives them.  The node list is read from
the launch file, ``share/hgb_bringup/launch/rig.launch.py`` (its ``NODES``), so the two
cannot drift apart.
DDS traffic stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) in
its own domain.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from hgb_core import interfaces as itf
from hgb_core.cli_common import ROS_ARGS_HELP, Parser, UsageError, finite_type, guarded, json_text, split_ros_args
from hgb_core.domains import claim as claim_domain
from hgb_core.provenance import path_record, provenance
from hgb_core.strategy import StrategyError, resolve
from hgb_ros.common import Param

from . import paths
from .graph_report import format_report, verdict
from .launching import executable, free_port, read_nodes, ros_env, start_node, stop_node, stop_nodes  # noqa: F401 - the runner's API

#: The longest wait for the graph to come up before its ``--duration`` starts (s): every
#: node's first status and a probe block (a loaded machine takes longer to start them).
STARTUP_S = 120.0

#: The graph runner's and the launch file's own settings: the ``hgb_graph`` section of a
#: graph parameter file (not a node; ros__parameters for the uniform file format).
GRAPH_PARAMS = (
    Param('discovery_range', 'LOCALHOST', 'DDS discovery range of the graph: LOCALHOST (the default: fail '
                                          'closed), SUBNET, OFF or SYSTEM_DEFAULT'),
    Param('static_peers', [''], 'ROS_STATIC_PEERS: hosts discovered even with a localhost range'),
)
DISCOVERY_RANGES = ('LOCALHOST', 'SUBNET', 'OFF', 'SYSTEM_DEFAULT')


def discovery(params_files=()) -> tuple[str, list[str], str]:
    """(range, static peers, what to log) from the ``hgb_graph`` sections of the graph's
    parameter files: LOCALHOST unless a file opts into a wider range, whatever the
    caller's environment says (fail closed)."""
    import yaml
    rng, peers, source = 'LOCALHOST', [], 'default'
    for f in params_files:
        try:
            data = yaml.safe_load(Path(f).read_text()) or {}
        except (OSError, yaml.YAMLError):
            continue
        sect = (data.get('hgb_graph') or {}).get('ros__parameters') or {} if isinstance(data, dict) else {}
        if 'discovery_range' in sect:
            rng, source = str(sect['discovery_range']).upper(), str(f)
        if 'static_peers' in sect:
            peers = [str(p) for p in sect['static_peers'] if str(p)]
    if rng not in DISCOVERY_RANGES:
        return 'LOCALHOST', [], f'discovery_range {rng!r} in {source} unknown: LOCALHOST (fail closed)'
    wider = rng != 'LOCALHOST'
    msg = (f'DDS discovery {rng} (opted in by {source}): the graph is reachable beyond this machine'
           if wider else 'DDS discovery LOCALHOST (default): only this machine can reach the graph')
    if peers:
        msg += f'; static peers {", ".join(peers)}'
    return rng, peers, msg


class Monitor:
    """In-process observer of the graph (its own rclpy context)."""

    def __init__(self, domain_id: int, ros_args=()):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from sensor_msgs.msg import PointCloud2
        from std_msgs.msg import Float64MultiArray, String

        from hgb_core.probe_codec import CodecError, Continuity, decode_probe, table_columns
        from hgb_core.state import InjectionState, SensorReadiness, StateError, decode
        from hgb_ros.common import own_context, qos
        self.rclpy = rclpy
        # ros_args: the tool's --ros-args (an enclave, remaps); the domain is the graph's
        self.ctx = own_context('hgb-monitor', ros_args, domain_id)
        self.node = rclpy.create_node('hgb_graph_monitor', context=self.ctx)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.status: dict[str, tuple[int, str, dict]] = {}
        self.continuity = Continuity()
        self.probe_blocks = 0
        self.bad_blocks = 0
        self.fs = None
        self.samples = []
        self.keep_samples = False
        self.tables: dict[str, dict] = {}
        self.setpoint = None
        #: the latched state topics, decoded (None until the first; a malformed one is counted)
        self.injection_state: InjectionState | None = None
        self.readiness: SensorReadiness | None = None
        self.bad_states = 0

        def on_diag(msg):
            for s in msg.status:
                self.status[s.name] = (int.from_bytes(s.level, 'little') if isinstance(s.level, bytes)
                                       else int(s.level), s.message, {k.key: k.value for k in s.values})

        def on_probe(msg):
            try:
                b = decode_probe(msg)
            except CodecError:
                self.bad_blocks += 1
                return
            self.continuity.feed(b)
            self.probe_blocks += 1
            self.fs = b.fs
            if self.keep_samples:
                self.samples.append(b)

        def table(name):
            return lambda msg: self.tables.__setitem__(name, {k: np.array(v) for k, v in table_columns(msg).items()})

        def state(attr, kind):
            def on_state(msg):
                try:
                    setattr(self, attr, decode(msg.data, kind))
                except StateError:
                    self.bad_states += 1
            return on_state

        n = self.node
        n.create_subscription(String, itf.INJECTION_STATE.name, state('injection_state', InjectionState),
                              qos(itf.INJECTION_STATE, True))
        n.create_subscription(String, itf.SENSOR_READINESS.name, state('readiness', SensorReadiness),
                              qos(itf.SENSOR_READINESS, True))
        n.create_subscription(DiagnosticArray, itf.DIAGNOSTICS.name, on_diag, qos(itf.DIAGNOSTICS, True))
        n.create_subscription(PointCloud2, itf.PROBE.name, on_probe, qos(itf.PROBE, True))
        for s in (itf.MODEL_PREDICTION, itf.BEARING_COEFFICIENTS, itf.IDENTIFIED_MODES, itf.COMPARISON):
            n.create_subscription(PointCloud2, s.name, table(s.name), qos(s, True))
        n.create_subscription(Float64MultiArray, itf.INJECTION_SETPOINT.name,
                              lambda m: setattr(self, 'setpoint', list(m.data)), qos(itf.INJECTION_SETPOINT, True))
        self.command_pub = n.create_publisher(String, itf.INJECTION_COMMAND.name, qos(itf.INJECTION_COMMAND))
        self._String = String

    def send_command(self, spec: str) -> None:
        self.command_pub.publish(self._String(data=spec))

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.05, max(end - time.monotonic(), 0.0)))

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.ctx)


def rig_clearance() -> float:
    """The rig bearing's radial clearance (m, its YAML in hgb_model): the dashboard's circle."""
    from hgb_model.film import Bearing
    return float(Bearing.from_file(None).clearance)


def domain_id(text: str) -> int:
    try:
        d = int(text)
    except ValueError:
        d = -1
    if not 0 <= d <= 232:
        raise argparse.ArgumentTypeError(f'--domain-id wants an integer 0..232, got {text!r}')
    return d


def port_number(text: str) -> int:
    try:
        p = int(text)
    except ValueError:
        p = 0
    if not 1 <= p <= 65535:
        raise argparse.ArgumentTypeError(f'--dashboard wants a TCP port 1..65535, got {text!r}')
    return p


def parse_command(text: str) -> tuple[float, str]:
    """SECONDS:STRATEGY, the strategy checked by the injection's own grammar before
    any node starts (hgb_core.strategy; the supply limit is the node's to check)."""
    t, sep, spec = text.partition(':')
    try:
        if not (sep and np.isfinite(float(t)) and float(t) >= 0):
            raise ValueError
    except ValueError:
        raise argparse.ArgumentTypeError(f'--command wants SECONDS:STRATEGY, got {text!r}') from None
    try:
        resolve(spec)
    except StrategyError as exc:
        raise argparse.ArgumentTypeError(f'--command {text!r}: {exc}') from None
    return float(t), spec


def main(argv=None) -> int:
    own, ros = split_ros_args(argv)
    return guarded('hgb-graph', lambda: _main(own, ros))


def _main(argv, ros_args=()) -> int:
    ap = Parser(prog='hgb-graph', description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                epilog=ROS_ARGS_HELP + ' They apply to the runner\'s own view of the graph, not to the nodes.')
    ap.add_argument('--params', default=str(paths.config('sim.yaml')),
                    help='graph parameter file (default: share/hgb_bringup/config/sim.yaml)')
    ap.add_argument('--duration', type=finite_type('--duration', 0.0, 86400.0), default=12.0,
                    help='seconds to watch the graph once it is up, every node reporting (default 12); '
                         '--command times count from then too')
    ap.add_argument('--install', default=str(paths.install_tree()), help='colcon install tree')
    ap.add_argument('--launch', default=str(paths.launch_file()),
                    help='launch file whose NODES are started')
    ap.add_argument('--domain-id', type=domain_id, default=None, metavar='0..232',
                    help='ROS domain (default: a free one of 101..232, claimed under a lock: '
                         'hgb_core.domains)')
    ap.add_argument('--command', type=parse_command, action='append', default=[],
                    metavar='SECONDS:STRATEGY', help='send an injection command at a time, e.g. 6:e')
    ap.add_argument('--out', '--log-dir', dest='log_dir', default=None, metavar='DIR',
                    help='write each node\'s output to DIR/<node>.log (--log-dir: its old name)')
    ap.add_argument('--tolerance', type=finite_type('--tolerance', 0.0, 1.0), default=0.05, metavar='FRAC',
                    help='largest model-vs-identified frequency error of a good run (default 0.05: 5%%)')
    ap.add_argument('--dashboard', type=port_number, nargs='?', const=0, default=None, metavar='PORT',
                    help='also start the live view (hgb_dashboard) on 127.0.0.1:PORT (default: a free port) and '
                         'print its address')
    ap.add_argument('--json', action='store_true', help='print the report as JSON')
    a = ap.parse_args(argv)
    for path, what in ((a.params, '--params'), (a.install, '--install'), (a.launch, '--launch')):
        if not Path(path).exists():
            raise UsageError(f'{what} {path} does not exist (run make setup first)')
    if not a.duration > 0:
        raise UsageError('--duration must be positive')
    domain = a.domain_id if a.domain_id is not None else claim_domain().domain    # held until the nodes exit
    report = run_graph(Path(a.install), read_nodes(Path(a.launch)), [a.params], a.duration, domain,
                       sorted(a.command), a.log_dir, progress=not a.json, tolerance=a.tolerance,
                       dashboard=a.dashboard, ros_args=ros_args)
    if a.json:
        report['inputs'] = provenance('hgb-graph', 'hgb_bringup', params=path_record(a.params),
                                      duration_s=a.duration, commands=[list(c) for c in sorted(a.command)],
                                      tolerance=a.tolerance)
        print(json_text(report, indent=2))
    else:
        print(format_report(report))
    return 0 if report['ok'] else 1


def run_graph(install: Path, nodes, params_files, duration: float, domain: int, commands=(),  # noqa: PLR0913 - keyword options of a public entry point, each documented
              log_dir=None, progress=False, tolerance: float = 0.05, dashboard: int | None = None,
              ros_args=()) -> dict:
    """Start the nodes, wait until the graph is up (every node's status on /diagnostics
    and a probe block, or a node at ERROR; at most :data:`STARTUP_S`), watch it for ``duration`` s from then
    (sending the timed commands, their times counted from then too), stop them; with
    ``dashboard`` (a port) the live view runs beside them (not part of the report)."""
    rng, peers, disc = discovery(params_files)
    env = ros_env(install, domain, discovery_range=rng, static_peers=peers)
    if progress:
        print(disc, flush=True)
    procs, logs, extra = {}, [], {}
    if log_dir:
        Path(log_dir).mkdir(parents=True, exist_ok=True)
    mon = Monitor(domain, ros_args)
    t0 = time.monotonic()
    running_setpoint, running_tables, running_status = None, {}, {}
    startup = 0.0
    try:
        for package, exe, _ in nodes:
            log = open(Path(log_dir) / f'{exe}.log', 'wb') if log_dir else None
            logs.append(log)
            procs[exe] = start_node(install, package, exe, env, params_files, log)
        if dashboard is not None:
            dashboard = dashboard or free_port()
            log = open(Path(log_dir) / 'dashboard_node.log', 'wb') if log_dir else None
            logs.append(log)
            extra['dashboard_node'] = start_node(install, 'hgb_dashboard', 'dashboard_node', env, params_files, log,
                                                 ['-p', f'port:={dashboard}', '-p', f'clearance:={rig_clearance()!r}'])
            print(f'dashboard at http://127.0.0.1:{dashboard}/ (open it in a browser while the graph runs)',
                  file=sys.stderr if not progress else sys.stdout, flush=True)
        def up():
            """Every node reported, and the probes stream (or a node is at ERROR: a graph
            that will not stream, which watching longer does not mend)."""
            reported = [v for k, v in mon.status.items() if any(k.endswith(exe) for exe in procs)]
            return len(reported) >= len(procs) and (mon.probe_blocks > 0 or any(v[0] >= 2 for v in reported))
        while not up() and time.monotonic() - t0 < STARTUP_S and all(p.poll() is None for p in procs.values()):
            mon.spin(0.1)
        startup = time.monotonic() - t0
        if progress:
            print(f'[{startup:5.1f} s] the graph is ' + ('up' if up() else f'not up after {startup:.0f} s') +
                  f'; watching it {duration:g} s', flush=True)
        t0 = time.monotonic()
        pending = list(commands)
        last_print = 0.0
        while (now := time.monotonic() - t0) < duration:
            while pending and pending[0][0] <= now:
                mon.send_command(pending.pop(0)[1])
            mon.spin(0.1)
            if progress and now - last_print >= 2.0:
                last_print = now
                print(f'[{now:5.1f} s] ' + progress_line(mon), flush=True)
        running_setpoint, running_tables = mon.setpoint, dict(mon.tables)
        running_status = dict(mon.status)
    finally:
        exits = stop_nodes({**procs, **extra})          # all at once: each its 10 s from the same start
        mon.spin(0.2)
        mon.close()
        for log in logs:
            if log:
                log.close()
    names = {exe: next((k for k in mon.status if k.endswith(exe)), None) for exe in procs}
    report = {
        'duration_s': duration, 'startup_s': round(startup, 3), 'domain_id': domain, 'discovery': {'range': rng, 'static_peers': peers,
                                                                  'message': disc},
        'nodes': {exe: {'exit_code': exits[exe][0], 'stop_seconds': round(exits[exe][1], 3),
                        'diagnostics': None if names[exe] is None else
                        {'level': mon.status[names[exe]][0], 'message': mon.status[names[exe]][1],
                         'values': mon.status[names[exe]][2]}}
                  for exe in procs},
        'probe': {'blocks': mon.probe_blocks, 'sample_rate_hz': mon.fs,
                  'lost_samples': mon.continuity.lost_samples,
                  'repeated_samples': mon.continuity.repeated_samples},
        'setpoint_pa': running_setpoint,
        'setpoint_after_stop_pa': mon.setpoint,
        # the tables as they were while the graph ran (stopping it changes them: the
        # injection's safe state reaches the model node)
        'tables': {k: {c: v.tolist() for c, v in t.items()} for k, t in running_tables.items()},
    }
    report['failures'] = verdict(report, {exe: running_status.get(names[exe]) for exe in procs}, tolerance)
    report['ok'] = not report['failures']
    return report


def progress_line(mon: Monitor) -> str:
    parts = [f'probe blocks {mon.probe_blocks}']
    if mon.continuity.lost_samples:
        parts.append(f'lost {mon.continuity.lost_samples}')
    for name, (_level, msg, _) in sorted(mon.status.items()):
        parts.append(f'{name.split(": ")[-1]}: {msg}')
    return ' | '.join(parts)




if __name__ == '__main__':
    raise SystemExit(main())
