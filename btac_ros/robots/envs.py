"""Gymnasium environments of the simulated crawlers (paper sec. 5), one per robot.

All wrap :class:`btac_ros.robots.crawler.CrawlerSim`, the same code the ROS simulator node
wraps. Registered as ``gym.make('btac_ros.robots.envs:CrawlerA-v0')`` (and ``CrawlerB-v0``,
``CrawlerC-v0``).
"""
from typing import Any, Optional, Sequence, Tuple

import gymnasium as gym
import numpy as np

from btac_ros.core.reward import clip_reward
from btac_ros.robots.crawler import CrawlerSim, ServoConfig
from btac_ros.robots.models import ROBOTS
from btac_ros.robots.spaces import check_modes, JointSpaces


class CrawlerEnv(gym.Env):
    """Move forward with N hobby-servo joints; reward = wheel pulses per 0.2 s step.

    N = 2 for Robots A and B (the paper's), 8 for Robot C; P = 8 positions per joint.

    ==================  ===================================================================
    Observation         ``obs='index'`` (default): MultiDiscrete([P] * N), the joint-target
                        indices (i1, ..., iN). ``obs='angle'``: Box(low, high, (N,),
                        float64), the joint angles in rad. As on the paper's robots the
                        reported joint state is the last *commanded* target;
                        ``measured=True`` reports the measured angle instead (as the nearest
                        index for ``obs='index'``).
    Action              ``action='discrete'`` (default): Discrete(P ** N), the row-major flat
                        index of (i1, ..., iN) (N = 2: ``a = 8 * i1 + i2``, as
                        ``BinaryTreePolicy.grid((8, 8), ...)``; N = 8: 8 ** 8 = 16.8 M).
                        ``action='multi'``: MultiDiscrete([P] * N) = (i1, ..., iN). Index i
                        of a joint is the angle ``low + i * (high - low) / (P - 1)``.
    Reward              Encoder pulses counted during the step (3 cm wheel, 200 pulses/rev,
                        about 0.047 cm per pulse), clipped to [-128, 127]; 0 when the body
                        does not move.
    Dynamics            The servos turn towards the targets at most ``max_speed`` rad/s
                        with at most ``max_torque`` N*m, for one control period (0.2 s = 48
                        physics steps at 240 Hz on A and B, 24 at 120 Hz on C); a jump of
                        more than 3 positions does not finish inside one step (hidden
                        state). PyBullet rigid-body contact with Coulomb friction.
                        ``variant`` > 0: a randomized robot (friction, masses, servo speed
                        and lag, lengths, joint offsets; :mod:`btac_ros.robots.variants`);
                        ``variant_scale`` K widens a held-out variant's ranges K times.
    Start               Every joint at an index drawn uniformly from 0..P-1 (``np_random``;
                        ``options={'start_index': (i1, ..., iN)}`` fixes them), the robot
                        at rest on the floor at the origin.
    Episode end         Never terminated (no goal, as in the paper); truncated after
                        ``max_episode_steps`` steps (default 3000, the paper's run length).
    Info                ``pulses`` (unclipped), ``encoder_count`` (cumulative),
                        ``distance`` (m, wheel travel), ``joint_positions`` (measured, rad).
    ==================  ===================================================================
    """

    metadata = {'render_modes': ['human'], 'render_fps': 5}

    def __init__(self, robot: Any = 'a', *, obs: str = 'index', action: str = 'discrete',
                 measured: bool = False, max_episode_steps: int = 3000,
                 servo: Optional[ServoConfig] = None, render_mode: Optional[str] = None,
                 urdf_path: Any = None, variant: int = 0,
                 variant_scale: float = 1.0) -> None:
        check_modes(obs, action)
        if render_mode not in (None, 'human'):
            raise ValueError(f"render_mode must be None or 'human', got {render_mode!r}")
        if int(max_episode_steps) != max_episode_steps or max_episode_steps < 1:
            raise ValueError(f'max_episode_steps must be an int >= 1, got {max_episode_steps!r}')
        self.render_mode = render_mode
        self.sim = CrawlerSim(robot, servo=servo, gui=render_mode == 'human',
                              urdf_path=urdf_path, variant=variant, variant_scale=variant_scale)
        self.robot = robot
        self.obs_mode = obs
        self.action_mode = action
        self.measured = bool(measured)
        self.max_episode_steps = int(max_episode_steps)
        low, high = self.sim.joint_limits
        self.spaces = JointSpaces(self.sim.n_joints, self.sim.servo.positions, low, high, obs,
                                  action)
        self.n_positions, self.n_joints = self.spaces.n_positions, self.spaces.n_joints
        self._shape, self.n_actions = self.spaces.shape, self.spaces.n_actions
        self.observation_space = self.spaces.observation_space
        self.action_space = self.spaces.action_space
        k = self.n_joints
        self._index: np.ndarray = np.zeros(k, dtype=np.int64)
        self._t = 0
        self._count = 0

    def decode_action(self, action: Any) -> np.ndarray:
        """Return the joint indices (i1, ..., iN), int64[N], of ``action`` (ValueError if bad)."""
        return self.spaces.decode(action)

    def encode_action(self, index: Sequence[int]) -> int:
        """Return the flat (row-major) action of the joint indices ``index``."""
        return self.spaces.encode(index)

    def _observe(self):
        if self.measured:
            q = self.sim.joint_positions()
            if self.obs_mode == 'angle':
                low, high = self.sim.joint_limits
                return np.clip(q, low, high)
            return self.sim.servo.angle_to_index(q)
        if self.obs_mode == 'angle':
            return self.sim.index_angles(self._index)
        return self._index.copy()

    def _info(self, pulses):
        return {'pulses': pulses, 'encoder_count': self._count,
                'distance': self.sim.wheel.distance,
                'joint_positions': self.sim.joint_positions()}

    def reset(self, *, seed: Optional[int] = None,
              options: Optional[dict] = None) -> Tuple[np.ndarray, dict]:
        """Start a new run: joints at random indices, robot at rest at the origin.

        ``options={'start_index': (i1, ..., iN)}`` starts at those indices instead.
        """
        super().reset(seed=seed)
        start = self.np_random.integers(0, self.n_positions, size=self.n_joints)
        if options and options.get('start_index') is not None:
            start = options['start_index']
        self.sim.reset(start_index=start)
        self._index = self.sim.start_index
        self._t = 0
        self._count = self.sim.encoder_count()
        return self._observe(), self._info(0)

    def step(self, action: Any) -> Tuple[np.ndarray, float, bool, bool, dict]:
        """Command the targets of ``action`` for one control period; reward = clipped pulses."""
        index = self.decode_action(action)
        self._index = index
        count = self.sim.step_period(self.sim.index_angles(index))
        pulses = count - self._count
        self._count = count
        self._t += 1
        truncated = self._t >= self.max_episode_steps
        return self._observe(), float(clip_reward(pulses)), False, truncated, self._info(pulses)

    def render(self) -> None:
        """Nothing to do: with ``render_mode='human'`` the PyBullet window shows the robot."""
        return None

    def close(self) -> None:
        """Close the physics client."""
        self.sim.close()


class CrawlerAEnv(CrawlerEnv):
    """Robot A (box body, two-link arm); see :class:`CrawlerEnv`."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('a', **kwargs)


class CrawlerBEnv(CrawlerEnv):
    """Robot B (two boxes, bend and twist joints); see :class:`CrawlerEnv`."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('b', **kwargs)


class CrawlerCEnv(CrawlerEnv):
    """Robot C (quadruped, a hip and a knee per leg: 8 joints); see :class:`CrawlerEnv`."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('c', **kwargs)


ENV_CLASSES = {'a': CrawlerAEnv, 'b': CrawlerBEnv, 'c': CrawlerCEnv}
"""The env class of each robot of :data:`btac_ros.robots.models.ROBOTS`."""
ENV_IDS = {robot: f'Crawler{robot.upper()}-v0' for robot in ROBOTS}
"""Gymnasium id of each robot's env: {'a': 'CrawlerA-v0', ...}."""

# gym.make('btac_ros.robots.envs:CrawlerA-v0') imports this module and finds these ids.
for _robot, _cls in ENV_CLASSES.items():
    gym.register(ENV_IDS[_robot], entry_point=_cls)
