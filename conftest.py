"""How the suite runs on several cores (pytest-xdist: ``make test`` runs ``-n 2``).

The graph tests (they start ROS nodes and wait on their traffic) are one unit of work,
run one after the other on one worker and scheduled first; every other test module is a
unit of its own (its module-scoped fixtures built once), spread over the workers beside
the graph.  The units are xdist's scopes (a LoadScopeScheduling whose scope of a test is
``graph`` or its module): xdist's own ``xdist_group`` marks do not work with pytest 9,
whose node ids no longer take the suffix they are carried in.  Without ``-n`` the order
is the only change: the graph tests first.
"""
import pytest

#: test modules that start nodes of the graph (they share the machine's DDS and wait on events)
GRAPH_MODULES = frozenset({
    'tests/test_campaign.py', 'tests/test_dashboard.py', 'tests/test_faults.py', 'tests/test_graph.py',
    'tests/test_nodes.py', 'tests/test_piezo_map.py', 'tests/test_rig_check.py', 'tests/test_ros_args.py',
    'tests/test_security.py', 'tests/test_state_topics.py', 'tests/test_supervisor.py',
})


def unit_of(nodeid: str) -> str:
    """The unit of work a test belongs to: ``graph`` or its module's path."""
    module = nodeid.split('::', 1)[0]
    return 'graph' if module in GRAPH_MODULES else module


def pytest_collection_modifyitems(config, items):
    items.sort(key=lambda item: unit_of(item.nodeid) != 'graph')    # stable: the graph first, else as collected


try:
    from xdist.scheduler import LoadScopeScheduling
except ImportError:                      # a venv without xdist: the suite runs in one process
    LoadScopeScheduling = None

if LoadScopeScheduling is not None:
    class GraphUnitScheduling(LoadScopeScheduling):
        """xdist's scope scheduling with the units above as scopes."""

        def _split_scope(self, nodeid: str) -> str:
            return unit_of(nodeid)

    def pytest_xdist_make_scheduler(config, log):
        return GraphUnitScheduling(config, log)
