"""Hobby servo model: 8 target angles per joint, limited speed and torque, N joints.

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


def _per_joint(value, name):
    """Return ``value`` as a tuple of finite floats (a scalar is one joint)."""
    arr = np.atleast_1d(np.asarray(value, dtype=np.float64))
    if arr.ndim != 1 or arr.size < 1:
        raise ValueError(f'ServoConfig.{name} must be a number or a sequence of numbers, '
                         f'got {value!r}')
    if not np.all(np.isfinite(arr)):
        raise ValueError(f'ServoConfig.{name} must be finite, got {value!r}')
    return tuple(float(x) for x in arr)


@dataclass(frozen=True)
class ServoConfig:
    """Servo settings of the N joints of a crawler (one servo type for all joints).

    Attributes
    ----------
    positions : int
        Number of target angles per joint (the paper: 8, indices 0..7).
    low, high : float or tuple of N floats
        Angle range per joint in rad; index 0 is ``low``, index ``positions - 1`` is ``high``.
        The joint count N is the longer length; a scalar (or 1-tuple) applies to every joint.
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
        low, high = _per_joint(self.low, 'low'), _per_joint(self.high, 'high')
        n = max(len(low), len(high))
        for name, values in (('low', low), ('high', high)):
            if len(values) not in (1, n):
                raise ValueError(f'ServoConfig.{name} must have 1 or {n} values (one per '
                                 f'joint), got {len(values)}')
        low, high = low * (n // len(low)), high * (n // len(high))
        for j in range(n):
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

    @property
    def n_joints(self):
        """Return the number of joints N."""
        return len(self.low)

    def position_angles(self):
        """Return the target angles, float64[N, positions], evenly spread over [low, high]."""
        return np.linspace(self.low, self.high, self.positions, axis=1)

    def index_to_angle(self, indices):
        """Return the angles (rad) of the N joint indices ``indices`` (ValueError if invalid)."""
        i = np.asarray(indices)
        n = self.n_joints
        if i.shape != (n,) or not np.issubdtype(i.dtype, np.integer):
            raise ValueError(f'indices must be {n} ints, got {indices!r}')
        if np.any(i < 0) or np.any(i >= self.positions):
            raise ValueError(f'indices must lie in 0..{self.positions - 1}, got {indices!r}')
        return self.position_angles()[np.arange(n), i]

    def angle_to_index(self, angles):
        """Return the nearest indices, int64[N], of the joint angles ``angles`` (rad)."""
        a = np.asarray(angles, dtype=np.float64)
        step = (np.asarray(self.high) - np.asarray(self.low)) / (self.positions - 1)
        i = np.rint((a - np.asarray(self.low)) / step)
        return np.clip(i, 0, self.positions - 1).astype(np.int64)

    def period_reach(self, control_period):
        """Return how many positions each joint can travel in one control period (no load)."""
        step = (np.asarray(self.high) - np.asarray(self.low)) / (self.positions - 1)
        return self.max_speed * control_period / step
