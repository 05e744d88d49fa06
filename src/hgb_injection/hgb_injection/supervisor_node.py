"""supervisor_node: closed-loop injection (:mod:`hgb_injection.supervisor`).

Follows the speed schedule of ``schedule_file`` (``hgb-model schedule``) with the
measured speed, and guards against instability from the identified modes (least
damping factor below ``damping_margin``) and from the growth of the probe
response.  It acts by publishing commands on /hgb/injection/command, as an
operator would: every limit of injection_node still applies.  A trip sends the
most stable pressures for the speed, raises ERROR on /diagnostics and holds them
until an operator calls ``/supervisor_node/reset`` (std_srvs/Trigger).  Mode
``off``: nothing is sent, manual commands win.
"""
from __future__ import annotations

import numpy as np
import yaml
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue, SetParametersResult
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import String
from std_srvs.srv import Trigger

from hgb_core import interfaces as itf
from hgb_core.probe_codec import CodecError, decode_probe, table_columns
from hgb_core.strategy import AMBIENT_PA, StrategyError, resolve
from hgb_ros.common import ERROR, OK, WARN, Param, Status, declare, qos, run

from .supervisor import MODES, GrowthDetector, Supervisor

PARAMS = (
    Param('mode', 'off', 'off, schedule, guard or schedule+guard'),
    Param('schedule_file', '', 'schedule YAML from hgb-model schedule (empty: none)', read_only=True),
    Param('guard_strategy', 'c', 'most stable strategy when there is no schedule (grammar: hgb_core.strategy)',
          read_only=True),
    Param('damping_margin', 0.02, 'guard: least identified damping factor accepted (-)', 0.0, 1.0),
    Param('growth_rate', 2.0, 'guard: growth rate of the probe response that trips (1/s)', 0.1, 1000.0),
    Param('growth_factor', 3.0, 'guard: and its level above its floor of the last 10 s (-)', 1.0, 1e6),
    Param('update_rate', 5.0, 'schedule updates per second (Hz)', 0.1, 100.0),
)


