"""identification_node: identifies the rotor's modes on a sliding window of the
probe stream and publishes them (/hgb/identification/modes, with uncertainty and
the window they come from) at ``update_rate``; reports window fill, lost and
repeated samples, restarts of the source, harmonics excluded and time per update
on /diagnostics.

The identification is :func:`hgb_identification.identify.identify` (SSI-cov);
the shaft phase for the harmonic removal comes from the encoder angle in the
probe blocks, else from the speed on /hgb/rotor/joint_state (a non-finite speed
counts as unknown), else from the data.  A gap or a restart of the source starts
a new record: samples are never bridged.

Never stale or false modes as good: when no probe block came for ``stale_after``
seconds, when the window is clipped, out of range or flat-lined
(:mod:`hgb_identification.quality`), or when an update cannot identify, the
node publishes an empty modes table (the latched topic then says "no current
estimate") and WARNs naming the reason.  A window that is not one stationary
operating point WARNs naming the cause (:mod:`hgb_identification.stationarity`);
where the response grows or is unsteady it publishes only the growing modes its
SSI found (negative damping), never a damped one; a speed ramp's modes are
published (averages over the ramp: the supervisor's guard watches them fall).  Malformed blocks are dropped with a
WARN naming the problem; every WARN stays on /diagnostics for 10 s after it
was last seen.
"""
from __future__ import annotations

import time

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Float64MultiArray

from hgb_core import interfaces as itf
from hgb_core.probe_codec import CodecError, decode_probe, make_cloud
from hgb_ros.common import (
    OK,
    WARN,
    Param,
    RateMeter,
    Status,
    declare,
    hold_working_set,
    plot_message,
    qos,
    rclpy_types,
    run,
)

from .identify import IdentificationError, identify
from .quality import QualityLimits, check
from .window import SampleWindow

PARAMS = (
    Param('window', 8.0, 'length of the sliding window (s)', 0.5, 120.0),
    Param('min_window', 3.0, 'shortest window identified (s)', 0.2, 120.0),
    Param('update_rate', 1.0, 'identification updates per second (Hz)', 0.1, 20.0),
    Param('max_sample_rate', 20000.0, 'largest probe sample rate accepted (Hz)', 1000.0, 100000.0),
    Param('band_low', 20.0, 'lowest frequency of interest (Hz)', 1.0, 5000.0),
    Param('band_high', 400.0, 'highest frequency of interest (Hz)', 2.0, 10000.0),
    Param('max_order', 30, 'highest SSI model order', 4, 120),
    Param('min_sample_rate', 1000.0, 'smallest probe sample rate accepted (Hz)', 1.0, 100000.0),
    Param('stale_after', 1.0, 'no probe block for this long: modes withdrawn (s)', 0.05, 60.0),
    Param('startup_grace', 5.0, 'no probe block at all for this long after start: WARN (s)', 0.5, 600.0),
    Param('probe_min', -1e-3, 'lower end of the probe range, after offset removal (m)', -1.0, 1.0),
    Param('probe_max', 1e-3, 'upper end of the probe range, after offset removal (m)', -1.0, 1.0),
    Param('max_clipped_fraction', 0.001, 'largest share of samples at the range ends or rails', 0.0, 1.0),
    Param('max_stuck_fraction', 0.05, 'largest share of successive samples that repeat exactly', 0.0, 1.0),
)


