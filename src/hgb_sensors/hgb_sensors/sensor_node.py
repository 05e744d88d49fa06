"""sensor_node: publishes the probe blocks, the rotor's speed and angle and the
supply and orifice pressures (docs/interfaces.md).

Backends (parameter ``backend``):
``table``     (``sim`` is its old name) the simulated rig of :mod:`hgb_sensors.simulator`:
              two modes whose frequency and damping follow the mean fed pressure through
              the paper's measured table, unbalance, noise, optional impacts.  Fast; the
              graph tests use it.
``twin``      the digital twin (:mod:`hgb_model.twin`): the rotor-bearing model of
              ``twin.rotor_file`` and ``twin.bearing_file`` at the current speed and
              per-orifice pressures, any strategy, up to and past the stability threshold,
              with touchdown on the bearing.  Modal points are computed by a worker thread;
              the probe timer never waits for them.  ``make demo`` uses it.
``replay``    a recorded bag (``replay.bag``) played back at ``replay.rate`` x real time,
              ``replay.loop`` to start again at its end (:mod:`hgb_sensors.replay`):
              probe blocks, speed and orifice pressures as recorded.
``daqmx``     the rig's acquisition with NI-DAQmx (:mod:`hgb_sensors.daqmx`, docs/hardware.md):
              the probes, the pressure transducers and the encoder on one hardware clock,
              ``daqmx.*`` parameters for channels and scaling.  Without NI's driver (or the
              ``nidaqmx`` package) the node says so in one line (ERROR) and stays up.
``hardware``  old name of ``daqmx``.

Orifice pressures follow the setpoints with a first-order lag (``sim.pressure_tau``);
the speed is ``sim.speed_rpm``, reached at ``twin.ramp_rpm_per_s`` by the twin (0: at once).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
from geometry_msgs.msg import PointStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import FluidPressure, JointState, PointCloud2
from std_msgs.msg import Float64MultiArray, Header, String

from hgb_core import interfaces as itf
from hgb_core.backend import ALIASES, backend_names, load_backend
from hgb_core.probe_codec import ProbeBlock, encode_probe
from hgb_core.setpoints import PressureError, check_pressures
from hgb_core.state import encode
from hgb_ros.common import (
    ERROR,
    OK,
    WARN,
    Param,
    RateMeter,
    Status,
    declare,
    qos,
    rclpy_types,
    run,
    trim_heap_periodically,
)

from .decimate import Decimator
from .simulator import PressureLag, pace

AMBIENT = 101325.0
#: Blocks served per probe tick at most while catching up after a stall (0.5 s at 10 kHz,
#: 200/block; times a replay's rate), so that the node's other timers run in between.
CATCH_UP_BLOCKS = 25
PARAMS = (
    Param('backend', 'table', 'signal source: "table" (simulated rig from the measured table; "sim" is its old '
                              'name), "twin" (the rotor-bearing model), "replay" (a bag) or "daqmx" (the rig, '
                              'NI-DAQmx; "hardware" is its old name)', read_only=True),
    Param('sample_rate', 10000.0, 'probe sample rate (Hz)', 5000.0, 20000.0),
    Param('block_size', 200, 'samples per probe message', 100, 5000),
    Param('probe.decimated_rate', 500.0, 'rate of the plottable /hgb/probe/decimated stream (Hz, anti-aliased; '
          '0: off)', 0.0, 2000.0, read_only=True),
    Param('frame_id', itf.FRAME_DISC, 'frame of the probe blocks'),
    Param('ambient_pressure', AMBIENT, 'ambient pressure (Pa, absolute)', 50e3, 120e3),
    Param('sim.speed_rpm', 4000.0, 'simulated rotor speed (rpm); the twin ramps towards it', 0.0, 40000.0),
    Param('sim.supply_pressure', 851325.0, 'simulated supply pressure (Pa, absolute)', 101325.0, 1.2e6),
    Param('sim.noise_std', 0.2e-6, 'probe noise, each channel (m rms)', 0.0, 1e-4),
    Param('sim.mode_amplitude', 2.0e-6, 'ambient modal response, each mode (m rms)', 0.0, 1e-3),
    Param('sim.unbalance_1x', 6.0e-6, 'synchronous 1x response amplitude (m)', 0.0, 1e-3),
    Param('sim.unbalance_2x', 1.0e-6, 'synchronous 2x response amplitude (m)', 0.0, 1e-3),
    Param('sim.backward_split', 0.04, 'backward mode frequency below forward (fraction)', 0.0, 0.5),
    Param('sim.encoder_counts', 1024, 'encoder counts per revolution (0: no encoder)', 0, 1 << 20),
    Param('sim.pressure_tau', 0.05, 'orifice pressure time constant (s)', 0.0, 10.0),
    Param('sim.piezo_valves', False, 'simulated valves: the orifice pressures follow the piezo voltages '
          '(/hgb/injection/voltage) through the true map below, not the setpoints (for hgb-piezo-map)', read_only=True),
    Param('sim.piezo_true_voltage', [0.0, 120.0], 'simulated valves: true map, piezo voltage (V), increasing',
          read_only=True),
    Param('sim.piezo_true_pressure', [101325.0, 851325.0], 'simulated valves: true map, orifice pressure (Pa abs)',
          read_only=True),
    Param('sim.buffer_s', 10.0, 'simulated acquisition buffer (s): a stall of the node shorter than this is caught '
          'up (the samples served late, in order, as a DAQ buffer holds them); past it the samples are skipped '
          '(a gap in index, an ERROR on /diagnostics)', 1.0, 600.0, read_only=True),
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
    Param('twin.rotor_file', '', 'twin: rotor YAML of its truth (empty: the rig rotor of hgb_model)', read_only=True),
    Param('twin.bearing_file', '', 'twin: bearing YAML of its truth (empty: the rig bearing)', read_only=True),
    Param('twin.ramp_rpm_per_s', 0.0, 'twin: speed change rate towards sim.speed_rpm (rpm/s; 0: at once)',
          0.0, 1e4),
    Param('twin.unbalance_gmm', 2.0, 'twin: unbalance at the disc (g mm)', 0.0, 1e4),
    Param('twin.harmonic_2x', 0.2e-6, 'twin: 2x response at the probes (m)', 0.0, 1e-3),
    Param('twin.forcing', 0.05, 'twin: ambient force at the disc, each axis (N/sqrt(Hz))', 0.0, 1e3),
    Param('twin.impulse', 0.1, 'twin: impact impulse on the disc (N s; an impact hammer: ~100 N over 1 ms)',
          0.0, 10.0),
    Param('twin.probe_range', 1.0e-3, 'twin: probes clip at +- this (m)', 1e-6, 1.0),
    Param('twin.prefetch_to_rpm', 0.0, 'twin: compute the modal points from the speed now up to this one, '
          'ahead of a run-up (rpm; 0: none; set live by the campaign runner)', 0.0, 40000.0),
    Param('daqmx.device', 'Dev1', 'daqmx: device name (its ai/SampleClock clocks the counter too)', read_only=True),
    Param('daqmx.probe_channels', ['Dev1/ai0', 'Dev1/ai1'], 'daqmx: analog inputs of the x and y probes',
          read_only=True),
    Param('daqmx.probe_sensitivity', [2624.67, 2624.67], 'daqmx: probe sensitivity x, y at the DAQ input (V/m)',
          read_only=True),
    Param('daqmx.probe_offset', [-3.3333, -3.3333], 'daqmx: probe output at zero displacement x, y (V)',
          read_only=True),
    Param('daqmx.probe_range_v', 10.0, 'daqmx: probe input range, +- (V)', 0.1, 100.0, read_only=True),
    Param('daqmx.encoder_counter', 'Dev1/ctr0', 'daqmx: counter of the shaft encoder (empty: none)',
          read_only=True),
    Param('daqmx.encoder_pulses', 1024, 'daqmx: encoder pulses per revolution (X4: 4x counts)', 1, 1 << 20,
          read_only=True),
    Param('daqmx.pressure_channels', ['', '', '', '', ''],
          'daqmx: analog inputs of the supply and orifice 1..4 transducers (empty: not wired)', read_only=True),
    Param('daqmx.pressure_scale', [1e5, 1e5, 1e5, 1e5, 1e5], 'daqmx: transducer scale (Pa/V)', read_only=True),
    Param('daqmx.pressure_offset', [0.0, 0.0, 0.0, 0.0, 0.0], 'daqmx: transducer output offset (Pa at 0 V)',
          read_only=True),
    Param('daqmx.pressure_gauge', True, 'daqmx: transducers read gauge pressure (ambient is added)',
          read_only=True),
    Param('daqmx.buffer_s', 2.0, 'daqmx: driver buffer (s of samples)', 0.2, 60.0, read_only=True),
    Param('replay.bag', '', 'replay: the bag to play back (directory or .mcap)', read_only=True),
    Param('replay.rate', 1.0, 'replay: playback speed (x real time)', 0.01, 100.0, read_only=True),
    Param('replay.loop', False, 'replay: start again at the end of the bag', read_only=True),
)


class SensorNode(Node):
    def __init__(self):
        super().__init__('sensor_node')
        self.p = declare(self, PARAMS)
        self.status = Status(self, 'hgb_sensors: sensor_node')
        self.types = rclpy_types()
        self.pub_probe = self.create_publisher(PointCloud2, itf.PROBE.name, qos(itf.PROBE))
        self.pub_decimated = self.create_publisher(PointStamped, itf.PROBE_DECIMATED.name, qos(itf.PROBE_DECIMATED))
        self.decimator: Decimator | None = None
        self.pub_joint = self.create_publisher(JointState, itf.JOINT_STATE.name, qos(itf.JOINT_STATE))
        self.pub_supply = self.create_publisher(FluidPressure, itf.SUPPLY_PRESSURE.name,
                                                qos(itf.SUPPLY_PRESSURE))
        self.pub_orifice = [self.create_publisher(FluidPressure, s.name, qos(s)) for s in itf.ORIFICE_PRESSURE]
        self.pub_ready = self.create_publisher(String, itf.SENSOR_READINESS.name, qos(itf.SENSOR_READINESS))
        self._ready_text = ''
        self.create_subscription(Float64MultiArray, itf.INJECTION_SETPOINT.name, self.on_setpoint,
                                 qos(itf.INJECTION_SETPOINT, subscriber=True))
        self.voltages = None                     # piezo V per orifice, for the simulated valves
        if self.p['sim.piezo_valves']:
            self.create_subscription(Float64MultiArray, itf.INJECTION_VOLTAGE.name, self.on_voltage,
                                     qos(itf.INJECTION_VOLTAGE, subscriber=True))
        self.blocks = RateMeter()
        self.skipped = 0
        self.bad_setpoints = 0
        self.setpoint = np.full(itf.N_ORIFICES, self.p['ambient_pressure'])
        self.fs = self.p['sample_rate']
        self.lag = PressureLag(self.setpoint, self.p['sim.pressure_tau'])
        backend = ALIASES.get(self.p['backend'], self.p['backend'])
        try:
            cls = load_backend(backend)
        except KeyError:
            self.status.update(ERROR, f'backend {self.p["backend"]!r} unknown ({", ".join(backend_names())}); '
                                      'publishing nothing', backend=self.p['backend'])
            return
        except ImportError as exc:
            self._not_started(backend, exc)
            return
        try:
            self.source = cls.create(self.p, self.fs, self.p['ambient_pressure'])
        except ImportError as exc:
            self._not_started(backend, exc)
            return
        except Exception as exc:  # noqa: BLE001 - bad tables, truth files, no DAQ driver: the node stays up, says why
            text = ' '.join(str(exc).split())
            self.status.update(ERROR, f'{backend} backend not started: {type(exc).__name__}: {text}; '
                                      'publishing nothing', backend=backend)
            return
        if self.source.fs is not None:
            self.fs = self.source.fs
        if self.p['probe.decimated_rate'] > 0:
            self.decimator = Decimator(self.fs, min(self.p['probe.decimated_rate'], self.fs))
        self.backend = backend
        self.rate = self.p['replay.rate'] if backend == 'replay' else 1.0
        self.t0 = self.get_clock().now().nanoseconds
        period = self.p['block_size'] / self.fs
        self.create_timer(period / 2, self.on_probe_timer)
        self.create_timer(0.02, self.on_joint_timer)
        self.create_timer(0.1, self.on_pressure_timer)
        self.create_timer(0.1, self.on_readiness_timer)
        self.create_timer(1.0, self.on_status_timer)
        trim_heap_periodically(self)             # the resident memory shows what the node holds
        self.add_on_set_parameters_callback(self.on_parameters)
        what = 'rig acquisition running' if backend == 'daqmx' else 'simulated rig running'
        self.status.update(OK, f'{what} ({backend})', backend=backend, sample_rate_hz=self.fs,
                           block_size=self.p['block_size'])

    def _not_started(self, backend: str, exc: ImportError) -> None:
        hint = ' (pip install nidaqmx on the rig PC)' if backend == 'daqmx' else ''
        self.status.update(ERROR, f'{backend} backend not started: {exc.name or exc} is not installed{hint}; '
                                  'publishing nothing', backend=backend)

    def on_parameters(self, params) -> SetParametersResult:
        """sim.speed_rpm is read at every block; the twin's ramp rate and the impact
        period apply live too (the campaign runner sets them); ranges: rclpy."""
        for p in params:
            self.source.apply(p.name, p.value)
        return SetParametersResult(successful=True)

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

    def on_voltage(self, msg: Float64MultiArray) -> None:
        v = np.asarray(msg.data, float)
        if v.size == itf.N_ORIFICES and np.all(np.isfinite(v)):
            self.voltages = v

    def valve_pressures(self) -> np.ndarray:
        """What the simulated orifices reach: the setpoints, or with ``sim.piezo_valves`` the true
        map of the piezo voltages (a valve's own characteristic, not the node's table)."""
        if not self.p['sim.piezo_valves'] or self.voltages is None:
            return self.setpoint
        return np.clip(np.interp(self.voltages, self.p['sim.piezo_true_voltage'], self.p['sim.piezo_true_pressure']),
                       self.p['ambient_pressure'], self.p['sim.supply_pressure'])

    def on_probe_timer(self) -> None:
        bs = self.p['block_size']
        src = self.source
        if src.timed:                                   # hardware-timed: publish what the driver acquired
            for b in src.take():
                block = ProbeBlock(stamp_ns=self.t0 + round(b.first_index * 1e9 / self.fs), fs=self.fs,
                                   first_index=b.first_index, x=b.x, y=b.y, angle=b.angle,
                                   frame_id=self.p['frame_id'])
                self.publish_block(block)
            return
        due = (self.get_clock().now().nanoseconds - self.t0) * self.fs * self.rate / 1e9 - src.served
        skipped, due = pace(due, bs, self.p['sim.buffer_s'] * self.fs * self.rate,
                            int(CATCH_UP_BLOCKS * max(self.rate, 1.0)))     # a replay at 100x: 100 blocks a tick
        if skipped:
            src.skip(skipped)
            self.skipped += skipped
            self.status.problem('skipped', ERROR, f'{skipped} samples skipped: the node stalled for more than '
                                                  f'sim.buffer_s ({self.p["sim.buffer_s"]:g} s), a gap in index')
        while due >= bs:
            served = src.served
            out = src.block(bs, self.lag.value, self.get_parameter('sim.speed_rpm').value, self.setpoint)
            if out is None:
                return                                  # a replay that has finished
            first, x, y, angle = out
            block = ProbeBlock(stamp_ns=self.t0 + round(served * 1e9 / (self.fs * self.rate)), fs=self.fs,
                               first_index=first, x=x, y=y, angle=angle, frame_id=self.p['frame_id'])
            self.publish_block(block)
            due -= x.size

    def publish_block(self, block: ProbeBlock) -> None:
        """A probe block, and its decimated samples for plotting."""
        self.pub_probe.publish(encode_probe(block, self.types))
        self.blocks.tick()
        if self.decimator is None:
            return
        t, x, y = self.decimator(block.stamp_ns * 1e-9, block.first_index, block.x, block.y)
        for tk, xk, yk in zip(t, x, y):
            msg = PointStamped()
            sec, nsec = divmod(round(tk * 1e9), 1_000_000_000)
            msg.header.stamp.sec, msg.header.stamp.nanosec = int(sec), int(nsec)
            msg.header.frame_id = block.frame_id
            msg.point.x, msg.point.y = float(xk), float(yk)
            self.pub_decimated.publish(msg)

    def on_joint_timer(self) -> None:
        msg = JointState()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = itf.FRAME_BEARING
        msg.name = [itf.ROTOR_JOINT]
        msg.position = [float(self.source.phase)]
        msg.velocity = [2 * np.pi * self.source.speed_rpm / 60.0]
        self.pub_joint.publish(msg)

    def on_pressure_timer(self) -> None:
        stamp = self.get_clock().now().to_msg()
        values = self.lag.update(self.valve_pressures(), 0.1)
        values = self.source.measured_pressures(values)         # replay, daqmx: recorded or measured
        supply = self.source.supply_pressure(self.p['sim.supply_pressure'])
        if np.isfinite(supply):
            self.pub_supply.publish(FluidPressure(header=_hdr(stamp, 'supply_line'), fluid_pressure=float(supply),
                                                  variance=0.0))
        for k, (pub, v) in enumerate(zip(self.pub_orifice, values), start=1):
            if not np.isfinite(v):
                continue                                # a transducer not wired: nothing measured
            pub.publish(FluidPressure(header=_hdr(stamp, f'orifice_{k}'), fluid_pressure=float(v), variance=0.0))

    def on_readiness_timer(self) -> None:
        """The backend's readiness on its latched topic, when it changed."""
        text = encode(replace(self.source.readiness(), backend=self.backend))
        if text != self._ready_text:
            self._ready_text = text
            self.pub_ready.publish(String(data=text))

    def on_status_timer(self) -> None:
        for key, level, message in self.source.problems():
            self.status.problem(key, {'warn': WARN, 'error': ERROR}[level], message)
        what = 'rig acquisition running' if self.backend == 'daqmx' else 'simulated rig running'
        now = self.source.condition()                   # a state that lasts only while it lasts
        self.status.update(WARN if now else OK, f'{what} ({self.backend})' + (f'; {now}' if now else ''),
                           blocks_per_s=self.blocks.rate(),
                           samples=self.source.index, skipped_samples=self.skipped, speed_rpm=self.source.speed_rpm,
                           setpoint_pa=[round(float(v)) for v in self.setpoint], bad_setpoints=self.bad_setpoints,
                           **self.source.values())


def _hdr(stamp, frame):
    return Header(stamp=stamp, frame_id=frame)


def _close(node) -> None:
    source = getattr(node, 'source', None)          # None: the backend never started
    if source is not None:
        source.close()


def main(args=None):
    raise SystemExit(run(SensorNode, args, on_exit=_close))


if __name__ == '__main__':
    main()
