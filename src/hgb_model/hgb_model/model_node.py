"""model_node: the MRE model's predictions at the rig's current operating point,
and their comparison with the identified modes.

Follows the rotor speed (/hgb/rotor/joint_state) and the feed pressures: the
measured orifice pressures (/hgb/pressure/orifice_N) where they are published and
fresh and settled off their setpoints, the injection setpoints (/hgb/injection/setpoint)
elsewhere and while a valve is in transit (parameters ``use_measured_pressures``,
``settle_time``; /diagnostics' ``pressure_source`` says which); when the
operating point moves by more than the set
tolerances (or has settled for 1 s anywhere off the last prediction) it publishes
the gas bearing's K and D (/hgb/model/bearing_coefficients) and the rotor-bearing
modes (/hgb/model/prediction).  Each identified-modes
message (/hgb/identification/modes) is paired with the predicted mode of the
same whirl nearest in frequency and published on /hgb/comparison.
"""
from __future__ import annotations

import time

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import FluidPressure, JointState, PointCloud2
from std_msgs.msg import Float64MultiArray

from hgb_core import interfaces as itf
from hgb_core.feed import FeedPressures
from hgb_core.modal import measured_mode
from hgb_core.probe_codec import CodecError, make_cloud, stamp_ns_of, table_columns
from hgb_model import film_work
from hgb_ros.common import (
    ERROR,
    OK,
    WARN,
    Param,
    Status,
    declare,
    plot_message,
    qos,
    rclpy_types,
    run,
    trim_heap_periodically,
)

PARAMS = (
    Param('bearing_file', '', 'bearing YAML (empty: the rig bearing shipped with hgb_model)'),
    Param('grid', '72x24', 'finite-volume grid NTHETAxNZ of the Reynolds solver'),
    Param('injection_model', '', 'feed restrictor law: orifice, compressible or paper (empty: the bearing file\'s)'),
    Param('whirl_frequencies', [0.0, 100.0], 'whirl frequencies of the published K, D (Hz)'),
    Param('speed_tolerance', 100.0, 'speed change that triggers a new prediction (rpm)', 0.0, 1e4),
    Param('pressure_tolerance', 1000.0, 'setpoint change that triggers a new prediction (Pa)', 0.0, 1e6),
    Param('update_rate', 2.0, 'largest prediction rate (Hz)', 0.1, 20.0),
    Param('rotor_file', '', 'rotor YAML (empty: the rig rotor shipped with hgb_model)'),
    Param('mode_count', 4, 'rotor-bearing modes predicted', 1, 20),
    Param('use_measured_pressures', True, 'feed pressures: a measured orifice pressure (fresh: < measured_timeout) '
                                          'where it has settled off its setpoint by more than pressure_tolerance, '
                                          'the setpoint elsewhere and while a valve is in transit; false: setpoints '
                                          'only'),
    Param('measured_timeout', 1.0, 'a measured orifice pressure older than this is not used (s)', 0.1, 60.0),
    Param('settle_time', 1.0, 'a measured orifice pressure is used once its readings have stayed within '
                              'pressure_tolerance for this long (s)', 0.0, 60.0),
)


