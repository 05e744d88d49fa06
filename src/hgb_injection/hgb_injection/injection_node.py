"""injection_node: drives the piezo injection actuators (a lifecycle node).

unconfigured --configure--> inactive (driver open, actuators safe)
             --activate-->  active   (control loop: slew the setpoints to the requested
                                      strategy, write piezo voltages, publish setpoints)
deactivate / cleanup / shutdown / error, and SIGINT: actuators to their safe state.

With ``autostart`` true (the default) the node configures and activates itself,
since the PyPI ROS has no ``ros2 lifecycle`` tool; on the rig a lifecycle manager
may do it instead.  Bad commands are refused with a WARN on /diagnostics and the
previous strategy stays in force.
"""
from __future__ import annotations

from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rcl_interfaces.msg import SetParametersResult
from std_msgs.msg import Float64MultiArray, String

from hgb_sensors import interfaces as itf
from hgb_sensors.ros_common import ERROR, OK, WARN, Param, Status, declare, qos, run, setpoint_message

from .actuator import Injection, PiezoMap, SimDriver
from .strategy import AMBIENT_PA, StrategyError

PARAMS = (
    Param('driver', 'sim', 'actuator driver: "sim" (simulated rig) or "hardware" (rig DAQ outputs)'),
    Param('autostart', True, 'configure and activate on start'),
    Param('strategy', 'none', 'strategy in force after activation (grammar: hgb_injection.strategy)'),
    Param('ambient_pressure', AMBIENT_PA, 'ambient pressure (Pa, absolute)', 50e3, 120e3),
    Param('supply_pressure', 851325.0, 'supply pressure, the highest setpoint (Pa, absolute)',
          101325.0, 1.2e6),
    Param('slew_rate', 2.0e6, 'largest setpoint change rate (Pa/s)', 1e3, 1e8),
    Param('control_rate', 50.0, 'control loop rate (Hz)', 1.0, 1000.0),
    Param('safe_voltage', 0.0, 'piezo voltage of the safe state (V)', -30.0, 150.0),
    Param('piezo.table_pressure', [101325.0, 851325.0], 'piezo calibration: feed pressure (Pa, absolute)'),
    Param('piezo.table_voltage', [0.0, 120.0], 'piezo calibration: drive voltage (V)'),
)


class InjectionNode(LifecycleNode):
    def __init__(self):
        super().__init__('injection_node')
        self.p = declare(self, PARAMS)
        self.status = Status(self, 'hgb_injection: injection_node')
        self.injection = None
        self.driver = None
        self.pub_setpoint = None
        self.timer = None
        self.refused = 0
        self.create_subscription(String, itf.INJECTION_COMMAND.name, self.on_command,
                                 qos(itf.INJECTION_COMMAND, subscriber=True))
        self.add_on_set_parameters_callback(self.on_parameters)
        self.status.update(OK, 'unconfigured')
        if self.p['autostart']:
            self._auto = self.create_timer(0.0, self._autostart)

    def _autostart(self):
        self.destroy_timer(self._auto)
        if self.trigger_configure() == TransitionCallbackReturn.SUCCESS:
            self.trigger_activate()

    # --- lifecycle ------------------------------------------------------------
    def on_configure(self, state):
        if self.p['driver'] != 'sim':
            self.status.update(ERROR, f'driver {self.p["driver"]!r}: no actuator driver installed')
            return TransitionCallbackReturn.FAILURE
        try:
            piezo = PiezoMap(self.p['piezo.table_pressure'], self.p['piezo.table_voltage'])
        except ValueError as exc:
            self.status.update(ERROR, f'piezo calibration: {exc}')
            return TransitionCallbackReturn.FAILURE
        self.injection = Injection(piezo, self.p['supply_pressure'], self.p['ambient_pressure'],
                                   self.p['slew_rate'], self.p['safe_voltage'])
        self.driver = SimDriver()
        self.driver.write(self.injection.voltages())
        self.pub_setpoint = self.create_lifecycle_publisher(Float64MultiArray, itf.INJECTION_SETPOINT.name,
                                                            qos(itf.INJECTION_SETPOINT))
        self.status.update(OK, 'inactive: actuators safe', driver=self.p['driver'])
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state):
        try:
            self.injection.request(self.get_parameter('strategy').value)
        except StrategyError as exc:
            self.status.update(WARN, f'initial strategy refused: {exc}; staying safe')
        self.timer = self.create_timer(1.0 / self.p['control_rate'], self.on_control)
        self._last_published = None
        self._since_publish = 0.0
        return super().on_activate(state)

    def on_deactivate(self, state):
        self._stop_and_safe('inactive: actuators safe')
        return super().on_deactivate(state)

    def on_cleanup(self, state):
        self._stop_and_safe('unconfigured')
        if self.pub_setpoint is not None:
            self.destroy_lifecycle_publisher(self.pub_setpoint)
            self.pub_setpoint = None
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        self._stop_and_safe('shut down: actuators safe')
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state):
        self._stop_and_safe('error: actuators safe')
        return TransitionCallbackReturn.SUCCESS

    def safe_state(self) -> None:
        """Actuators to their safe state (also called on SIGINT by main())."""
        self._stop_and_safe('stopped: actuators safe')

    def _stop_and_safe(self, message: str) -> None:
        if self.timer is not None:
            self.destroy_timer(self.timer)
            self.timer = None
        if self.injection is not None:
            self.injection.safe()
            self.driver.write(self.injection.voltages())
        self.status.update(OK, message, strategy='none')

    # --- commands -------------------------------------------------------------
    def on_command(self, msg: String) -> None:
        self._request(msg.data)

    def on_parameters(self, params) -> SetParametersResult:
        for p in params:
            if p.name == 'strategy' and self.injection is not None and self.timer is not None:
                ok, why = self._request(p.value)
                if not ok:
                    return SetParametersResult(successful=False, reason=why)
        return SetParametersResult(successful=True)

    def _request(self, spec: str) -> tuple[bool, str]:
        if self.injection is None or self.timer is None:
            self.refused += 1
            why = f'command {spec!r} refused: node is not active'
            self.status.update(WARN, why, refused_commands=self.refused)
            return False, why
        try:
            s = self.injection.request(spec)
        except StrategyError as exc:
            self.refused += 1
            why = f'command {spec!r} refused: {exc}'
            self.status.update(WARN, why, refused_commands=self.refused)
            return False, why
        self.status.update(OK, f'strategy {s.name}', strategy=s.name)
        return True, ''

    def on_control(self) -> None:
        dt = 1.0 / self.p['control_rate']
        sp = self.injection.step(dt)
        self.driver.write(self.injection.voltages())
        self._since_publish += dt
        key = tuple(round(v, 1) for v in sp)
        if key != self._last_published or self._since_publish >= 1.0:
            self.pub_setpoint.publish(setpoint_message(sp))
            self._last_published, self._since_publish = key, 0.0
        self.status.values.update(setpoints_pa=[round(v) for v in sp],
                                  voltages_v=[round(v, 2) for v in self.driver.voltages],
                                  strategy=self.injection.strategy.name)
        if self.status.level == OK:
            self.status.message = f'active: strategy {self.injection.strategy.name}'


def main(args=None):
    raise SystemExit(run(InjectionNode, args, on_exit=lambda node: node.safe_state()))


if __name__ == '__main__':
    main()
