"""The modified puddle world of the paper (Fig. 1, sec. 2.2) as a Gymnasium env.

The module-level constants and pure scalar functions (``segment_distance``,
``puddle_depth``, ``reward_at``, ``is_goal``, ``action_direction``, ``move``) define
the task once. ``move``, ``is_goal``, ``action_direction`` and ``segment_distance`` use
only ``math``, plain floats and this module's constants, so ``btac_ros.puddle.kernels``
compiles them with numba as they are: keep them that way. Importing the module
registers the env as ``ENV_ID`` with Gymnasium.
"""
import math

import gymnasium as gym
from gymnasium.envs.registration import register, registry
from gymnasium import spaces
import numpy as np

from btac_ros.core.validation import check_action, check_n_actions, check_positive_int

STEP = 0.05
"""Length of one move (paper: "approximately 0.05")."""
NOISE_SD = 0.01
"""Standard deviation of the Gaussian noise added to each coordinate."""
PUDDLES = ((0.1, 0.75, 0.45, 0.75), (0.45, 0.4, 0.45, 0.8))
"""Puddle axes as segments (x0, y0, x1, y1)."""
PUDDLE_RADIUS = 0.1
"""Half-width of each capsule-shaped puddle around its segment."""
PENALTY = 400.0
"""Cost per unit of depth into a puddle."""
GOAL_SUM = 1.9
"""Goal region: x + y >= GOAL_SUM (the upper-right corner triangle)."""
MAX_EPISODE_STEPS = 10_000
"""Default step cap; reaching it truncates (the learner bootstraps)."""


def segment_distance(px, py, x0, y0, x1, y1):
    """Return the Euclidean distance from point (px, py) to segment (x0, y0)-(x1, y1)."""
    dx = x1 - x0
    dy = y1 - y0
    length_sq = dx * dx + dy * dy
    if length_sq == 0.0:
        t = 0.0
    else:
        t = ((px - x0) * dx + (py - y0) * dy) / length_sq
        t = min(1.0, max(0.0, t))
    return math.hypot(px - (x0 + t * dx), py - (y0 + t * dy))


def puddle_depth(x, y):
    """Return the summed depth of (x, y) into the puddles.

    depth = sum over puddles of max(0, PUDDLE_RADIUS - distance to the puddle's
    segment), i.e. the distance to the nearest edge, counted for each puddle
    entered (sec. 2.2: "either or both of the two oval puddles").
    """
    depth = 0.0
    for x0, y0, x1, y1 in PUDDLES:
        depth += max(0.0, PUDDLE_RADIUS - segment_distance(x, y, x0, y0, x1, y1))
    return depth


def reward_at(x, y):
    """Return the reward for entering (x, y): -1 - PENALTY * puddle_depth(x, y)."""
    return -1.0 - PENALTY * puddle_depth(x, y)


def is_goal(x, y):
    """Return True when (x, y) is in the goal region x + y >= GOAL_SUM."""
    return x + y >= GOAL_SUM


def action_direction(k, m):
    """Return the displacement (dx, dy) of action k of m: STEP at angle 2*pi*k/m.

    k = 0 moves along +x; k increases counter-clockwise.
    """
    angle = 2.0 * math.pi * k / m
    return STEP * math.cos(angle), STEP * math.sin(angle)


def move(x, y, dx, dy, noise_x, noise_y):
    """Return the next position: (x + dx + noise_x, y + dy + noise_y) clipped to [0, 1]^2.

    Noise is added before clipping, so the agent never leaves the unit square.
    """
    nx = min(1.0, max(0.0, x + dx + noise_x))
    ny = min(1.0, max(0.0, y + dy + noise_y))
    return nx, ny


