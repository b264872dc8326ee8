"""Hand-written gaits: the reference the learners are measured against (README, Fig. 14).

A gait is a cycle of joint-target index pairs ``(i1, i2)``, one per 0.2 s control step,
held open-loop (the servos often do not finish a move inside one step; the gait is tuned
with that lag).

Robot A (joint1 = shoulder, positive = tip down; joint2 = elbow, positive = tip back)::

    (0, 0) tip up and forward -> (5, 0) press it down -> (5, 7) pull it back (drags the
    body forward) -> (0, 7) lift it -> repeat

Robot B (joint1 = bend, positive = middle up; joint2 = twist, 3 and 4 = untwisted)::

    (2, 3) flat -> (7, 3) bend up while the nose pad grips (pulls the rear box forward)
    -> (7, 7) twist onto a skid -> (2, 7) straighten (pushes the front box forward)
    -> then the same with the opposite twist: (2, 4) (7, 4) (7, 0) (2, 0)

Alternating the twist direction cancels the yaw each half of the cycle adds.
"""
import numpy as np

GAITS = {
    'a': ((0, 0), (5, 0), (5, 7), (0, 7)),
    'b': ((2, 3), (7, 3), (7, 7), (2, 7), (2, 4), (7, 4), (7, 0), (2, 0)),
}


def gait(robot):
    """Return the hand-written gait of ``robot``: a tuple of (i1, i2) index pairs."""
    if robot not in GAITS:
        raise ValueError(f"robot must be 'a' or 'b', got {robot!r}")
    return GAITS[robot]


def gait_action(robot, t, positions=8):
    """Return the flat action ``i1 * positions + i2`` of ``robot``'s gait at step ``t``."""
    cycle = gait(robot)
    i1, i2 = cycle[int(t) % len(cycle)]
    return i1 * positions + i2


def run_gait(sim, steps, *, seed=None):
    """Run ``robot``'s gait on a :class:`CrawlerSim` for ``steps`` control steps.

    The sim is reset (with ``seed``) at the gait's last pose, then step t commands pose
    ``t mod len(cycle)`` as :func:`gait_action` does. Returns the cumulative encoder count
    after each step, int64[steps].
    """
    cycle = gait(sim.robot)
    sim.reset(seed=seed, start_index=cycle[-1])
    angles = sim.position_angles
    counts = np.empty(int(steps), dtype=np.int64)
    for t in range(int(steps)):
        i1, i2 = cycle[t % len(cycle)]
        counts[t] = sim.step_period(angles[(0, 1), (i1, i2)])
    return counts
