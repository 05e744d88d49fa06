"""The graph's interface constants: topic names, message types, units, frames, rates and QoS.

This module is the code's single source for what ``docs/interfaces.md`` documents
(a test checks that the two agree).  It is ROS-free: bag tools and offline code
import the names without rclpy; :mod:`hgb_ros.common` turns the QoS
classes into rclpy profiles.

QoS classes
-----------
``reliable``      RELIABLE, VOLATILE, KEEP_LAST(depth): streams that are recorded and
                  identified, where a lost message is lost data (probe blocks).
``best_effort``   BEST_EFFORT, VOLATILE: latest-value sensor states (speed, pressures).
                  Subscribers of these are best-effort too, so they match any publisher.
``latched``       RELIABLE, TRANSIENT_LOCAL, KEEP_LAST(1): slowly changing states a late
                  joiner must see at once (setpoints, predictions, identified modes).
                  A VOLATILE subscriber is compatible with it.
``diagnostics``   RELIABLE, VOLATILE, KEEP_LAST(10): ``/diagnostics`` as diagnostic_updater does.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

#: Number of injection orifices of the hybrid gas bearing (the paper, section 2.2).
N_ORIFICES = 4
#: Joint name of the rotor in ``sensor_msgs/JointState``.
ROTOR_JOINT = 'rotor'


def rotor_velocity(msg: Any) -> float | None:
    """The rotor's spin speed (rad/s, as published: + about z) from a JointState, or
    None when the message has no velocity for the rotor joint (any JointState type)."""
    names = list(msg.name)
    if ROTOR_JOINT not in names:
        return None
    i = names.index(ROTOR_JOINT)
    return float(msg.velocity[i]) if i < len(msg.velocity) else None


def rotor_speed_rpm(msg: Any) -> float | None:
    """The rotor's speed (rpm, >= 0) from a JointState; None when absent or not finite."""
    v = rotor_velocity(msg)
    if v is None or not math.isfinite(v):
        return None
    return abs(v) * 30 / math.pi
#: TF frames (REP-103: x horizontal, y vertical up, z along the shaft from the disc).
FRAME_DISC = 'disc_probes'
FRAME_BEARING = 'gas_bearing'


@dataclass(frozen=True)
class Stream:
    """One topic of the graph, as documented in docs/interfaces.md."""

    name: str
    msg_type: str
    qos: str
    depth: int
    units: str
    frame: str
    rate: str
    publishers: tuple[str, ...]
    subscribers: tuple[str, ...]


QOS_CLASSES = ('reliable', 'best_effort', 'latched', 'diagnostics')

PROBE = Stream(
    '/hgb/probe', 'sensor_msgs/msg/PointCloud2', 'reliable', 1000,
    'x, y: m; angle: rad; t: s after header.stamp; index: sample count',
    FRAME_DISC, '5-20 kHz in blocks of >= 100 samples (default 10 kHz, 200/block)',
    ('sensor_node',), ('identification_node', 'supervisor_node', 'recorder_node', 'dashboard_node'))
JOINT_STATE = Stream(
    '/hgb/rotor/joint_state', 'sensor_msgs/msg/JointState', 'best_effort', 10,
    'position: rad (encoder angle), velocity: rad/s (spin speed, + about z)',
    FRAME_BEARING, '50 Hz', ('sensor_node',), ('model_node', 'identification_node', 'supervisor_node',
                                                'recorder_node', 'dashboard_node'))
SUPPLY_PRESSURE = Stream(
    '/hgb/pressure/supply', 'sensor_msgs/msg/FluidPressure', 'best_effort', 10,
    'Pa, absolute', 'supply_line', '10 Hz', ('sensor_node',), ('recorder_node',))
ORIFICE_PRESSURE = tuple(
    Stream(f'/hgb/pressure/orifice_{k}', 'sensor_msgs/msg/FluidPressure', 'best_effort', 10,
           'Pa, absolute', f'orifice_{k}', '10 Hz', ('sensor_node',), ('recorder_node', 'dashboard_node', 'model_node'))
    for k in range(1, N_ORIFICES + 1))
INJECTION_COMMAND = Stream(
    '/hgb/injection/command', 'std_msgs/msg/String', 'reliable', 10,
    'strategy request, grammar in hgb_core.strategy (e.g. "b", "all@600000", '
    '"custom@400000,101325,400000,101325"; Pa absolute)',
    '', 'on demand', ('operator', 'campaign', 'supervisor_node'), ('injection_node', 'dashboard_node'))
