"""Graph-level test fixtures: the colcon install tree, an own ROS domain per test,
localhost-only discovery (no cross-talk between parallel runs or machines)."""
import itertools
import os

import pytest

from paths import INSTALL
_counter = itertools.count()
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


@pytest.fixture
def domain_id():
    """A ROS domain of this test alone: 8 blocks of 25 by process id, one per test."""
    return 1 + (os.getpid() % 8) * 25 + next(_counter) % 25


@pytest.fixture(scope='session')
def install_tree():
    if not (INSTALL / 'hgb_sensors').exists():
        pytest.fail(f'no colcon install tree at {INSTALL}: run `make setup` (make test does)')
    return INSTALL
