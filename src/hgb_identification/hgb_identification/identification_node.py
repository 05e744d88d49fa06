"""identification_node: keeps a sliding window of the probe stream, checks its
continuity and reports on /diagnostics (window fill, lost and repeated samples,
sample rate, time per update).

The identification itself (modes on /hgb/identification/modes) is the
hgb_identification library's job; this node wires the stream to it.
"""
from __future__ import annotations

import time

from rclpy.node import Node
from sensor_msgs.msg import JointState, PointCloud2

from hgb_sensors import interfaces as itf
from hgb_sensors.probe_codec import CodecError, decode_probe
from hgb_sensors.ros_common import OK, WARN, Param, RateMeter, Status, declare, qos, run

from .window import SampleWindow

PARAMS = (
    Param('window', 4.0, 'length of the sliding window (s)', 0.5, 60.0),
    Param('update_rate', 1.0, 'identification updates per second (Hz)', 0.1, 20.0),
    Param('max_sample_rate', 20000.0, 'largest probe sample rate accepted (Hz)', 1000.0, 100000.0),
)


class IdentificationNode(Node):
    def __init__(self):
        super().__init__('identification_node')
        self.p = declare(self, PARAMS)
        self.status = Status(self, 'hgb_identification: identification_node')
        self.window = SampleWindow(self.p['window'], self.p['max_sample_rate'])
        self.speed_rad_s = None
        self.bad_messages = 0
        self.blocks = RateMeter()
        self.create_subscription(PointCloud2, itf.PROBE.name, self.on_probe, qos(itf.PROBE, subscriber=True))
        self.create_subscription(JointState, itf.JOINT_STATE.name, self.on_joint,
                                 qos(itf.JOINT_STATE, subscriber=True))
        self.create_timer(1.0 / self.p['update_rate'], self.on_update)
        self.status.update(OK, 'waiting for probe blocks', window_fill=0.0)

    def on_probe(self, msg: PointCloud2) -> None:
        try:
            block = decode_probe(msg)
        except CodecError as exc:
            self.bad_messages += 1
            self.status.update(WARN, f'probe message ignored: {exc}', bad_messages=self.bad_messages)
            return
        self.window.append(block)
        self.blocks.tick()

    def on_joint(self, msg: JointState) -> None:
        if itf.ROTOR_JOINT in msg.name:
            i = list(msg.name).index(itf.ROTOR_JOINT)
            if i < len(msg.velocity):
                self.speed_rad_s = float(msg.velocity[i])

    def on_update(self) -> None:
        t = time.perf_counter()
        x, _, _ = self.window.samples()
        c = self.window.continuity
        level = WARN if c.lost_samples or c.repeated_samples or self.bad_messages else OK
        msg = 'window filling' if self.window.fill < 1.0 else 'window full'
        if c.lost_samples:
            msg += f'; {c.lost_samples} samples lost in {len(c.gaps)} gaps'
        self.status.update(level, msg, window_fill=self.window.fill, window_samples=x.size,
                           sample_rate_hz=self.window.fs or 0.0, blocks_per_s=self.blocks.rate(),
                           lost_samples=c.lost_samples, repeated_samples=c.repeated_samples,
                           record_restarts=self.window.resets,
                           speed_rpm=(self.speed_rad_s or 0.0) * 60 / (2 * 3.141592653589793),
                           update_seconds=time.perf_counter() - t)


def main(args=None):
    raise SystemExit(run(IdentificationNode, args))


if __name__ == '__main__':
    main()
