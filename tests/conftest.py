"""Graph-level test fixtures: the colcon install tree, an own ROS domain per test,
localhost-only discovery (no cross-talk between parallel runs or machines)."""
import os

import pytest
from paths import INSTALL

from hgb_core.domains import claim

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


@pytest.fixture
def domain_id():
    """A ROS domain of this test alone, claimed under a lock (hgb_core.domains: never
    another run's, never the rig's), held by the nodes the test starts until they exit."""
    with claim() as c:
        yield c.domain


@pytest.fixture(scope='session')
def install_tree():
    if not (INSTALL / 'hgb_sensors').exists():
        pytest.fail(f'no colcon install tree at {INSTALL}: run `make setup` (make test does)')
    return INSTALL
