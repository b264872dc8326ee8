"""Golden values: published 2-joint results stay bit for bit the same.

The hashes were taken from the code before the N-joint and layout changes; a change that
moves any number of these runs fails here.
"""
import hashlib

import pytest

from btac_ros.cli import graph
from ros_helpers import fresh_domain

pytestmark = pytest.mark.timeout(120)

# (robot, algorithm, seed): SHA-256 of steps.csv of a 300-step lockstep `btac graph` run.
GRAPH_STEPS_SHA256 = {
    ('a', 'btac', 3): '0ccd79a75187786414f7464a55ce0464b73b9497e95c61c47c32f237c9b74f84',
    ('b', 'flat', 5): 'd5ecbf455f472072c5b49c1f97298365ccbb602ec5666556cd4b59fb121c350d',
}


@pytest.mark.parametrize('robot, algorithm, seed', sorted(GRAPH_STEPS_SHA256))
def test_two_joint_graph_steps_csv_is_unchanged(tmp_path, robot, algorithm, seed):
    code, _ = graph.run_graph(graph.GraphRun(
            robot, 300, seed, tmp_path, algorithm=algorithm, progress=False,
            domain_id=fresh_domain()))
    assert code == 0, (tmp_path / 'learner.log').read_text()
    digest = hashlib.sha256((tmp_path / 'steps.csv').read_bytes()).hexdigest()
    assert digest == GRAPH_STEPS_SHA256[(robot, algorithm, seed)]
