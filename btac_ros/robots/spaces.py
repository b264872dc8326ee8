"""The Gymnasium spaces of N joints with P target positions each, and the action coding.

One helper for both envs (:class:`btac_ros.robots.envs.CrawlerEnv` in process and
:class:`btac_ros.ros.gym_env.RosRobotEnv` over ROS): ``obs='index'`` is MultiDiscrete([P] * N)
and ``obs='angle'`` a Box over the joint ranges; ``action='discrete'`` is Discrete(P ** N),
the row-major flat index of (i1, ..., iN), and ``action='multi'`` MultiDiscrete([P] * N).
"""
from typing import Any, Sequence

from gymnasium import spaces
import numpy as np
import numpy.typing as npt

OBSERVATIONS = ('index', 'angle')
ACTIONS = ('discrete', 'multi')


def check_modes(obs: str, action: str) -> None:
    """Raise ValueError unless ``obs`` and ``action`` name a space."""
    if obs not in OBSERVATIONS:
        raise ValueError(f"obs must be 'index' or 'angle', got {obs!r}")
    if action not in ACTIONS:
        raise ValueError(f"action must be 'discrete' or 'multi', got {action!r}")


class JointSpaces:
    """The observation and action spaces of ``n_joints`` joints of ``positions`` each."""

    def __init__(self, n_joints: int, positions: int, low: npt.ArrayLike, high: npt.ArrayLike,
                 obs: str = 'index', action: str = 'discrete') -> None:
        check_modes(obs, action)
        n, k = int(positions), int(n_joints)
        self.action_mode = action
        self.n_positions, self.n_joints = n, k
        self.shape = (n,) * k
        self.n_actions = n ** k
        self.observation_space = spaces.MultiDiscrete([n] * k) if obs == 'index' else \
            spaces.Box(np.asarray(low, float), np.asarray(high, float), shape=(k,),
                       dtype=np.float64)
        self.action_space = spaces.Discrete(self.n_actions) if action == 'discrete' else \
            spaces.MultiDiscrete([n] * k)

    def decode(self, action: Any) -> np.ndarray:
        """Return the joint indices (i1, ..., iN), int64[N], of ``action`` (ValueError if bad)."""
        n, k, top = self.n_positions, self.n_joints, self.n_actions - 1
        a = np.asarray(action)
        if self.action_mode == 'discrete':
            if a.shape != () or not np.issubdtype(a.dtype, np.integer) or \
                    isinstance(action, (bool, np.bool_)):
                raise ValueError(f'action must be an int in 0..{top}, got {action!r}')
            flat = int(a)
            if not 0 <= flat <= top:
                raise ValueError(f'action must be an int in 0..{top}, got {action!r}')
            return np.array(np.unravel_index(flat, self.shape), dtype=np.int64)
        if a.shape != (k,) or not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f'action must be {k} ints in 0..{n - 1}, got {action!r}')
        if np.any(a < 0) or np.any(a >= n):
            raise ValueError(f'action must be {k} ints in 0..{n - 1}, got {action!r}')
        return a.astype(np.int64)

    def encode(self, index: Sequence[int]) -> int:
        """Return the flat (row-major) action of the joint indices ``index``."""
        return int(np.ravel_multi_index(tuple(index), self.shape))