INJECTION_SETPOINT = Stream(
    '/hgb/injection/setpoint', 'std_msgs/msg/Float64MultiArray', 'latched', 1,
    'per-orifice injection pressure setpoint, Pa absolute, orifices 1..4',
    '', 'on change and 1 Hz', ('injection_node',), ('sensor_node', 'model_node', 'dashboard_node'))
INJECTION_VOLTAGE = Stream(
    '/hgb/injection/voltage', 'std_msgs/msg/Float64MultiArray', 'latched', 1,
    'per-orifice piezo drive voltage written to the actuators, V, orifices 1..4',
    '', 'on change and 1 Hz', ('injection_node',), ('sensor_node', 'recorder_node', 'dashboard_node'))
INJECTION_STATE = Stream(
    '/hgb/injection/state', 'std_msgs/msg/String', 'latched', 1,
    'JSON object (hgb_core.state.InjectionState): lifecycle, strategy (in force; "none": safe), held_by ("": '
    'nobody), test_orifice (0: off), test_voltage (V), last_command, last_result ("", "accepted", "refused"), '
    'last_reason, last_command_time (s since the epoch), refused (count)',
    '', 'on change', ('injection_node',), ('recorder_node', 'dashboard_node', 'operator', 'campaign'))
MODEL_PREDICTION = Stream(
    '/hgb/model/prediction', 'sensor_msgs/msg/PointCloud2', 'latched', 1,
    'table, a row per mode: frequency_hz, damped_frequency_hz (Hz), damping_factor (-), '
    'whirl (+1 forward, -1 backward)',
    FRAME_BEARING, 'on change of speed or pressures, <= 2 Hz', ('model_node',), ('operator', 'recorder_node',
                                                                                 'dashboard_node'))
BEARING_COEFFICIENTS = Stream(
    '/hgb/model/bearing_coefficients', 'sensor_msgs/msg/PointCloud2', 'latched', 1,
    'table, a row per whirl frequency: whirl_frequency_hz (Hz), kxx..kyy (N/m), '
    'dxx..dyy (N s/m), ex, ey (m, journal centre), speed_rpm (rpm), feed_1..feed_4 (Pa, absolute)',
    FRAME_BEARING, 'on change of speed or pressures, <= 2 Hz', ('model_node',), ('operator',))
IDENTIFIED_MODES = Stream(
    '/hgb/identification/modes', 'sensor_msgs/msg/PointCloud2', 'latched', 1,
    'table, a row per mode: frequency_hz, damped_frequency_hz, frequency_std_hz (Hz), '
    'damping_factor, damping_std (-), whirl (+1/-1), window_s (s, window ending at stamp)',
    FRAME_DISC, '>= 1 Hz', ('identification_node',), ('model_node', 'supervisor_node', 'operator', 'dashboard_node'))
COMPARISON = Stream(
    '/hgb/comparison', 'sensor_msgs/msg/PointCloud2', 'latched', 1,
    'table, a row per identified mode: frequency_model_hz, frequency_measured_hz (Hz), '
    'frequency_error, damping_model, damping_measured, damping_error (-, relative to the measurement), '
    'whirl (+1/-1)',
    FRAME_DISC, 'with each identified update', ('model_node',), ('operator',))
SENSOR_READINESS = Stream(
    '/hgb/sensor/readiness', 'std_msgs/msg/String', 'latched', 1,
    'JSON object (hgb_core.state.SensorReadiness): backend, up_to_date (the signals are those of the present '
    'operating point), prefetched (a run-up\'s modes ready), prefetch_to_rpm (rpm; 0: none), points_pending',
    '', 'on change', ('sensor_node',), ('recorder_node', 'operator', 'campaign', 'dashboard_node'))
DIAGNOSTICS = Stream(
    '/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', 'diagnostics', 10,
    'status per node: level, message, key/values', '', '1 Hz',
    ('sensor_node', 'injection_node', 'model_node', 'identification_node', 'recorder_node', 'supervisor_node',
     'dashboard_node'),
    ('operator', 'dashboard_node'))

