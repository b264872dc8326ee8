"""Hobby servo model: 8 target angles per joint, limited speed and torque.

A hobby servo takes an angular position command and turns towards it at a bounded speed
with a bounded torque. The paper's robots (sec. 5) feed the command back as the joint angle,
so a jump of more than 3 positions, which the servo cannot finish inside one 0.2 s control
period, makes the agent's state wrong for a while: the hidden-state effect. Its strength is set
by ``max_speed``: at the default, a 3-position jump finishes inside one period and a 4-position
jump does not.
"""
from dataclasses import dataclass
import math

import numpy as np


def _pair(value, name):
    """Return ``value`` as a tuple of two finite floats (a scalar applies to both joints)."""
    arr = np.broadcast_to(np.asarray(value, dtype=np.float64), (2,))
    if not np.all(np.isfinite(arr)):
        raise ValueError(f'ServoConfig.{name} must be finite, got {value!r}')
    return (float(arr[0]), float(arr[1]))


@dataclass(frozen=True)
class ServoConfig:
    """Servo settings shared by both joints of a crawler.

    Attributes
    ----------
    positions : int
        Number of target angles per joint (the paper: 8, indices 0..7).
    low, high : float or (float, float)
        Angle range per joint in rad; index 0 is ``low``, index ``positions - 1`` is ``high``.
    max_speed : float
        Servo speed limit in rad/s (> 0). Lower means a stronger hidden-state effect.
    max_torque : float
        Servo torque limit in N*m (> 0).

    """

    positions: int = 8
    low: tuple = (-0.7, -0.7)
    high: tuple = (0.7, 0.7)
    max_speed: float = 3.5
    max_torque: float = 0.3

    def __post_init__(self):
        if isinstance(self.positions, bool) or not isinstance(self.positions, (int, np.integer)):
            raise ValueError(f'ServoConfig.positions must be an int, got {self.positions!r}')
        if self.positions < 2:
            raise ValueError(f'ServoConfig.positions must be >= 2, got {self.positions}')
        low, high = _pair(self.low, 'low'), _pair(self.high, 'high')
        for j in range(2):
            if not low[j] < high[j]:
                raise ValueError(
                    f'ServoConfig.low must be < ServoConfig.high for joint {j + 1}, '
                    f'got low={low[j]} high={high[j]}')
        for name in ('max_speed', 'max_torque'):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f'ServoConfig.{name} must be a finite number > 0, got {value!r}')
        object.__setattr__(self, 'positions', int(self.positions))
        object.__setattr__(self, 'low', low)
        object.__setattr__(self, 'high', high)
        object.__setattr__(self, 'max_speed', float(self.max_speed))
        object.__setattr__(self, 'max_torque', float(self.max_torque))

    def position_angles(self):
        """Return the target angles, float64[2, positions], evenly spread over [low, high]."""
        return np.linspace(self.low, self.high, self.positions, axis=1)

    def index_to_angle(self, indices):
        """Return the angles (rad) of the index pair ``indices`` (ValueError if out of range)."""
        i = np.asarray(indices)
        if i.shape != (2,) or not np.issubdtype(i.dtype, np.integer):
            raise ValueError(f'indices must be two ints, got {indices!r}')
        if np.any(i < 0) or np.any(i >= self.positions):
            raise ValueError(f'indices must lie in 0..{self.positions - 1}, got {indices!r}')
        return self.position_angles()[(0, 1), i]

    def angle_to_index(self, angles):
        """Return the nearest index pair, int64[2], of the joint angles ``angles`` (rad)."""
        a = np.asarray(angles, dtype=np.float64)
        step = (np.asarray(self.high) - np.asarray(self.low)) / (self.positions - 1)
        i = np.rint((a - np.asarray(self.low)) / step)
        return np.clip(i, 0, self.positions - 1).astype(np.int64)

    def period_reach(self, control_period):
        """Return how many positions a joint can travel in one control period (no load)."""
        step = (np.asarray(self.high) - np.asarray(self.low)) / (self.positions - 1)
        return self.max_speed * control_period / step
