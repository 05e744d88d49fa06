"""How the suite runs on several cores (pytest-xdist: ``make test`` runs ``-n 3``).

The graph tests (they start ROS nodes and wait on their traffic, each in a ROS domain of
its own) are two units of work of about equal length, each run one test after the other
on one worker, and scheduled first; every other test module is a unit of its own (its
module-scoped fixtures built once), spread over the workers beside the graph.  The graph
tests use about half a core (they wait on real-time traffic), so a third worker fills
the rest of two cores with the CPU tests.  The units are xdist's scopes (a LoadScopeScheduling whose scope of a test is
``graph`` or its module): xdist's own ``xdist_group`` marks do not work with pytest 9,
whose node ids no longer take the suffix they are carried in.  Without ``-n`` the order
is the only change: the graph tests first.
"""

#: test modules that start nodes of the graph (they share the machine's DDS and wait on events), in two
#: units of about 240 s each on a quiet 2-core machine (--durations)
GRAPH_UNITS = {
    'graph-1': frozenset({'tests/test_campaign.py', 'tests/test_supervisor.py', 'tests/test_rig_check.py',
                          'tests/test_ros_args.py'}),
    'graph-2': frozenset({'tests/test_dashboard.py', 'tests/test_faults.py', 'tests/test_graph.py',
                          'tests/test_nodes.py', 'tests/test_piezo_map.py', 'tests/test_security.py',
                          'tests/test_state_topics.py'}),
}
GRAPH_MODULES = frozenset().union(*GRAPH_UNITS.values())


def unit_of(nodeid: str) -> str:
    """The unit of work a test belongs to: ``graph-1``, ``graph-2`` or its module's path."""
    module = nodeid.split('::', 1)[0]
    return next((unit for unit, modules in GRAPH_UNITS.items() if module in modules), module)


def pytest_collection_modifyitems(config, items):
    # stable: the graph units first, else as collected
    items.sort(key=lambda item: not unit_of(item.nodeid).startswith('graph-'))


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
