"""The campaign runner's hold on the graph: commands and watches it through its topics
and parameter services (``hgb-campaign run``, :mod:`hgb_bringup.campaign`)."""
from __future__ import annotations

import json
import time

import numpy as np

from .errors import CampaignError


class Driver:
    """Commands and watches a graph through its topics and parameter services."""

    def __init__(self, domain_id: int, log=print, ros_args=()):
        from rcl_interfaces.srv import SetParameters
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String

        from hgb_core import interfaces as itf
        from hgb_ros.common import qos

        from .graph import Monitor
        self.itf, self.log = itf, log
        self.mon = Monitor(domain_id, ros_args)
        n = self.mon.node
        self.speed_rpm, self.interrupted = None, False
        n.create_subscription(JointState, itf.JOINT_STATE.name, self._on_joint, qos(itf.JOINT_STATE, True))
        self.pub_step = n.create_publisher(String, itf.CAMPAIGN_STEP.name, qos(itf.CAMPAIGN_STEP))
        self.params = n.create_client(SetParameters, '/sensor_node/set_parameters')
        self._String = String

    def _on_joint(self, msg):
        speed = self.itf.rotor_speed_rpm(msg)
        if speed is not None:
            self.speed_rpm = speed

    def spin(self, seconds):
        """Spin ``seconds``; a Ctrl-C (``interrupted``, set by the handler) is raised here, between
        callbacks, never inside rclpy's C++, where it would come out as a RuntimeError."""
        end = time.monotonic() + seconds
        while not self.interrupted and time.monotonic() < end:
            self.mon.spin(min(0.1, max(end - time.monotonic(), 0.0)))
        if self.interrupted:
            self.interrupted = False
            raise KeyboardInterrupt

    def wait(self, predicate, timeout, what: str):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return
            self.spin(0.1)
        raise CampaignError(f'timed out after {timeout:.0f} s waiting for {what}')

    def mark(self, step_no: int, step, event: str, **extra):
        """Publish an event of a plan's step (a ``campaign.Step``) on ``/hgb/campaign/step``."""
        body = {'step': step_no, 'event': event, **step.to_dict(), **extra}
        self.pub_step.publish(self._String(data=json.dumps(body)))
        self.spin(0.05)

    def set_sim(self, **values) -> bool:
        """Set sensor_node parameters of the simulated rig; False where it has none (the rig)."""
        from rcl_interfaces.srv import SetParameters

        from hgb_ros.common import double_parameters
        if not self.params.wait_for_service(timeout_sec=2.0):
            return False
        fut = self.params.call_async(SetParameters.Request(parameters=double_parameters(values)))
        end = time.monotonic() + 5.0
        while not fut.done() and time.monotonic() < end:
            self.spin(0.05)
        return fut.done() and all(r.successful for r in fut.result().results)

    def command(self, spec: str, pressures, timeout=20.0):
        target = np.asarray(pressures, float)

        def settled():
            return self.mon.setpoint is not None and np.allclose(self.mon.setpoint, target, atol=1e3)
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.mon.send_command(spec)
            try:
                self.wait(settled, 1.0, '')
                return
            except CampaignError:
                pass
        raise CampaignError(f'the injection did not reach {spec} within {timeout:.0f} s (is injection_node active?)')

    def sensor_up_to_date(self) -> bool:
        """sensor_node's signals are those of the present operating point (its latched
        readiness: false while the twin runs on the modes of an earlier point)."""
        r = self.mon.readiness
        return r is not None and r.up_to_date

    def prefetched(self, to_rpm: float) -> bool:
        """The modes along a run-up to ``to_rpm`` are ready (the readiness of that request)."""
        r = self.mon.readiness
        return r is not None and abs(r.prefetch_to_rpm - to_rpm) < 0.5 and r.prefetched

    def close(self):
        self.mon.close()
