"""Test-wide set-up: every ROS process a test starts stays on loopback in its own domain."""
import os
import random
import tempfile

import pytest

_LOG_DIR = tempfile.mkdtemp(prefix='btac_test_roslog_')

# One domain per test run (1-90), inherited by every child process a test starts.
os.environ['ROS_DOMAIN_ID'] = str(random.SystemRandom().randint(1, 90))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_LOG_DIR'] = _LOG_DIR
os.environ.setdefault('MPLBACKEND', 'Agg')


@pytest.fixture(scope='module')
def sims():
    """One CrawlerSim per robot, shared by a test module (physics clients are slow to make)."""
    from btac_ros.robots.crawler import CrawlerSim
    from btac_ros.robots.models import ROBOTS
    made = {r: CrawlerSim(r) for r in ROBOTS}
    yield made
    for sim in made.values():
        sim.close()


@pytest.fixture
def namespaces_must_work():
    """Fail: as root the two-host tests must run, yet network namespaces cannot be made."""
    from btac_ros.experiments import hosts
    pytest.fail(f'running as root, but network namespaces do not work: {hosts.unavailable()}')