class ModelNode(Node):
    def __init__(self):
        super().__init__('model_node')
        self.p = declare(self, PARAMS)
        self.status = Status(self, 'hgb_model: model_node')
        self.types = rclpy_types()
        self.speed_rpm = None
        self.pressures = None
        self.last_point = None
        self.pub_coef = self.create_publisher(PointCloud2, itf.BEARING_COEFFICIENTS.name,
                                              qos(itf.BEARING_COEFFICIENTS))
        self.pub_pred = self.create_publisher(PointCloud2, itf.MODEL_PREDICTION.name, qos(itf.MODEL_PREDICTION))
        self.pub_cmp = self.create_publisher(PointCloud2, itf.COMPARISON.name, qos(itf.COMPARISON))
        self.pub_pred_plot = self.create_publisher(Float64MultiArray, itf.MODEL_PREDICTION_PLOT.name,
                                                   qos(itf.MODEL_PREDICTION_PLOT))
        self.pub_cmp_plot = self.create_publisher(Float64MultiArray, itf.COMPARISON_PLOT.name, qos(itf.COMPARISON_PLOT))
        self.create_subscription(PointCloud2, itf.IDENTIFIED_MODES.name, self.on_identified,
                                 qos(itf.IDENTIFIED_MODES, subscriber=True))
        self.predicted = None
        self._seen, self._seen_since = None, 0.0
        self.create_subscription(JointState, itf.JOINT_STATE.name, self.on_joint,
                                 qos(itf.JOINT_STATE, subscriber=True))
        self.create_subscription(Float64MultiArray, itf.INJECTION_SETPOINT.name, self.on_setpoint,
                                 qos(itf.INJECTION_SETPOINT, subscriber=True))
        self.feed_pressures = FeedPressures(itf.N_ORIFICES, self.p['pressure_tolerance'], self.p['measured_timeout'],
                                            self.p['settle_time'], self.p['use_measured_pressures'])
        for k, s in enumerate(itf.ORIFICE_PRESSURE):
            self.create_subscription(FluidPressure, s.name, lambda m, k=k: self.on_measured(k, m), qos(s, True))
        self.model = None
        try:
            from hgb_model.film import BearingModel
            from hgb_model.rotor import Predictor
            self.model = BearingModel.from_file(self.p['bearing_file'] or None, grid=self.p['grid'],
                                                injection_model=self.p['injection_model'] or None)
            self.predictor = Predictor(self.model, self.p['rotor_file'] or None)
        except Exception as exc:  # noqa: BLE001 - a bad file must not crash the node
            self.status.update(ERROR, f'bearing model not loaded: {exc}')
        else:
            self.status.update(OK, 'waiting for speed and setpoints')
        self.create_timer(1.0 / self.p['update_rate'], self.on_timer)
        trim_heap_periodically(self)             # the resident memory shows what the node holds

    def on_joint(self, msg: JointState) -> None:
        speed = itf.rotor_speed_rpm(msg)
        if speed is not None:
            self.speed_rpm = speed

    def on_setpoint(self, msg: Float64MultiArray) -> None:
        data = np.asarray(msg.data, float)
        if data.size == itf.N_ORIFICES and np.all(np.isfinite(data)):
            self.pressures = data

    def on_measured(self, k: int, msg: FluidPressure) -> None:
        self.feed_pressures.measure(k, msg.fluid_pressure, time.monotonic())

    def feed(self) -> tuple[np.ndarray | None, str]:
        """The feed pressures of the prediction (Pa absolute; None: no setpoint yet) and which
        they are (hgb_core.feed.FeedPressures: a measured pressure where the valve has settled
        off its setpoint, the setpoint elsewhere and while it is in transit)."""
        return self.feed_pressures.choose(self.pressures, time.monotonic())

    def on_timer(self) -> None:
        if self.model is None or self.speed_rpm is None:
            return
        feed, source = self.feed()
        self.status.values['pressure_source'] = source
        pressures = feed if feed is not None else np.full(itf.N_ORIFICES, 0.0)
        point = np.r_[self.speed_rpm, pressures]
        now = time.monotonic()
        if self._seen is None or np.any(point != self._seen):
            self._seen, self._seen_since = point, now         # the operating point moved
        if self.last_point is not None:
            d = np.abs(point - self.last_point)
            small = d[0] < self.p['speed_tolerance'] and np.all(d[1:] < self.p['pressure_tolerance'])
            # within tolerance: wait, unless the point has settled (1 s unchanged) somewhere
            # other than where the last prediction was made
            if small and (not np.any(d) or now - self._seen_since < 1.0):
                return
        t = time.perf_counter()
        try:
            result = self.predictor.bearing(self.speed_rpm, feed, self.p['whirl_frequencies'])
        except Exception as exc:  # noqa: BLE001 - keep running, report
            self.status.update(WARN, f'prediction failed at {self.speed_rpm:.0f} rpm: {exc}')
            self.last_point = point
            return
        self.last_point = point
        self.pub_coef.publish(make_cloud(self.types, coefficient_table(result), self.get_clock().now().nanoseconds,
                                         itf.FRAME_BEARING))
        try:
            modes = self.predictor.modes(self.speed_rpm, result.feed, self.p['mode_count'])
        except Exception as exc:  # noqa: BLE001 - keep running, report
            self.status.update(WARN, f'rotor modes failed at {self.speed_rpm:.0f} rpm: {exc}')
            return
        film_work.release_film_work(self.model)                     # the film's LUs: ~4.6 MB a problem
        self.predicted = modes
        table = prediction_table(modes)
        self.pub_pred.publish(make_cloud(self.types, table, self.get_clock().now().nanoseconds, itf.FRAME_BEARING))
        self.pub_pred_plot.publish(plot_message(table, itf.PREDICTION_COLUMNS))
        self.status.update(OK if result.converged else WARN,
                           'prediction published' if result.converged else 'Reynolds solve did not converge',
                           speed_rpm=self.speed_rpm, eccentricity_ratio=result.eccentricity_ratio,
                           kxx=result.coefficients[0].K[0, 0], kyy=result.coefficients[0].K[1, 1],
                           predicted_hz=[round(m.frequency_hz, 2) for m in modes],
                           seconds_per_prediction=time.perf_counter() - t)

    def on_identified(self, msg: PointCloud2) -> None:
        if not self.predicted:
            return
        try:
            ident = table_columns(msg)
            rows = compare(ident, self.predicted)
        except (CodecError, KeyError) as exc:
            self.status.update(WARN, f'identified modes ignored: {exc}')
            return
        self.pub_cmp.publish(make_cloud(self.types, rows, stamp_ns_of(msg), msg.header.frame_id))
        self.pub_cmp_plot.publish(plot_message(rows, itf.COMPARISON_COLUMNS))
        if rows['frequency_error']:
            self.status.values.update(frequency_error=[round(v, 4) for v in rows['frequency_error']])


