"""identification_node: identifies the rotor's modes on a sliding window of the
probe stream and publishes them (/hgb/identification/modes, with uncertainty and
the window they come from) at ``update_rate``; reports window fill, lost and
repeated samples, harmonics excluded and time per update on /diagnostics.

The identification is :func:`hgb_identification.identify.identify` (SSI-cov);
the shaft phase for the harmonic removal comes from the encoder angle in the
probe blocks, else from the speed on /hgb/rotor/joint_state, else from the data.
A gap in the stream restarts the window: samples are never bridged.
"""
from __future__ import annotations

import time

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState, PointCloud2

from hgb_sensors import interfaces as itf
from hgb_sensors.probe_codec import CodecError, decode_probe, make_cloud, rclpy_types
from hgb_sensors.ros_common import OK, WARN, Param, RateMeter, Status, declare, qos, run

from .identify import IdentificationError, identify
from .window import SampleWindow

PARAMS = (
    Param('window', 8.0, 'length of the sliding window (s)', 0.5, 120.0),
    Param('min_window', 3.0, 'shortest window identified (s)', 0.2, 120.0),
    Param('update_rate', 1.0, 'identification updates per second (Hz)', 0.1, 20.0),
    Param('max_sample_rate', 20000.0, 'largest probe sample rate accepted (Hz)', 1000.0, 100000.0),
    Param('band_low', 20.0, 'lowest frequency of interest (Hz)', 1.0, 5000.0),
    Param('band_high', 400.0, 'highest frequency of interest (Hz)', 2.0, 10000.0),
    Param('max_order', 30, 'highest SSI model order', 4, 120),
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
        self.types = rclpy_types()
        self.pub_modes = self.create_publisher(PointCloud2, itf.IDENTIFIED_MODES.name, qos(itf.IDENTIFIED_MODES))
        self.create_timer(1.0 / self.p['update_rate'], self.on_update)
        self.last = None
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
        x, y, angle = self.window.samples()
        c = self.window.continuity
        fs = self.window.fs or 0.0
        level = WARN if c.lost_samples or c.repeated_samples or self.bad_messages else OK
        msg = 'window filling' if self.window.fill < 1.0 else 'window full'
        if c.lost_samples:
            msg += f'; {c.lost_samples} samples lost in {len(c.gaps)} gaps'
        excluded, n_modes = [], 0
        speed_rpm = None if self.speed_rad_s is None else abs(self.speed_rad_s) * 60 / (2 * np.pi)
        if fs and x.size >= self.p['min_window'] * fs:
            use_angle = angle if angle.size and not np.isnan(angle).any() else None
            try:
                res = identify(x, y, fs, speed_rpm, use_angle, 'ssi', (self.p['band_low'], self.p['band_high']),
                               max_order=self.p['max_order'])
            except IdentificationError as exc:
                level, msg = WARN, f'identification skipped: {exc}'
            else:
                self.last = res
                excluded, n_modes = res.excluded_harmonics_hz, len(res.modes)
                self.pub_modes.publish(make_cloud(self.types, modes_table(res.modes, x.size / fs),
                                                  self.window.end_stamp_ns, itf.FRAME_DISC))
                msg += f'; {n_modes} modes identified'
        self.status.update(level, msg, window_fill=self.window.fill, window_samples=x.size,
                           sample_rate_hz=fs, blocks_per_s=self.blocks.rate(),
                           lost_samples=c.lost_samples, repeated_samples=c.repeated_samples,
                           record_restarts=self.window.resets,
                           speed_rpm=speed_rpm or 0.0,
                           harmonics_excluded_hz=[round(h, 2) for h in excluded], modes=n_modes,
                           update_seconds=time.perf_counter() - t)


def modes_table(modes, window_s: float) -> dict[str, list[float]]:
    """Columns of /hgb/identification/modes: a row per mode."""
    return {'frequency_hz': [m.frequency_hz for m in modes],
            'damped_frequency_hz': [m.damped_frequency_hz for m in modes],
            'frequency_std_hz': [m.frequency_std_hz for m in modes],
            'damping_factor': [m.damping_factor for m in modes],
            'damping_std': [m.damping_std for m in modes],
            'whirl': [1.0 if m.whirl == 'forward' else -1.0 for m in modes],
            'window_s': [window_s] * len(modes)}


def main(args=None):
    raise SystemExit(run(IdentificationNode, args))


if __name__ == '__main__':
    main()
