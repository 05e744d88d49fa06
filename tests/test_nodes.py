"""Every installed executable, run from the colcon install tree (the path
`ros2 run` uses): it starts, publishes its status on /diagnostics, declares its
parameters with descriptors and ranges, and exits 0 on SIGINT (its own shutdown, not
killed; how fast it stops is no test's business on a loaded machine)."""
import importlib

import pytest
from paths import LAUNCH, SIM_PARAMS
from rcl_interfaces.srv import DescribeParameters
from waits import until

from hgb_bringup.graph import Monitor, read_nodes, ros_env, start_node, stop_node

NODES = read_nodes(LAUNCH)



@pytest.mark.parametrize('package, exe, lifecycle', NODES, ids=[n[1] for n in NODES])
def test_executable_starts_reports_and_stops(package, exe, lifecycle, install_tree, domain_id):
    env = ros_env(install_tree, domain_id)
    mon = Monitor(domain_id)
    proc = start_node(install_tree, package, exe, env, [SIM_PARAMS])
    try:
        assert until(mon, lambda: any(k.endswith(exe) for k in mon.status), 20), \
            f'{exe}: no status on /diagnostics within 20 s'
        # parameters: every declared range is visible through the descriptor service
        params = importlib.import_module(f'{package}.{exe}').PARAMS
        ranged = [p for p in params if p.lo is not None]
        assert ranged, f'{exe} declares no ranged parameter'
        client = mon.node.create_client(DescribeParameters, f'/{exe}/describe_parameters')
        assert until(mon, client.service_is_ready, 10)
        future = client.call_async(DescribeParameters.Request(names=[p.name for p in params]))
        assert until(mon, future.done, 10)
        descriptors = {d.name: d for d in future.result().descriptors}
        for p in params:
            d = descriptors[p.name]
            assert d.description, f'{exe}.{p.name}: no description'
            if p.lo is not None:
                rng = d.floating_point_range or d.integer_range
                assert rng and rng[0].from_value == p.lo and rng[0].to_value == p.hi, p.name
        assert proc.poll() is None, f'{exe} exited early with {proc.returncode}'
    finally:
        code, seconds = stop_node(proc, timeout=60.0)
        mon.close()
    assert code == 0, f'{exe} exit code {code} after SIGINT ({seconds:.1f} s)'
