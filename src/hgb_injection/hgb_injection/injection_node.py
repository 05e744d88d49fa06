"""injection_node: drives the piezo injection actuators (a lifecycle node).

unconfigured --configure--> inactive (driver open, actuators safe)
             --activate-->  active   (control loop: slew the setpoints to the requested
                                      strategy, write piezo voltages, publish setpoints)
deactivate / cleanup / shutdown / error, SIGINT and SIGTERM: actuators to their safe
state, and the safe setpoints published (and acknowledged) before anything else.

``/hgb/injection/setpoint`` always says what the actuators are driven to: the
slewed setpoints while active, ambient (not fed) in every other state; it is
republished at 1 Hz in every state, so a late joiner never gets an old value.
The diagnostics show the voltages actually written.

A strategy is latched: it stays in force until another is commanded, or the
node leaves the active state.  Bad commands are refused with a WARN (held on
/diagnostics for 10 s) and the previous strategy stays in force.

Parameters: ``strategy``, ``supply_pressure``, ``slew_rate``, ``control_rate``
and ``safe_voltage`` apply live, with validation (a supply limit below the
strategy in force is refused: command a lower strategy first).  The others
(driver, autostart, ambient pressure, piezo calibration) are read-only: they
take effect only at start, and a change is refused saying so.

With ``autostart`` true (the default) the node configures and activates itself,
since the PyPI ROS has no ``ros2 lifecycle`` tool; on the rig a lifecycle manager
may do it instead.
"""
from __future__ import annotations

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from std_msgs.msg import Float64MultiArray, String

from hgb_core import interfaces as itf
from hgb_core.state import InjectionState, encode
from hgb_core.strategy import AMBIENT_PA
from hgb_ros.common import ERROR, OK, WARN, Param, Status, clip, declare, qos, run, setpoint_message

from .controller import ECHO, CalibrationError, InjectionController

PARAMS = (
    Param('driver', 'sim', 'actuator driver: "sim" (simulated rig) or "daqmx" (NI-DAQmx analog outputs to the '
                           'piezo amplifiers; "hardware" is its old name)', read_only=True),
    Param('autostart', True, 'configure and activate on start', read_only=True),
    Param('strategy', 'none', 'strategy in force after activation (grammar: hgb_core.strategy)'),
    Param('ambient_pressure', AMBIENT_PA, 'ambient pressure (Pa, absolute)', 50e3, 120e3, read_only=True),
    Param('supply_pressure', 851325.0, 'supply pressure, the highest setpoint (Pa, absolute)',
          101325.0, 1.2e6),
    Param('slew_rate', 2.0e6, 'largest setpoint change rate (Pa/s)', 1e3, 1e8),
    Param('control_rate', 50.0, 'control loop rate (Hz)', 1.0, 1000.0),
    Param('safe_voltage', 0.0, 'piezo voltage of the safe state (V)', -30.0, 150.0),
    Param('piezo.table_pressure', [101325.0, 851325.0], 'piezo calibration: feed pressure (Pa, absolute)',
          read_only=True),
    Param('piezo.table_voltage', [0.0, 120.0], 'piezo calibration: drive voltage (V)', read_only=True),
    Param('piezo.test_voltage', [0.0, 0.0], 'calibration (hgb-piezo-map): [orifice 1..4, piezo V] drives that '
          'actuator at that voltage, the others safe, the strategy none, commands refused; [0, 0]: off.  Refused '
          'unless active and not held; ends on a hold and on leaving the active state'),
    Param('hold_by', '', 'a commander holding the injection (e.g. supervisor_node after a guard trip): while '
                         'set, commands on the topic are refused; the holder sets the strategy parameter'),
    Param('daqmx.ao_channels', ['Dev1/ao0', 'Dev1/ao1', 'Dev1/ao2', 'Dev1/ao3'],
          'daqmx: analog outputs to the piezo amplifiers of orifices 1..4', read_only=True),
    Param('daqmx.min_voltage', 0.0, 'daqmx: lowest output voltage, set on the channels (V)', -10.0, 10.0,
          read_only=True),
    Param('daqmx.max_voltage', 10.0, 'daqmx: highest output voltage, set on the channels (V)', -10.0, 10.0,
          read_only=True),
    Param('daqmx.volts_per_volt', 0.0833333, 'daqmx: DAQ output per piezo volt (1/amplifier gain)', 1e-4, 10.0,
          read_only=True),
)
#: How long the safe setpoint may take to be acknowledged by the subscribers (s).
ACK_TIMEOUT = 0.5


