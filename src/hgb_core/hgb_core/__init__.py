"""The ROS-free base of the hybrid gas bearing rig toolkit: what every package shares.

* :mod:`.interfaces`   the graph's topic names, message types, units, frames, rates and QoS classes
* :mod:`.probe_codec`  the probe block's PointCloud2 layout, encoded and decoded (rclpy or rosbags types)
* :mod:`.modal`        modal conventions: natural frequency, damping factor, whirl sense of an eigenvalue
* :mod:`.orders`       the 1X/2X vectors of one window of revolutions (the lab's phase-lag convention)
* :mod:`.setpoints`    per-orifice pressure checks
* :mod:`.strategy`     the injection strategy grammar (the paper's a-e and the patterns)
* :mod:`.schedule`     the injection schedule's bands (written by hgb-model, read by the supervisor)
* :mod:`.paper`        the paper's constants: levels, Table 2, Table 5, its citation
* :mod:`.cli_common`   the command-line guard (one line and exit code 2 on bad input)
* :mod:`.errors`       the base error type and one subclass per layer
* :mod:`.backend`      the sensor-backend protocol and its entry-point registry
* :mod:`.bags`         rosbag2 MCAP bags: read (damage tolerated and reported) and written

May import: numpy, yaml, and rosbags and mcap (bags are files, not ROS).  Never rclpy:
:mod:`hgb_ros` is its rclpy side.
"""
from .errors import CoreError, HgbError, IdentificationError, InjectionError, ModelError, SensorError

__all__ = ['CoreError', 'HgbError', 'IdentificationError', 'InjectionError', 'ModelError', 'SensorError']