class SupervisorNode(Node):
    def __init__(self):
        super().__init__('supervisor_node')
        self.p = declare(self, PARAMS)
        self.status = Status(self, 'hgb_injection: supervisor_node')
        self.sup = None
        self.speed_rpm = None
        self.growth = GrowthDetector()
        self.pub = self.create_publisher(String, itf.INJECTION_COMMAND.name, qos(itf.INJECTION_COMMAND))
        self.create_subscription(JointState, itf.JOINT_STATE.name, self.on_joint, qos(itf.JOINT_STATE, True))
        self.create_subscription(PointCloud2, itf.IDENTIFIED_MODES.name, self.on_modes,
                                 qos(itf.IDENTIFIED_MODES, True))
        self.create_subscription(PointCloud2, itf.PROBE.name, self.on_probe, qos(itf.PROBE, True))
        self.create_service(Trigger, '~/reset', self.on_reset)
        self.injection_params = self.create_client(SetParameters, '/injection_node/set_parameters')
        self.add_on_set_parameters_callback(self.on_parameters)
        try:
            self.sup = self._make(self.p['mode'])
        except (ValueError, OSError, StrategyError, yaml.YAMLError) as exc:
            self.status.update(ERROR, f'not supervising: {exc}', mode='off')
            return
        self.create_timer(1.0 / self.p['update_rate'], self.on_timer)
        self.status.update(OK, f'mode {self.sup.mode}', mode=self.sup.mode, tripped=False)

    def _make(self, mode: str) -> Supervisor:
        schedule = None
        if self.p['schedule_file']:
            with open(self.p['schedule_file']) as f:
                schedule = yaml.safe_load(f)['schedule']
        guard = list(resolve(self.p['guard_strategy'], AMBIENT_PA).pressures)
        return Supervisor(mode, schedule, guard, self.get_parameter('damping_margin').value,
                          self.get_parameter('growth_rate').value, self.get_parameter('growth_factor').value)

    def on_parameters(self, params) -> SetParametersResult:
        for p in params:
            if p.name == 'mode':
                if p.value not in MODES:
                    return SetParametersResult(successful=False, reason=f'mode {p.value!r} unknown ({MODES})')
                try:
                    new = self._make(p.value)
                except (ValueError, OSError, StrategyError) as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
                if self.sup is not None and self.sup.tripped:
                    return SetParametersResult(successful=False, reason='tripped: reset first')
                self.sup = new
            elif self.sup is not None and p.name in ('damping_margin', 'growth_rate', 'growth_factor'):
                setattr(self.sup, p.name, float(p.value))
        return SetParametersResult(successful=True)

    def _send(self, spec: str | None) -> None:
        if not spec:
            return
        self.get_logger().info(f'command {spec} ({self.sup.history[-1][1]})')
        if self.sup.tripped:
            # hold the injection: other commanders' topic commands are refused until reset
            self._hold('supervisor_node', spec)
        else:
            self.pub.publish(String(data=spec))

    def _hold(self, holder: str, spec: str | None = None) -> None:
        """Set injection_node's hold_by (and the strategy, atomically with it)."""
        def sp(name, value):
            return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_STRING,
                                                             string_value=value))
        ps = [sp('hold_by', holder)] + ([sp('strategy', spec)] if spec else [])
        if self.injection_params.service_is_ready():
            self.injection_params.call_async(SetParameters.Request(parameters=ps))
        elif spec:
            self.pub.publish(String(data=spec))        # no parameter service (yet): the topic, unheld

    def on_joint(self, msg: JointState) -> None:
        speed = itf.rotor_speed_rpm(msg)
        if speed is not None:
            self.speed_rpm = speed

    def on_probe(self, msg: PointCloud2) -> None:
        if self.sup is None or 'guard' not in self.sup.mode:
            return
        try:
            b = decode_probe(msg)
        except CodecError:
            return
        self.growth.feed(b.x, b.y, b.fs)

    def on_modes(self, msg: PointCloud2) -> None:
        if self.sup is None or self.speed_rpm is None:
            return
        try:
            z = table_columns(msg).get('damping_factor')
        except CodecError:
            return
        if z is not None and len(z):
            self._send(self.sup.on_damping(float(np.min(z)), self.speed_rpm))

    def on_timer(self) -> None:
        sup = self.sup
        if self.speed_rpm is not None:
            if 'guard' in sup.mode:
                self._send(sup.on_growth(self.growth.rate(), self.growth.factor(), self.speed_rpm))
            self._send(sup.on_speed(self.speed_rpm))
        if sup.tripped:
            self.status.update(ERROR, f'TRIPPED: {sup.reason}; holding {sup.last_command} until reset',
                               tripped=True)
        else:
            self.status.update(WARN if self.speed_rpm is None and sup.mode != 'off' else OK,
                               f'mode {sup.mode}' + ('' if self.speed_rpm is not None else '; no speed yet'),
                               tripped=False)
        self.status.values.update(mode=sup.mode, band=-1 if sup.band is None else sup.band,
                                  last_command=sup.last_command, growth_rate=round(self.growth.rate(), 3),
                                  speed_rpm=round(self.speed_rpm or 0.0, 1),
                                  damping_margin=self.p['damping_margin'])

    def on_reset(self, request, response):
        if self.sup is None:
            response.success, response.message = False, 'not supervising'
            return response
        was = self.sup.reason
        if self.sup.tripped:
            self._hold('')                             # release the injection
        self.sup.reset()
        self.growth = GrowthDetector()
        self.status.update(OK, f'mode {self.sup.mode}; reset by the operator', tripped=False)
        response.success, response.message = True, f'reset ({was or "was not tripped"})'
        return response


def main(args=None):
    raise SystemExit(run(SupervisorNode, args))


if __name__ == '__main__':
    main()