class IdentificationNode(Node):
    def __init__(self):
        super().__init__('identification_node')
        self.p = declare(self, PARAMS)
        self.status = Status(self, 'hgb_identification: identification_node')
        self.window = SampleWindow(self.p['window'], self.p['max_sample_rate'])
        self.limits = QualityLimits(self.p['probe_min'], self.p['probe_max'], self.p['max_clipped_fraction'],
                                    self.p['max_stuck_fraction'])
        self.speed_rad_s = None
        self.bad_messages = 0
        self.last_block = None            # monotonic time of the last good block
        self.published = False            # modes of the current record are on the topic
        self.blocks = RateMeter()
        self.create_subscription(PointCloud2, itf.PROBE.name, self.on_probe, qos(itf.PROBE, subscriber=True))
        self.create_subscription(JointState, itf.JOINT_STATE.name, self.on_joint,
                                 qos(itf.JOINT_STATE, subscriber=True))
        self.types = rclpy_types()
        self.pub_modes = self.create_publisher(PointCloud2, itf.IDENTIFIED_MODES.name, qos(itf.IDENTIFIED_MODES))
        self.pub_plot = self.create_publisher(Float64MultiArray, itf.IDENTIFIED_MODES_PLOT.name,
                                              qos(itf.IDENTIFIED_MODES_PLOT))
        self.create_timer(1.0 / self.p['update_rate'], self.on_update)
        self.last = None
        self.started = time.monotonic()
        self.status.update(OK, 'waiting for probe blocks', window_fill=0.0)

    def _bad_block(self, why: str) -> None:
        self.bad_messages += 1
        self.status.problem('bad_block', WARN, f'probe block dropped: {why}')
        self.status.values['bad_messages'] = self.bad_messages

    def on_probe(self, msg: PointCloud2) -> None:
        try:
            block = decode_probe(msg)
        except CodecError as exc:
            self._bad_block(str(exc))
            return
        if not self.p['min_sample_rate'] <= block.fs <= self.p['max_sample_rate']:
            self._bad_block(f'sample rate {block.fs:.6g} Hz outside [{self.p["min_sample_rate"]:g}, '
                            f'{self.p["max_sample_rate"]:g}] Hz')
            return
        if not (np.all(np.isfinite(block.x)) and np.all(np.isfinite(block.y))):
            self._bad_block(f'non-finite x or y samples at index {block.first_index}; record restarted')
            self.window.continuity.expected_index = block.next_index
            self.window.clear()
            self.window.resets += 1
            return
        verdict = self.window.append(block)
        if verdict == 'restart':
            self.status.problem('restart', WARN, f'probe source restarted (index jumped to {block.first_index}); '
                                                 'new record')
        elif verdict == 'gap':
            self.status.problem('gap', WARN, f'{self.window.continuity.gaps[-1][1]} samples lost before index '
                                             f'{block.first_index}; new record')
        elif verdict in ('repeat', 'overlap'):
            self.status.problem('repeat', WARN, f'repeated samples dropped at index {block.first_index}')
        self.last_block = time.monotonic()
        self.blocks.tick()

    def on_joint(self, msg: JointState) -> None:
        v = itf.rotor_velocity(msg)
        if v is None:
            return
        if np.isfinite(v):
            self.speed_rad_s = v
        else:
            self.speed_rad_s = None
            self.status.problem('speed', WARN, f'speed on {itf.JOINT_STATE.name} is {v}: treated as unknown')

    def withdraw(self) -> None:
        """Publish an empty modes table: no current estimate (a latched topic must not
        keep offering modes that no longer describe the rotor)."""
        if self.published:
            self.publish_modes(modes_table([], 0.0), self.get_clock().now().nanoseconds)
            self.published = False

    def publish_modes(self, table: dict, stamp_ns: int) -> None:
        """The modes table and its plottable copy."""
        self.pub_modes.publish(make_cloud(self.types, table, stamp_ns, itf.FRAME_DISC))
        self.pub_plot.publish(plot_message(table, itf.IDENTIFIED_PLOT_COLUMNS))

    def on_update(self) -> None:
        t = time.perf_counter()
        c = self.window.continuity
        excluded, n_modes = [], 0
        speed_rpm = None if self.speed_rad_s is None else abs(self.speed_rad_s) * 60 / (2 * np.pi)
        silent = None if self.last_block is None else time.monotonic() - self.last_block
        level, msg = OK, ''
        if silent is None:
            waited = time.monotonic() - self.started
            if waited > self.p['startup_grace']:
                # no source ever: not "OK, waiting"; sensor_node's own diagnostics say why
                level, msg = WARN, (f'no probe block in {waited:.0f} s since start: is sensor_node running and '
                                    'publishing? (its /diagnostics say why not)')
            else:
                msg = 'waiting for probe blocks'
        elif silent > self.p['stale_after']:
            level, msg = WARN, f'no probe data for {silent:.1f} s: modes withdrawn'
            self.window.clear()
            self.withdraw()
        x, y, angle = self.window.samples()
        fs = self.window.fs or 0.0
        if level == OK and silent is not None:
            msg = 'window filling' if self.window.fill < 1.0 else 'window full'
            problems = check(x, y, self.limits) if fs and x.size >= self.p['min_window'] * fs else []
            if problems:
                level, msg = WARN, 'identification skipped: ' + '; '.join(problems)
                self.withdraw()
            elif fs and x.size >= self.p['min_window'] * fs:
                use_angle = angle if angle.size and not np.isnan(angle).any() else None
                try:
                    res = identify(x, y, fs, speed_rpm, use_angle, 'ssi', (self.p['band_low'], self.p['band_high']),
                                   max_order=self.p['max_order'])
                except (IdentificationError, np.linalg.LinAlgError, ValueError) as exc:
                    level, msg = WARN, f'identification skipped: {type(exc).__name__}: {exc}' \
                        if not isinstance(exc, IdentificationError) else f'identification skipped: {exc}'
                    self.withdraw()
                else:
                    self.last = res
                    excluded, n_modes = res.excluded_harmonics_hz, len(res.modes)
                    if res.modes:               # a non-stationary window keeps only its growing modes
                        self.publish_modes(modes_table(res.modes, x.size / fs), self.window.end_stamp_ns)
                        self.published = True
                    else:
                        self.withdraw()
                    msg += f'; {n_modes} modes identified'
                    if res.warnings:            # ramping, growing or unsteady: said; growing: no damped mode
                        level = WARN
                        msg += (f' ({len(res.refused)} damped refused)' if res.refused else '') + ': ' + \
                            '; '.join(res.warnings)
            else:
                self.withdraw()         # a new record is filling: the old one's modes are not current
        self.status.update(level, msg, window_fill=self.window.fill, window_samples=x.size,
                           sample_rate_hz=fs, blocks_per_s=self.blocks.rate(),
                           lost_samples=c.lost_samples, repeated_samples=c.repeated_samples,
                           source_restarts=c.restarts, record_restarts=self.window.resets,
                           bad_messages=self.bad_messages, speed_rpm=speed_rpm or 0.0,
                           speed_known=speed_rpm is not None,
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
    hold_working_set()          # an identification's temporaries kept for the next (RSS flat)
    raise SystemExit(run(IdentificationNode, args))


if __name__ == '__main__':
    main()
