"""Gymnasium environments of the simulated crawlers (paper sec. 5), one per robot.

Both wrap :class:`btac_ros.robots.crawler.CrawlerSim`, the same code the ROS simulator node
wraps. Registered as ``gym.make('btac_ros.robots.envs:CrawlerA-v0')`` (and ``CrawlerB-v0``).
"""
import gymnasium as gym
from gymnasium import spaces
import numpy as np

from btac_ros.robots.crawler import CrawlerSim
from btac_ros.robots.encoder import clip_pulses


class CrawlerEnv(gym.Env):
    """Move forward with two hobby-servo joints; reward = wheel pulses per 0.2 s step.

    ==================  ===================================================================
    Observation         ``obs='index'`` (default): MultiDiscrete([8, 8]), the joint-target
                        indices (i1, i2). ``obs='angle'``: Box(low, high, (2,), float64),
                        the joint angles in rad. As on the paper's robots the reported joint
                        state is the last *commanded* target; ``measured=True`` reports the
                        measured angle instead (as the nearest index for ``obs='index'``).
    Action              ``action='discrete'`` (default): Discrete(64), ``a = 8 * i1 + i2``
                        (row-major, as ``BinaryTreePolicy.grid((8, 8), ...)``).
                        ``action='multi'``: MultiDiscrete([8, 8]) = (i1, i2). Index i of a
                        joint is the angle ``low + i * (high - low) / 7``.
    Reward              Encoder pulses counted during the step (3 cm wheel, 200 pulses/rev,
                        about 0.047 cm per pulse), clipped to [-128, 127]; 0 when the body
                        does not move.
    Dynamics            The servos turn towards the targets at most ``max_speed`` rad/s
                        with at most ``max_torque`` N*m, for one control period (0.2 s = 48
                        physics steps at 240 Hz); a jump of more than 3 positions does not
                        finish inside one step (hidden state). PyBullet rigid-body contact
                        with Coulomb friction.
    Start               Both joints at an index pair drawn uniformly from the 8 x 8 pairs
                        (``np_random``; ``options={'start_index': (i1, i2)}`` fixes it),
                        the robot at rest on the floor at the origin.
    Episode end         Never terminated (no goal, as in the paper); truncated after
                        ``max_episode_steps`` steps (default 3000, the paper's run length).
    Info                ``pulses`` (unclipped), ``encoder_count`` (cumulative),
                        ``distance`` (m, wheel travel), ``joint_positions`` (measured, rad).
    ==================  ===================================================================
    """

    metadata = {'render_modes': ['human'], 'render_fps': 5}

    def __init__(self, robot='a', *, obs='index', action='discrete', measured=False,
                 max_episode_steps=3000, servo=None, render_mode=None, urdf_path=None):
        if obs not in ('index', 'angle'):
            raise ValueError(f"obs must be 'index' or 'angle', got {obs!r}")
        if action not in ('discrete', 'multi'):
            raise ValueError(f"action must be 'discrete' or 'multi', got {action!r}")
        if render_mode not in (None, 'human'):
            raise ValueError(f"render_mode must be None or 'human', got {render_mode!r}")
        if int(max_episode_steps) != max_episode_steps or max_episode_steps < 1:
            raise ValueError(f'max_episode_steps must be an int >= 1, got {max_episode_steps!r}')
        self.render_mode = render_mode
        self.sim = CrawlerSim(robot, servo=servo, gui=render_mode == 'human',
                              urdf_path=urdf_path)
        self.robot = robot
        self.obs_mode = obs
        self.action_mode = action
        self.measured = bool(measured)
        self.max_episode_steps = int(max_episode_steps)
        n = self.sim.servo.positions
        self.n_positions = n
        self._angles = self.sim.position_angles
        low, high = self.sim.joint_limits
        if obs == 'index':
            self.observation_space = spaces.MultiDiscrete([n, n])
        else:
            self.observation_space = spaces.Box(low, high, shape=(2,), dtype=np.float64)
        if action == 'discrete':
            self.action_space = spaces.Discrete(n * n)
        else:
            self.action_space = spaces.MultiDiscrete([n, n])
        self._index = np.zeros(2, dtype=np.int64)
        self._t = 0
        self._count = 0

    def decode_action(self, action):
        """Return the index pair (i1, i2), int64[2], of ``action`` (ValueError if invalid)."""
        n = self.n_positions
        a = np.asarray(action)
        if self.action_mode == 'discrete':
            if a.shape != () or not np.issubdtype(a.dtype, np.integer) or \
                    isinstance(action, (bool, np.bool_)):
                raise ValueError(f'action must be an int in 0..{n * n - 1}, got {action!r}')
            flat = int(a)
            if not 0 <= flat < n * n:
                raise ValueError(f'action must be an int in 0..{n * n - 1}, got {action!r}')
            return np.array(divmod(flat, n), dtype=np.int64)
        if a.shape != (2,) or not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f'action must be two ints in 0..{n - 1}, got {action!r}')
        if np.any(a < 0) or np.any(a >= n):
            raise ValueError(f'action must be two ints in 0..{n - 1}, got {action!r}')
        return a.astype(np.int64)

    def _observe(self):
        if self.measured:
            q = self.sim.joint_positions()
            if self.obs_mode == 'angle':
                low, high = self.sim.joint_limits
                return np.clip(q, low, high)
            return self.sim.servo.angle_to_index(q)
        if self.obs_mode == 'angle':
            return self._angles[(0, 1), self._index]
        return self._index.copy()

    def _info(self, pulses):
        return {'pulses': pulses, 'encoder_count': self._count,
                'distance': self.sim.encoder.distance,
                'joint_positions': self.sim.joint_positions()}

    def reset(self, *, seed=None, options=None):
        """Start a new run: joints at a random index pair, robot at rest at the origin.

        ``options={'start_index': (i1, i2)}`` starts at that index pair instead.
        """
        super().reset(seed=seed)
        start = self.np_random.integers(0, self.n_positions, size=2)
        if options and options.get('start_index') is not None:
            start = options['start_index']
        self.sim.reset(start_index=start)
        self._index = self.sim.start_index
        self._t = 0
        self._count = self.sim.encoder_count()
        return self._observe(), self._info(0)

    def step(self, action):
        """Command the targets of ``action`` for one control period; reward = clipped pulses."""
        index = self.decode_action(action)
        self._index = index
        count = self.sim.step_period(self._angles[(0, 1), index])
        pulses = count - self._count
        self._count = count
        self._t += 1
        truncated = self._t >= self.max_episode_steps
        return self._observe(), float(clip_pulses(pulses)), False, truncated, self._info(pulses)

    def render(self):
        """Nothing to do: with ``render_mode='human'`` the PyBullet window shows the robot."""
        return None

    def close(self):
        """Close the physics client."""
        self.sim.close()


class CrawlerAEnv(CrawlerEnv):
    """Robot A (box body, two-link arm); see :class:`CrawlerEnv`."""

    def __init__(self, **kwargs):
        super().__init__('a', **kwargs)


class CrawlerBEnv(CrawlerEnv):
    """Robot B (two boxes, bend and twist joints); see :class:`CrawlerEnv`."""

    def __init__(self, **kwargs):
        super().__init__('b', **kwargs)


# gym.make('btac_ros.robots.envs:CrawlerA-v0') imports this module and finds these ids.
gym.register('CrawlerA-v0', entry_point=CrawlerAEnv)
gym.register('CrawlerB-v0', entry_point=CrawlerBEnv)