CAMPAIGN_STEP = Stream(
    '/hgb/campaign/step', 'std_msgs/msg/String', 'latched', 1,
    'JSON object: step (1..), label, event ("settling", "dwell", "done", "failed", "aborted"), speed_rpm or '
    'ramp {from, to, rpm_per_s} (rpm), pressures_pa (Pa, absolute), strategy, dwell_s (s)',
    '', 'at each step event', ('campaign',), ('recorder_node', 'operator', 'dashboard_node'))

#: Plottable copies of the mode tables: ``std_msgs/Float64MultiArray``, a row of :data:`PLOT_SLOTS`
#: mode slots (the lowest modes, by frequency; NaN where fewer were found) and its columns, laid out
#: row-major; ``layout.dim`` labels them ('mode', then the columns joined by spaces).  Foxglove's plot
#: panel and PlotJuggler plot ``data[k]`` over time with no plugin: k = slot * columns + column.
PLOT_SLOTS = 6
IDENTIFIED_PLOT_COLUMNS = ('frequency_hz', 'frequency_std_hz', 'damping_factor', 'damping_std', 'whirl')
#: The columns of the prediction and comparison tables (and of their plottable copies).
PREDICTION_COLUMNS = ('frequency_hz', 'damped_frequency_hz', 'damping_factor', 'whirl')
COMPARISON_COLUMNS = ('frequency_model_hz', 'frequency_measured_hz', 'frequency_error', 'damping_model',
                           'damping_measured', 'damping_error', 'whirl')


def _plot_units(columns: tuple[str, ...]) -> str:
    return (f'{PLOT_SLOTS} mode slots x ({", ".join(columns)}), row-major, NaN past the modes found '
            '(Hz, -; whirl +1/-1); data[slot * ' + str(len(columns)) + ' + column]')


IDENTIFIED_MODES_PLOT = Stream(
    '/hgb/identification/modes/plot', 'std_msgs/msg/Float64MultiArray', 'latched', 1,
    _plot_units(IDENTIFIED_PLOT_COLUMNS), '', 'with each identified update', ('identification_node',),
    ('operator', 'recorder_node'))
MODEL_PREDICTION_PLOT = Stream(
    '/hgb/model/prediction/plot', 'std_msgs/msg/Float64MultiArray', 'latched', 1,
    _plot_units(PREDICTION_COLUMNS), '', 'with each prediction', ('model_node',), ('operator', 'recorder_node'))
COMPARISON_PLOT = Stream(
    '/hgb/comparison/plot', 'std_msgs/msg/Float64MultiArray', 'latched', 1,
    _plot_units(COMPARISON_COLUMNS), '', 'with each comparison', ('model_node',), ('operator', 'recorder_node'))
#: The probes decimated for plotting: one ``geometry_msgs/PointStamped`` per output sample.
PROBE_DECIMATED = Stream(
    '/hgb/probe/decimated', 'geometry_msgs/msg/PointStamped', 'best_effort', 50,
    'x, y: m (the shaft\'s centre at the disc probes, low-passed at 0.4 x the output rate; stamp: the '
    'sample\'s time, the filter\'s delay taken off); z: 0', FRAME_DISC,
    'probe.decimated_rate (default 500 Hz; 0: off)', ('sensor_node',), ('operator', 'recorder_node'))
#: Each plottable topic and the columns of its rows.
PLOT_COLUMNS = {IDENTIFIED_MODES_PLOT.name: IDENTIFIED_PLOT_COLUMNS, MODEL_PREDICTION_PLOT.name: PREDICTION_COLUMNS,
                COMPARISON_PLOT.name: COMPARISON_COLUMNS}

STREAMS: tuple[Stream, ...] = (
    PROBE, PROBE_DECIMATED, JOINT_STATE, SUPPLY_PRESSURE, *ORIFICE_PRESSURE, INJECTION_COMMAND,
    INJECTION_SETPOINT, INJECTION_VOLTAGE, INJECTION_STATE, MODEL_PREDICTION, MODEL_PREDICTION_PLOT,
    BEARING_COEFFICIENTS, IDENTIFIED_MODES, IDENTIFIED_MODES_PLOT, COMPARISON, COMPARISON_PLOT, SENSOR_READINESS,
    CAMPAIGN_STEP, DIAGNOSTICS)
#: What the recorder records by default: every stream of the graph.
RECORDED = tuple(s.name for s in STREAMS)
