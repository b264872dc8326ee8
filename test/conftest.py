"""Test-wide set-up: every ROS process a test starts stays on loopback in its own domain.

A failing test's node logs (every ``*.log`` under its ``tmp_path``) are added to its report
and copied to ``runs/test-logs/<test>/``, so a flake can be read afterwards. At the end of
the session the Fast DDS shared-memory files of killed nodes are removed.
"""
import os
import pathlib
import random
import re
import shutil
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
    from btac_ros.cli import hosts
    pytest.fail(f'running as root, but network namespaces do not work: {hosts.unavailable()}')


LOG_TAIL = 200  # lines of each node log in a failure report
LOG_DIR = pathlib.Path(__file__).resolve().parents[1] / 'runs' / 'test-logs'


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    tmp = item.funcargs.get('tmp_path') if hasattr(item, 'funcargs') else None
    if not report.failed or tmp is None:
        return
    logs = sorted(pathlib.Path(tmp).rglob('*.log'))
    keep = LOG_DIR / re.sub(r'[^\w.-]+', '_', item.nodeid)
    for log in logs:
        lines = log.read_text(errors='replace').splitlines()
        report.sections.append((f'node log {log.relative_to(tmp)} (last {LOG_TAIL} lines)',
                                '\n'.join(lines[-LOG_TAIL:])))
        target = keep / log.relative_to(tmp)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(log, target)
    if logs:
        report.sections.append(('node logs kept', str(keep)))


def pytest_sessionfinish(session):
    from btac_ros.control.processes import remove_stale_shm
    remove_stale_shm()


@pytest.fixture(scope='session')
def ray_instance():
    """One local Ray instance (2 CPUs) for every test of the ray executor; shut down at the end.

    Starting Ray takes most of such a test's time, so the tests share it.
    """
    ray = pytest.importorskip('ray', reason="Ray not installed (pip install '.[cluster]')")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()