class InjectionNode(LifecycleNode):
    """The node: parameters, topics, timers and /diagnostics around
    :class:`~hgb_injection.controller.InjectionController`, which holds the policy."""

    def __init__(self):
        super().__init__('injection_node')
        self.p = declare(self, PARAMS)
        self.ctl = InjectionController(self.p)
        self.status = Status(self, 'hgb_injection: injection_node')
        self.timer = None
        self.pub_voltage = self.create_publisher(Float64MultiArray, itf.INJECTION_VOLTAGE.name,
                                                 qos(itf.INJECTION_VOLTAGE))
        # a plain publisher: the safe setpoint must go out in the inactive states too
        self.pub_setpoint = self.create_publisher(Float64MultiArray, itf.INJECTION_SETPOINT.name,
                                                  qos(itf.INJECTION_SETPOINT))
        self.pub_state = self.create_publisher(String, itf.INJECTION_STATE.name, qos(itf.INJECTION_STATE))
        self._state_text = ''
        self._last = ('', '', '', 0.0)              # the last command: (echo, result, reason, time)
        self.create_subscription(String, itf.INJECTION_COMMAND.name, self.on_command,
                                 qos(itf.INJECTION_COMMAND, subscriber=True))
        self.add_on_set_parameters_callback(self.on_parameters)
        self._heartbeat = self.create_timer(1.0, self.publish_setpoint)
        self.status.update(OK, 'unconfigured: actuators not driven', driver=self.p['driver'])
        self.publish_setpoint()
        if self.p['autostart']:
            self._auto = self.create_timer(0.0, self._autostart)

    def _autostart(self):
        self.destroy_timer(self._auto)
        if self.trigger_configure() == TransitionCallbackReturn.SUCCESS:
            self.trigger_activate()

    def publish_setpoint(self) -> None:
        ctl = self.ctl
        sp = ctl.setpoints()
        self.pub_setpoint.publish(setpoint_message(sp))
        self._last_published = tuple(round(v, 1) for v in sp)
        self._since_publish = 0.0
        volts = ctl.written_voltages()
        self.pub_voltage.publish(setpoint_message(volts))
        self._last_volts = tuple(np.round(volts, 3))
        self.status.values.update(setpoints_pa=[round(float(v)) for v in sp], voltages_v=[round(float(v), 2) for v in volts],
                                  strategy=ctl.strategy.name if ctl.active and ctl.strategy else 'none',
                                  state=ctl.state, held_by=ctl.holder or '-',
                                  test_voltage='-' if ctl.test is None else f'orifice {ctl.test[0]} at {ctl.test[1]:g} V')
        self.publish_state()

    def publish_state(self) -> None:
        """The injection's state on its latched topic, when it changed."""
        ctl = self.ctl
        shown, result, reason, stamp = self._last
        text = encode(InjectionState(
            lifecycle=ctl.state, strategy=ctl.strategy.name if ctl.active and ctl.strategy else 'none',
            held_by=ctl.holder, test_orifice=0 if ctl.test is None else int(ctl.test[0]),
            test_voltage=0.0 if ctl.test is None else float(ctl.test[1]), last_command=shown, last_result=result,
            last_reason=reason, last_command_time=stamp, refused=ctl.refused))
        if text != self._state_text:
            self._state_text = text
            self.pub_state.publish(String(data=text))

    # --- lifecycle ------------------------------------------------------------
    def on_configure(self, state):
        try:
            self.ctl.configure()
        except ImportError as exc:
            self.status.update(ERROR, f'driver {self.p["driver"]!r}: {exc.name or exc} is not installed '
                                      '(pip install nidaqmx on the rig PC); actuators not driven')
            return TransitionCallbackReturn.FAILURE
        except CalibrationError as exc:
            self.status.update(ERROR, str(exc))
            return TransitionCallbackReturn.FAILURE
        except Exception as exc:  # noqa: BLE001 - no NI driver, no device, bad channels: say so, stay up
            self.status.update(ERROR, f'driver {self.p["driver"]!r} not opened: {type(exc).__name__}: '
                                      f'{" ".join(str(exc).split())}; actuators not driven')
            return TransitionCallbackReturn.FAILURE
        self.status.update(OK, 'inactive: actuators safe', driver=self.p['driver'])
        self.publish_setpoint()
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state):
        why = self.ctl.activate()
        if why:
            self.status.problem('command', WARN, why)
        self._start_timer()
        self.status.update(OK, f'active: strategy {self.ctl.strategy.name}')
        return super().on_activate(state)

    def _start_timer(self):
        if self.timer is not None:
            self.destroy_timer(self.timer)
        self._dt = 1.0 / self.p['control_rate']
        self.timer = self.create_timer(self._dt, self.on_control)

    def on_deactivate(self, state):
        self._stop_and_safe('inactive', 'inactive: actuators safe')
        return super().on_deactivate(state)

    def on_cleanup(self, state):
        self._stop_and_safe('unconfigured', 'unconfigured: actuators safe')
        self.ctl.cleanup()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        self._stop_and_safe('finalized', 'shut down: actuators safe')
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state):
        self._stop_and_safe('error', 'error: actuators safe')
        return TransitionCallbackReturn.SUCCESS

    def safe_state(self) -> None:
        """Actuators to their safe state (called by main() on SIGINT and SIGTERM)."""
        self._stop_and_safe('stopped', 'stopped: actuators safe')
        self.ctl.close_driver()

    def _stop_and_safe(self, label: str, message: str) -> None:
        if self.timer is not None:
            self.destroy_timer(self.timer)
            self.timer = None
        self.ctl.stop(label)
        self.status.update(OK, message)
        self.publish_setpoint()
        self.pub_setpoint.wait_for_all_acked(_duration(ACK_TIMEOUT))
        self.status.publish()
        self.status.pub.wait_for_all_acked(_duration(ACK_TIMEOUT))

    # --- commands and parameters ----------------------------------------------
    def on_command(self, msg: String) -> None:
        self._report(msg.data, *self.ctl.command(msg.data))

    def on_parameters(self, params) -> SetParametersResult:
        for p in params:
            ok, why = self.ctl.check_parameter(p.name, p.value)
            if not ok:
                self.status.problem('parameter', WARN, f'parameter {p.name} not changed: {why}')
                return SetParametersResult(successful=False, reason=why)
        for p in params:
            self.p[p.name] = p.value
            result = self.ctl.apply_parameter(p.name, p.value)
            if result is not None:                        # a strategy request
                self._report(p.value, *result)
            if p.name == 'piezo.test_voltage':
                k = int(p.value[0])
                name = self.ctl.strategy.name if self.ctl.strategy else 'none'
                self.status.update(OK, f'active: calibrating orifice {k} at {p.value[1]:g} V' if k else
                                   f'active: strategy {name}')
            elif p.name == 'control_rate' and self.timer is not None:
                self._start_timer()
        self.publish_state()
        return SetParametersResult(successful=True)

    def _report(self, spec, ok: bool, why: str) -> None:
        """A request's outcome on /diagnostics and in the audit log."""
        if ok:
            self.status.clear_problem('command')
            self.status.update(OK, f'active: strategy {clip(self.ctl.strategy.name, ECHO)}')
        else:
            self.status.problem('command', WARN, why if why.startswith('command') else
                                f'command {clip(spec, ECHO)!r} refused: {why}')
            self.status.values['refused_commands'] = self.ctl.refused
        self._audit(clip(spec, ECHO), ok, why)

    def _audit(self, shown: str, ok: bool, why: str) -> None:
        """Who changed what: the command, the time, the result, and the participants
        that publish the command topic (DDS gives no sender per message; with SROS2
        enforced only the commanders' enclaves can be among them)."""
        who = sorted({i.node_name for i in self.get_publishers_info_by_topic(itf.INJECTION_COMMAND.name)})
        stamp = self.get_clock().now().nanoseconds * 1e-9
        result = 'accepted' if ok else f'refused ({why})'
        line = f'command {shown!r} at {stamp:.3f}: {result}; publishers of {itf.INJECTION_COMMAND.name}: {who}'
        if ok:                                  # two call sites: rclpy fixes a site's severity
            self.get_logger().info(line)
        else:
            self.get_logger().warning(line)
        self.status.values.update(last_command=shown, last_command_result='accepted' if ok else 'refused',
                                  last_command_time=round(stamp, 3), command_publishers=who)
        self._last = (shown, 'accepted' if ok else 'refused', '' if ok else clip(why, ECHO), round(stamp, 3))
        self.publish_state()

    def on_control(self) -> None:
        ctl = self.ctl
        ctl.step(self._dt)
        self._since_publish += self._dt
        key = tuple(round(v, 1) for v in ctl.setpoints())
        if key != self._last_published or self._since_publish >= 1.0 or \
                tuple(np.round(ctl.written_voltages(), 3)) != self._last_volts:
            self.publish_setpoint()
        if ctl.test is not None:
            return
        if self.status.level == OK and ctl.strategy is not None:
            self.status.message = f'active: strategy {clip(ctl.strategy.name, ECHO)}'


def _duration(seconds: float):
    from rclpy.duration import Duration
    return Duration(nanoseconds=int(seconds * 1e9))


def main(args=None):
    raise SystemExit(run(InjectionNode, args, on_exit=lambda node: node.safe_state()))


if __name__ == '__main__':
    main()
