"""Golden runs: Robots A and B stay bit for bit the same through the N-joint code.

The hashes were taken from the 2-joint code before the N-joint change: 200 gait steps from the
gait's last pose, then 200 uniformly random actions after ``reset(seed=7)``, through
``CrawlerEnv``. A change that moves any encoder count, or any joint angle by more than 1e-6 rad,
fails here.
"""
import hashlib

import numpy as np
import pytest

from btac_ros.robots.envs import CrawlerEnv
from btac_ros.robots.gaits import gait, gait_action

# robot: (SHA-256 prefix of the int64 counts, of the joint angles rounded to 1e-6 rad,
#         count after the gait, count at the end)
GOLDEN = {
    'a': ('af3966f7b61caed9', 'f565b7ef2aea14f3', 6202, -424),
    'b': ('27eaadeaf293149a', '92ba6a8924e67d75', 2805, -99),
}


def _golden_run(robot):
    env = CrawlerEnv(robot)
    counts, joints = [], []
    try:
        env.reset(seed=0, options={'start_index': gait(robot)[-1]})
        for t in range(200):
            info = env.step(gait_action(robot, t))[4]
            counts.append(info['encoder_count'])
            joints.append(info['joint_positions'])
        env.reset(seed=7)
        rng = np.random.default_rng(7)
        for _ in range(200):
            info = env.step(int(rng.integers(0, 64)))[4]
            counts.append(info['encoder_count'])
            joints.append(info['joint_positions'])
    finally:
        env.close()
    return np.array(counts, dtype=np.int64), np.array(joints, dtype=np.float64)


@pytest.mark.parametrize('robot', sorted(GOLDEN))
def test_two_joint_robots_are_unchanged(robot):
    counts, joints = _golden_run(robot)
    counts_sha, joints_sha, after_gait, end = GOLDEN[robot]
    assert (int(counts[199]), int(counts[-1])) == (after_gait, end)
    assert hashlib.sha256(counts.tobytes()).hexdigest()[:16] == counts_sha
    assert hashlib.sha256(np.round(joints, 6).tobytes()).hexdigest()[:16] == joints_sha
