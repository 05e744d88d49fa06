"""sensor_node: publishes the probe blocks, the rotor's speed and angle and the
supply and orifice pressures (docs/interfaces.md).

Backends (parameter ``backend``):
``sim``       the simulated rig of :mod:`hgb_sensors.simulator`: modes whose frequency and
              damping follow the injection setpoints through a measured table, unbalance,
              noise, optional impacts.  Used in CI and ``make demo``.
``hardware``  the rig's DAQ.  No driver ships (the seed does not name the acquisition
              hardware); the node then reports ERROR on /diagnostics and publishes nothing.
"""
from __future__ import annotations

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import FluidPressure, JointState, PointCloud2
from std_msgs.msg import Float64MultiArray, Header

from . import interfaces as itf
from .probe_codec import ProbeBlock, encode_probe, rclpy_types
from .ros_common import ERROR, OK, WARN, Param, RateMeter, Status, declare, qos, run
from .setpoints import PressureError, check_pressures
from .simulator import Mode, ModeTable, PressureLag, RigSimulator

AMBIENT = 101325.0
PARAMS = (
    Param('backend', 'sim', 'signal source: "sim" (simulated rig) or "hardware" (rig DAQ)'),
    Param('sample_rate', 10000.0, 'probe sample rate (Hz)', 5000.0, 20000.0),
    Param('block_size', 200, 'samples per probe message', 100, 5000),
    Param('frame_id', itf.FRAME_DISC, 'frame of the probe blocks'),
    Param('ambient_pressure', AMBIENT, 'ambient pressure (Pa, absolute)', 50e3, 120e3),
    Param('sim.speed_rpm', 4000.0, 'simulated rotor speed (rpm)', 0.0, 30000.0),
    Param('sim.supply_pressure', 851325.0, 'simulated supply pressure (Pa, absolute)', 101325.0, 1.2e6),
    Param('sim.noise_std', 0.2e-6, 'probe noise, each channel (m rms)', 0.0, 1e-4),
    Param('sim.mode_amplitude', 2.0e-6, 'ambient modal response, each mode (m rms)', 0.0, 1e-3),
    Param('sim.unbalance_1x', 6.0e-6, 'synchronous 1x response amplitude (m)', 0.0, 1e-3),
    Param('sim.unbalance_2x', 1.0e-6, 'synchronous 2x response amplitude (m)', 0.0, 1e-3),
    Param('sim.backward_split', 0.04, 'backward mode frequency below forward (fraction)', 0.0, 0.5),
    Param('sim.encoder_counts', 1024, 'encoder counts per revolution (0: no encoder)', 0, 1 << 20),
    Param('sim.pressure_tau', 0.05, 'orifice pressure time constant (s)', 0.0, 10.0),
    Param('sim.impact_period', 0.0, 'seconds between simulated impacts (0: none)', 0.0, 3600.0),
    Param('sim.impact_amplitude', 20e-6, 'impact displacement jump (m)', 0.0, 1e-3),
    Param('sim.seed', 1, 'random seed of the simulated rig', 0, 2**31 - 1),
    Param('sim.table_pressure', [400e3, 400e3, 400e3, 600e3, 600e3, 600e3, 800.5e3, 800.5e3, 800.5e3],
          'mode table: injection pressure of each row (Pa, absolute)'),
    Param('sim.table_speed', [2000.0, 4000.0, 6000.0] * 3, 'mode table: speed of each row (rpm)'),
    Param('sim.table_frequency', [111.9, 114.0, 116.6, 128.4, 131.3, 132.1, 136.6, 137.5, 138.1],
          'mode table: natural frequency (Hz)'),
    Param('sim.table_damping', [0.12, 0.11, 0.11, 0.03, 0.03, 0.03, 0.02, 0.02, 0.02],
          'mode table: damping factor (-)'),
)