class PuddleWorldEnv(gym.Env):
    """Modified puddle world with ``n_actions`` evenly spread move directions.

    ==================  ==========================================================
    Observation         ``Box(0, 1, (2,), float64)``: position (x, y).
    Action              ``Discrete(n_actions)``: action k moves STEP = 0.05 in
                        direction 2*pi*k/n_actions (k = 0 is +x, counter-clockwise).
    Dynamics            (x, y) <- clip((x, y) + STEP*(cos, sin) + N(0, NOISE_SD^2 I),
                        0, 1); noise sd 0.01 on each coordinate.
    Reward              -1 - PENALTY * puddle_depth(next state), PENALTY = 400;
                        depth = sum over the two capsules (radius 0.1 around
                        (0.1, 0.75)-(0.45, 0.75) and (0.45, 0.4)-(0.45, 0.8)) of
                        max(0, 0.1 - distance to the capsule's axis).
    Start               uniform over the non-goal states (rejection sampling of
                        uniform [0, 1]^2 until x + y < 1.9), or ``options['state']``.
    Termination         the next state satisfies x + y >= GOAL_SUM = 1.9.
    Truncation          after ``max_episode_steps`` steps (default 10_000).
    ``info``            ``{'puddle_depth': depth of the next state}``.
    ==================  ==========================================================

    Details the paper leaves open, and what is chosen here:

    * goal test: applied to the state entered (the next state), x + y >= 1.9;
    * puddle penalty: charged at the state entered, also on the step that
      reaches the goal;
    * step cap: 10_000 steps, reported as ``truncated`` (not ``terminated``), so
      learners bootstrap on the last state;
    * noise: added to the move before clipping to [0, 1]^2;
    * start: uniform over non-goal states by rejection sampling, drawn from the
      env's ``np_random`` (seeded by ``reset(seed=...)``).

    Random draws: each start attempt takes ``np_random.uniform(0, 1, 2)``; each
    step takes ``np_random.normal(0, NOISE_SD, 2)`` (x then y). The observation
    is float64.
    """

    metadata = {'render_modes': []}

    def __init__(self, n_actions=4, max_episode_steps=MAX_EPISODE_STEPS):
        self.n_actions = check_n_actions(n_actions)
        self.max_episode_steps = check_positive_int(max_episode_steps, 'max_episode_steps')
        self.observation_space = spaces.Box(0.0, 1.0, shape=(2,), dtype=np.float64)
        self.action_space = spaces.Discrete(self.n_actions)
        self._directions = [action_direction(k, self.n_actions) for k in range(self.n_actions)]
        self._pos = None
        self._steps = 0

    def reset(self, *, seed=None, options=None):
        """Start an episode at a uniform non-goal state (or ``options['state']``)."""
        super().reset(seed=seed)
        if options is not None and 'state' in options:
            state = np.asarray(options['state'], dtype=np.float64)
            if state.shape != (2,) or not np.all(np.isfinite(state)) \
                    or np.any(state < 0.0) or np.any(state > 1.0):
                raise ValueError(
                    f"options['state'] must be 2 finite numbers in [0, 1], got {state!r}")
            if is_goal(state[0], state[1]):
                raise ValueError(f"options['state'] {state!r} is inside the goal region")
            x, y = float(state[0]), float(state[1])
        else:
            while True:
                x, y = (float(v) for v in self.np_random.uniform(0.0, 1.0, 2))
                if not is_goal(x, y):
                    break
        self._pos = (x, y)
        self._steps = 0
        return np.array(self._pos, dtype=np.float64), {}

    def step(self, action):
        """Move, then return (observation, reward, terminated, truncated, info)."""
        if self._pos is None:
            raise RuntimeError('PuddleWorldEnv.step() called before reset()')
        k = check_action(action, self.n_actions)
        dx, dy = self._directions[k]
        noise_x, noise_y = self.np_random.normal(0.0, NOISE_SD, 2)
        x, y = move(self._pos[0], self._pos[1], dx, dy, float(noise_x), float(noise_y))
        self._pos = (x, y)
        self._steps += 1
        depth = puddle_depth(x, y)
        reward = -1.0 - PENALTY * depth    # = reward_at(x, y)
        terminated = is_goal(x, y)
        truncated = not terminated and self._steps >= self.max_episode_steps
        return (np.array(self._pos, dtype=np.float64), reward, terminated, truncated,
                {'puddle_depth': depth})


ENV_ID = 'btac_ros/PuddleWorld-v0'
"""Gymnasium id: ``gymnasium.make(ENV_ID, n_actions=64)`` once this module is imported; the
step cap is the env's own ``max_episode_steps`` argument, so no TimeLimit wrapper is added."""

if ENV_ID not in registry:
    register(id=ENV_ID, entry_point='btac_ros.puddle.env:PuddleWorldEnv')