def prediction_table(modes) -> dict[str, list[float]]:
    """Columns of /hgb/model/prediction: a row per mode."""
    return {'frequency_hz': [m.frequency_hz for m in modes],
            'damped_frequency_hz': [m.damped_frequency_hz for m in modes],
            'damping_factor': [m.damping_factor for m in modes],
            'whirl': [1.0 if m.whirl == 'forward' else -1.0 for m in modes]}


def compare(ident: dict, predicted) -> dict[str, list[float]]:
    """Each identified mode beside the predicted mode it stands for: the probes see its
    whirl, so the rule of hgb_core.modal.measured_mode is that whirl's (the nearest
    forward or backward mode; any whirl when none has it); errors relative to the
    measurement."""
    rows: dict[str, list[float]] = {k: [] for k in itf.COMPARISON_COLUMNS}
    for f, z, w in zip(ident['frequency_hz'], ident['damping_factor'], ident['whirl']):
        m = measured_mode(predicted, f, 'forward' if w > 0 else 'backward')
        rows['frequency_model_hz'].append(m.frequency_hz)
        rows['frequency_measured_hz'].append(float(f))
        rows['frequency_error'].append((m.frequency_hz - f) / f)
        rows['damping_model'].append(m.damping_factor)
        rows['damping_measured'].append(float(z))
        rows['damping_error'].append((m.damping_factor - z) / z if z else float('nan'))
        rows['whirl'].append(float(w))
    return rows


def coefficient_table(result) -> dict[str, list[float]]:
    """Columns of /hgb/model/bearing_coefficients: a row per whirl frequency."""
    cols = {k: [] for k in ('whirl_frequency_hz', 'kxx', 'kxy', 'kyx', 'kyy', 'dxx', 'dxy', 'dyx', 'dyy',
                            'ex', 'ey', 'speed_rpm', 'feed_1', 'feed_2', 'feed_3', 'feed_4')}
    for c in result.coefficients:
        cols['whirl_frequency_hz'].append(c.whirl_frequency_hz)
        for name, m in (('k', c.K), ('d', c.D)):
            for (i, j), suffix in zip(((0, 0), (0, 1), (1, 0), (1, 1)), ('xx', 'xy', 'yx', 'yy')):
                cols[name + suffix].append(float(m[i, j]))
        cols['ex'].append(float(result.eccentricity[0]))
        cols['ey'].append(float(result.eccentricity[1]))
        cols['speed_rpm'].append(result.speed_rpm)
        for k in range(4):
            cols[f'feed_{k + 1}'].append(float(result.feed[k]) if k < len(result.feed) else float('nan'))
    return cols


def main(args=None):
    raise SystemExit(run(ModelNode, args))


if __name__ == '__main__':
    main()
