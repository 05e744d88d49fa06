"""recorder_node and hgb-record: the graph recorded to a rosbag2 MCAP bag, for the
PyPI ROS that has no ``ros2 bag record`` (``ros2 run hgb_sensors recorder_node
--ros-args -p out:=DIR``).

Messages are taken serialized (``raw=True``: no decode, no re-encode) and written
with rosbags (:class:`hgb_core.bags.BagFiles`: Jazzy typestore,
``metadata.yaml``); each topic's connection is made at its first message with the
QoS its publishers offer, read from the graph, so that ``ros2 bag play``
reproduces them.  ``split_size_mb`` / ``split_duration`` start a new file of the
same bag; SIGINT and SIGTERM close the bag cleanly.  A bag cut short (power loss,
``kill -9``) is readable up to its last complete chunk by
:class:`hgb_core.bags.BagReader`, which reports what was lost.  The probe
stream's continuity is checked as it is recorded (``lost_probe_samples``).

    hgb-record --out DIR [--topics T1,T2] [--duration S] [--json]
"""
from __future__ import annotations

import argparse
import importlib
import signal
import time
from pathlib import Path

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import PointCloud2

from hgb_core import interfaces as itf
from hgb_core.bags import BagFiles
from hgb_core.cli_common import (
    ROS_ARGS_HELP,
    Parser,
    UsageError,
    end_progress,
    finite_type,
    guarded,
    json_text,
    progress_line,
    split_ros_args,
)
from hgb_core.probe_codec import CodecError, Continuity, decode_probe
from hgb_core.provenance import provenance
from hgb_ros.common import ERROR, OK, WARN, Param, Status, declare, own_context, qos, run

#: Probe blocks the recorder's subscription may queue (20 s at 10 kHz, 200/block).
PROBE_QUEUE = 1000

PARAMS = (
    Param('out', '', 'bag directory to write, new or empty (empty: hgb_YYYYmmdd_HHMMSS)', read_only=True),
    Param('topics', list(itf.RECORDED), 'topics to record', read_only=True),
    Param('split_size_mb', 0.0, 'start a new file of the bag after this many MB (0: never)', 0.0, 1e6,
          read_only=True),
    Param('split_duration', 0.0, 'start a new file of the bag after this many s (0: never)', 0.0, 1e6,
          read_only=True),
)


