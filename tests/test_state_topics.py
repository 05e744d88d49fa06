"""The latched state topics, read as the dashboard and the campaign read them: a
reader that joins late gets the injection's state at once (not after a status
period), a command's outcome is on it, and the twin's readiness follows a run-up
request until its modes are ready."""

from paths import SIM_PARAMS, TWIN_PARAMS
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from waits import until

from hgb_bringup.graph import Monitor, ros_env, start_node, stop_node


def test_injection_state_is_latched_and_carries_each_commands_outcome(install_tree, domain_id):
    env = ros_env(install_tree, domain_id)
    proc = start_node(install_tree, 'hgb_injection', 'injection_node', env, [SIM_PARAMS])
    first = Monitor(domain_id)
    try:
        assert until(first, lambda: (s := first.injection_state) is not None and s.lifecycle == 'active', 20), \
            first.injection_state
        import yaml
        initial = yaml.safe_load(SIM_PARAMS.read_text())['injection_node']['ros__parameters']['strategy']
        assert first.injection_state.strategy == initial != 'none' and not first.injection_state.safe
        first.send_command('e')
        assert until(first, lambda: first.injection_state.strategy == 'e', 10), first.injection_state
        s = first.injection_state
        assert (s.last_command, s.last_result, s.last_reason, s.safe) == ('e', 'accepted', '', False)
        first.send_command('e@9e9')
        assert until(first, lambda: first.injection_state.last_result == 'refused', 10), first.injection_state
        s = first.injection_state
        assert s.strategy == 'e' and s.last_command == 'e@9e9' and s.last_reason and s.refused == 1
        # a reader that joins now gets that state at once: it is latched, published on change only
        late = Monitor(domain_id)
        try:
            assert until(late, lambda: late.injection_state is not None, 5)
            assert late.injection_state == s              # no change since: it came from the durable history
            assert late.bad_states == 0
        finally:
            late.close()
    finally:
        stop_node(proc)
        first.close()


def test_twin_readiness_follows_a_run_up_request(install_tree, domain_id):
    env = ros_env(install_tree, domain_id)
    proc = start_node(install_tree, 'hgb_sensors', 'sensor_node', env, [TWIN_PARAMS])
    mon = Monitor(domain_id)
    try:
        assert until(mon, lambda: (r := mon.readiness) is not None and r.up_to_date, 60), mon.readiness
        assert mon.readiness.backend == 'twin' and mon.readiness.prefetch_to_rpm == 0.0
        cli = mon.node.create_client(SetParameters, '/sensor_node/set_parameters')
        assert until(mon, cli.service_is_ready, 10)
        pv = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=5000.0)
        fut = cli.call_async(SetParameters.Request(parameters=[Parameter(name='twin.prefetch_to_rpm', value=pv)]))
        assert until(mon, fut.done, 10) and fut.result().results[0].successful
        assert until(mon, lambda: mon.readiness.prefetch_to_rpm == 5000.0, 5), mon.readiness
        assert until(mon, lambda: mon.readiness.prefetched and mon.readiness.points_pending == 0, 120), mon.readiness
    finally:
        stop_node(proc)
        mon.close()
