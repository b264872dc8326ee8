"""Hand-written gaits: the reference the learners are measured against (README, Fig. 14).

A gait is a cycle of joint-target index tuples ``(i1, ..., iN)``, one per 0.2 s control step,
held open-loop; each robot's gait and its description are in :mod:`btac_ros.robots.models`.
The flat action of an index tuple is its row-major index over ``positions ** N`` (for two
joints ``i1 * positions + i2``, as ``BinaryTreePolicy.grid((8, 8), ...)``).
"""
import numpy as np

from btac_ros.robots.models import model


def gait(robot):
    """Return the hand-written gait of ``robot``: a tuple of N-tuples of joint indices."""
    return model(robot).gait


def gait_action(robot, t, positions=8):
    """Return the flat (row-major) action of ``robot``'s gait pose at step ``t``."""
    cycle = gait(robot)
    pose = cycle[int(t) % len(cycle)]
    return int(np.ravel_multi_index(pose, (positions,) * len(pose)))


def run_gait(sim, steps, *, seed=None):
    """Run the gait of ``sim``'s robot on a :class:`CrawlerSim` for ``steps`` control steps.

    The sim is reset (with ``seed``) at the gait's last pose, then step t commands pose
    ``t mod len(cycle)`` as :func:`gait_action` does. Returns the cumulative encoder count
    after each step, int64[steps].
    """
    cycle = gait(sim.robot)
    sim.reset(seed=seed, start_index=cycle[-1])
    counts = np.empty(int(steps), dtype=np.int64)
    for t in range(int(steps)):
        counts[t] = sim.step_period(sim.index_angles(cycle[t % len(cycle)]))
    return counts