def offered_qos(node, topic: str):
    """The QoS the publishers of ``topic`` offer, as rosbags Qos records."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    def t(d):
        return QosTime(int(d.nanoseconds // 1_000_000_000), int(d.nanoseconds % 1_000_000_000))
    out = []
    for info in node.get_publishers_info_by_topic(topic):
        q = info.qos_profile
        out.append(Qos(QosHistory(int(q.history)), int(q.depth), QosReliability(int(q.reliability)),
                       QosDurability(int(q.durability)), t(q.deadline), t(q.lifespan),
                       QosLiveliness(int(q.liveliness)), t(q.liveliness_lease_duration),
                       bool(q.avoid_ros_namespace_conventions)))
    return out


def msg_class(msgtype: str):
    pkg, _, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


class RecorderNode(Node):
    def __init__(self, out: str | None = None, topics=None, context=None):
        super().__init__('recorder_node', context=context)
        self.p = declare(self, PARAMS)
        self.status = Status(self, 'hgb_sensors: recorder_node')
        out = out or self.p['out'] or f'hgb_{time.strftime("%Y%m%d_%H%M%S")}'
        topics = list(topics or self.p['topics'])
        streams = {s.name: s for s in itf.STREAMS}
        unknown = [t for t in topics if t not in streams]
        self.bag = BagFiles(out, int(self.p['split_size_mb'] * 1e6), self.p['split_duration'])
        self.continuity = Continuity()
        self.bad_probe = 0
        self.t0 = time.monotonic()
        for t in topics:
            if t not in streams:
                continue
            s = streams[t]
            self.bag.add_topic(t, s.msg_type)
            q = qos(s, subscriber=True)
            if s is itf.PROBE:
                q = QoSProfile(history=q.history, depth=PROBE_QUEUE, reliability=q.reliability,
                               durability=q.durability)
            self.create_subscription(msg_class(s.msg_type), t, self._callback(t), q, raw=True)
        msg = f'recording {len(topics) - len(unknown)} topics to {self.bag.path}'
        if unknown:
            self.status.problem('topics', WARN, f'unknown topics not recorded: {unknown}')
        self.status.update(OK, msg, bag=str(self.bag.path))
        self.create_timer(1.0, self._report)

    def _callback(self, topic):
        def cb(data: bytes):
            if topic not in self.bag.conns:
                self.bag.topics[topic] = (self.bag.topics[topic][0], tuple(offered_qos(self, topic)))
            self.bag.write(topic, self.get_clock().now().nanoseconds, data)
            if topic == itf.PROBE.name:
                try:
                    self.continuity.feed(decode_probe(deserialize_message(data, PointCloud2)))
                except CodecError:
                    self.bad_probe += 1
        return cb

    def _report(self):
        c = self.continuity
        if c.lost_samples:
            self.status.problem('lost', ERROR, f'{c.lost_samples} probe samples lost before the recorder')
        self.status.update(self.status.level, self.status.message, messages=sum(self.bag.counts.values()),
                           files=self.bag.k + 1, lost_probe_samples=c.lost_samples,
                           seconds=round(time.monotonic() - self.t0, 1))

    def close(self) -> None:
        self.bag.close()

    def summary(self) -> dict:
        return {'bag': str(self.bag.path), 'messages': dict(self.bag.counts),
                'lost_probe_samples': self.continuity.lost_samples, 'bad_probe_blocks': self.bad_probe,
                'files': list(self.bag.files), 'seconds': time.monotonic() - self.t0}


def main(args=None):
    """recorder_node: records until SIGINT/SIGTERM, then closes the bag."""
    raise SystemExit(run(RecorderNode, args, on_exit=lambda node: node.close()))


def record(out, topics=None, duration: float = 0.0, progress: bool = False, stop=None, ros_args=()) -> dict:
    """Record in this process (own rclpy context) for ``duration`` s (0: until SIGINT,
    SIGTERM or ``stop()`` is true); ``ros_args``: a ``--ros-args ...`` list (enclave,
    remaps); returns the summary."""
    halt = []
    ctx = own_context('hgb-record', ros_args, signal_handler_options=SignalHandlerOptions.NO)
    old = {s: signal.signal(s, lambda *_: halt.append(1)) for s in (signal.SIGINT, signal.SIGTERM)}
    node = None
    try:
        node = RecorderNode(out, topics, context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        t0, last = time.monotonic(), 0.0
        while not halt and (duration <= 0 or time.monotonic() - t0 < duration) and not (stop and stop()):
            ex.spin_once(timeout_sec=0.05)
            if progress and time.monotonic() - last >= 2.0:
                last = time.monotonic()
                progress_line(f'  {last - t0:6.1f} s, {sum(node.bag.counts.values())} messages')
    finally:
        summary = None
        if node is not None:
            node.close()
            summary = node.summary()
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        for s, h in old.items():
            signal.signal(s, h)
        end_progress()
    return summary


def cli(argv=None) -> int:
    """hgb-record: the recorder in this process, for --duration s or until Ctrl-C."""
    own, ros = split_ros_args(argv)

    def go() -> int:
        ap = Parser(prog='hgb-record', description=__doc__.split('\n\n')[0],
                    formatter_class=argparse.RawDescriptionHelpFormatter, epilog=ROS_ARGS_HELP)
        ap.add_argument('--out', required=True, metavar='DIR', help='bag directory (new)')
        ap.add_argument('--topics', metavar='T1,T2', help='topics (default: every topic of the graph)')
        ap.add_argument('--duration', type=finite_type('--duration', 0.0, 1e7), default=0.0, metavar='S',
                        help='seconds to record (default: until Ctrl-C)')
        ap.add_argument('--json', action='store_true')
        a = ap.parse_args(own)
        if Path(a.out).exists() and (not Path(a.out).is_dir() or any(Path(a.out).iterdir())):
            raise UsageError(f'--out {a.out} exists and is not an empty directory')
        if a.topics is None:
            topics = list(itf.RECORDED)
        else:
            topics = [t.strip() for t in a.topics.split(',') if t.strip()]
            if not topics:          # an empty list is not "every topic"
                raise UsageError(f'--topics {a.topics!r} names no topic (omit --topics to record every one)')
        known = {s.name for s in itf.STREAMS}
        bad = [t for t in topics if t not in known]
        if bad:
            raise UsageError(f'unknown topic(s) {", ".join(bad)} (known: {", ".join(sorted(known))})')
        summary = record(a.out, topics, a.duration, progress=not a.json, ros_args=ros)
        if a.json:
            summary['inputs'] = provenance('hgb-record', 'hgb_sensors', topics=topics, duration_s=a.duration)
            print(json_text(summary, indent=2))
        else:
            counts = ', '.join(f'{t} {n}' for t, n in summary['messages'].items() if n)
            print(f'recorded {summary["seconds"]:.1f} s to {summary["bag"]}: {counts or "no messages"}; '
                  f'{summary["lost_probe_samples"]} probe samples lost')
        return 0
    return guarded('hgb-record', go, (FileExistsError,))


if __name__ == '__main__':
    main()