class SensorNode(Node):
    def __init__(self):
        super().__init__('sensor_node')
        self.p = declare(self, PARAMS)
        self.status = Status(self, 'hgb_sensors: sensor_node')
        self.types = rclpy_types()
        self.pub_probe = self.create_publisher(PointCloud2, itf.PROBE.name, qos(itf.PROBE))
        self.pub_joint = self.create_publisher(JointState, itf.JOINT_STATE.name, qos(itf.JOINT_STATE))
        self.pub_supply = self.create_publisher(FluidPressure, itf.SUPPLY_PRESSURE.name,
                                                qos(itf.SUPPLY_PRESSURE))
        self.pub_orifice = [self.create_publisher(FluidPressure, s.name, qos(s)) for s in itf.ORIFICE_PRESSURE]
        self.create_subscription(Float64MultiArray, itf.INJECTION_SETPOINT.name, self.on_setpoint,
                                 qos(itf.INJECTION_SETPOINT, subscriber=True))
        self.blocks = RateMeter()
        self.skipped = 0
        self.bad_setpoints = 0
        self.setpoint = np.full(itf.N_ORIFICES, self.p['ambient_pressure'])
        if self.p['backend'] != 'sim':
            self.status.update(ERROR, f'backend {self.p["backend"]!r}: no acquisition driver installed; '
                                      'publishing nothing', backend=self.p['backend'])
            return
        try:
            self.table = ModeTable(self.p['sim.table_pressure'], self.p['sim.table_speed'],
                                   self.p['sim.table_frequency'], self.p['sim.table_damping'])
        except ValueError as exc:
            self.status.update(ERROR, f'sim mode table: {exc}')
            return
        self.fs = self.p['sample_rate']
        self.lag = PressureLag(self.setpoint, self.p['sim.pressure_tau'])
        self.sim = RigSimulator(self.fs, self._modes(), self.p['sim.unbalance_1x'], self.p['sim.unbalance_2x'],
                                self.p['sim.noise_std'], self.p['sim.speed_rpm'], self.p['sim.encoder_counts'],
                                self.p['sim.seed'])
        self.t0 = self.get_clock().now().nanoseconds
        self.next_impact = self.p['sim.impact_period']
        period = self.p['block_size'] / self.fs
        self.create_timer(period / 2, self.on_probe_timer)
        self.create_timer(0.02, self.on_joint_timer)
        self.create_timer(0.1, self.on_pressure_timer)
        self.create_timer(1.0, self.on_status_timer)
        self.status.update(OK, 'simulated rig running', backend='sim', sample_rate_hz=self.fs,
                           block_size=self.p['block_size'])

    # --- simulated rig ---------------------------------------------------------
    def _fed_pressure(self) -> float:
        p = self.lag.value
        fed = p[p > self.p['ambient_pressure'] + 1e3]
        return float(fed.mean()) if fed.size else self.p['ambient_pressure']

    def _modes(self) -> list[Mode]:
        f, zeta = self.table(self._fed_pressure(), self.get_parameter('sim.speed_rpm').value)
        amp = self.p['sim.mode_amplitude']
        split = self.p['sim.backward_split']
        return [Mode(f * (1 - split), zeta, -1, amp), Mode(f, zeta, +1, amp)]

    def on_setpoint(self, msg: Float64MultiArray) -> None:
        """A setpoint outside [ambient, supply] or of the wrong length is ignored (the last
        valid one stays) with a WARN held on /diagnostics."""
        try:
            data = check_pressures(msg.data, self.p['ambient_pressure'], self.p['sim.supply_pressure'])
        except PressureError as exc:
            self.bad_setpoints += 1
            self.status.problem('setpoint', WARN, f'setpoint ignored, the last valid one stays: {exc}')
            return
        self.setpoint = np.array(data)

    def on_probe_timer(self) -> None:
        bs = self.p['block_size']
        due = (self.get_clock().now().nanoseconds - self.t0) * self.fs / 1e9 - self.sim.index
        if due > self.fs:
            # more than a second behind (a stalled process): skip the samples, which
            # consumers then see as a gap in ``index``, rather than flood the graph
            skipped = int(due) - bs
            self.sim.index += skipped
            self.skipped += skipped
            due -= skipped
        while due >= bs:
            self.sim.speed_rpm = self.get_parameter('sim.speed_rpm').value
            self.sim.set_modes(self._modes())
            t_block = self.sim.index / self.fs
            if self.next_impact > 0 and t_block >= self.next_impact:
                self.sim.impact(self.p['sim.impact_amplitude'], float(self.sim.rng.uniform(0, 2 * np.pi)))
                self.next_impact += self.p['sim.impact_period']
            first = self.sim.index
            x, y, angle = self.sim.step(bs)
            block = ProbeBlock(stamp_ns=self.t0 + round(first * 1e9 / self.fs), fs=self.fs, first_index=first,
                               x=x, y=y, angle=angle, frame_id=self.p['frame_id'])
            self.pub_probe.publish(encode_probe(block, self.types))
            self.blocks.tick()
            due -= bs

    def on_joint_timer(self) -> None:
        msg = JointState()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = itf.FRAME_BEARING
        msg.name = [itf.ROTOR_JOINT]
        msg.position = [float(self.sim.phase)]
        msg.velocity = [2 * np.pi * self.sim.speed_rpm / 60.0]
        self.pub_joint.publish(msg)

    def on_pressure_timer(self) -> None:
        stamp = self.get_clock().now().to_msg()
        values = self.lag.update(self.setpoint, 0.1)
        self.pub_supply.publish(FluidPressure(header=_hdr(stamp, 'supply_line'),
                                              fluid_pressure=float(self.p['sim.supply_pressure']), variance=0.0))
        for k, (pub, v) in enumerate(zip(self.pub_orifice, values), start=1):
            pub.publish(FluidPressure(header=_hdr(stamp, f'orifice_{k}'), fluid_pressure=float(v), variance=0.0))

    def on_status_timer(self) -> None:
        f = [m.frequency_hz for m in self.sim.modes]
        self.status.update(OK, 'simulated rig running', blocks_per_s=self.blocks.rate(),
                           samples=self.sim.index, skipped_samples=self.skipped, speed_rpm=self.sim.speed_rpm,
                           fed_pressure_pa=self._fed_pressure(), mode_frequencies_hz=f,
                           setpoint_pa=[round(float(v)) for v in self.setpoint], bad_setpoints=self.bad_setpoints,
                           damping_factor=self.sim.modes[0].damping_factor)


def _hdr(stamp, frame):
    return Header(stamp=stamp, frame_id=frame)


def main(args=None):
    raise SystemExit(run(SensorNode, args))


if __name__ == '__main__':
    main()
