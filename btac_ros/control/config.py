"""Validated, frozen configurations of the learner and simulator nodes.

Each node declares one ROS parameter per :class:`Param` of its table (name, default,
description); the values it reads build :class:`LearnerConfig` or :class:`SimulatorConfig`,
whose validation raises :class:`ConfigError` naming the parameter. The defaults equal
``config/learner.yaml`` and ``config/simulator.yaml`` (a test checks it).
"""
from dataclasses import asdict, dataclass, fields
import hashlib
import json
import math

ALGORITHMS = ('btac', 'flat')
TREE_LAYOUTS = ('alternating', 'sequential', 'factored')
MODES = ('lockstep', 'realtime')
STATE_SOURCES = ('commanded', 'measured')
ENCODER_BITS = (16, 32, 64)
ROBOTS = ('a', 'b')


class ConfigError(ValueError):
    """A bad parameter value; ``str()`` is one line naming the parameter."""

    def __init__(self, name, problem):
        self.name = name
        self.problem = problem
        super().__init__(f"invalid parameter '{name}': {problem}")


@dataclass(frozen=True)
class Param:
    """One node parameter: name, default value (its type is the parameter's) and meaning."""

    name: str
    default: object
    description: str


LEARNER_PARAMS = (
    Param('joints', ['joint1', 'joint2'], 'joint names; order of the command array'),
    Param('positions', 8, 'target positions per joint (paper: 8, indices 0..7)'),
    Param('joint_low', [-0.5, -0.5], 'angle of position 0 per joint (rad); command limit'),
    Param('joint_high', [0.5, 0.5], 'angle of the last position per joint (rad); limit'),
    Param('mode', 'lockstep',
          "'lockstep': one step per new observation; 'realtime': timer at control_period"),
    Param('control_period', 0.2, 'control period in s (realtime mode timer, ROS time)'),
    Param('algorithm', 'btac', "'btac' (binary-tree actor) or 'flat' (Boltzmann, eq. 10)"),
    Param('tree_layout', 'alternating',
          "'alternating' (sec. 5: joint 1, joint 2, ...), 'sequential' or 'factored'"),
    Param('state', 'commanded',
          "state input: 'commanded' position (paper sec. 5) or 'measured' joint angles"),
    Param('gamma', 0.9, 'discount rate (sec. 5: 0.9)'),
    Param('alpha_v', 0.1, 'critic learning rate (sec. 5: 0.1)'),
    Param('alpha_pi', 0.1, 'actor learning rate (sec. 5: 0.1)'),
    Param('lambda_v', 0.9, 'critic trace decay (sec. 5: 0.9)'),
    Param('lambda_pi', 0.9, 'actor trace decay (sec. 5: 0.9)'),
    Param('pulses_per_rev', 200, 'encoder pulses per wheel revolution (sec. 5: 200)'),
    Param('wheel_diameter', 0.03, 'measuring wheel diameter in m (sec. 5: 0.03)'),
    Param('encoder_bits', 32, 'counter width of wheel_encoder for wrap-around: 16, 32 or 64'),
    Param('reward_min', -128, 'reward clip, lowest (sec. 5: -128)'),
    Param('reward_max', 127, 'reward clip, highest (sec. 5: 127)'),
    Param('max_pulses_per_step', 1000,
          'a larger encoder change in one step is impossible: rejected, fresh transition'),
    Param('seed', 0, 'seed of the policy sampling'),
    Param('checkpoint_path', '', "checkpoint file (.npz); '' = no checkpoints"),
    Param('checkpoint_interval', 500, 'steps between checkpoints (0 = only on shutdown)'),
    Param('stale_timeout', 1.0, 'wall-clock s without joint_states or encoder -> STALE'),
    Param('resend_timeout', 0.25, 'lockstep: wall-clock s before the last command is re-sent'),
    Param('max_step_change', 0.0, 'largest change of a command per step in rad (0 = off)'),
    Param('angle_tolerance', 0.2, 'measured angle further outside the limits (rad) is bad'),
    Param('max_steps', 0, 'stop after this many steps (0 = run until shut down)'),
    Param('steps_csv', '', "per-step log step,reward,distance_cm; '' = none"),
    Param('summary_path', '', "JSON summary (steps, latency, counters) at exit; '' = none"),
)

SIMULATOR_PARAMS = (
    Param('robot', 'a', "robot model: 'a' (two-link arm) or 'b' (bend + twist body)"),
    Param('mode', 'lockstep',
          "'lockstep': one control period per command; 'realtime': wall-clock physics"),
    Param('control_period', 0.2, 'simulated s per command in lockstep'),
    Param('physics_hz', 240.0, 'physics rate in Hz'),
    Param('servo_speed', 0.0, "servo speed limit in rad/s (0 = the robot's default)"),
    Param('seed', 0, 'seed of the start pose'),
    Param('publish_rate', 50.0, 'realtime: joint_states and encoder rate in Hz'),
    Param('encoder_bits', 32, 'emulated counter width of wheel_encoder: 16 or 32'),
    Param('idle_republish', 0.5,
          'lockstep: wall-clock s between re-publications of the last observation when idle'),
)


def _check(cond, name, problem):
    if not cond:
        raise ConfigError(name, problem)


def _finite(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _positive(cfg, *names):
    for name in names:
        value = getattr(cfg, name)
        _check(_finite(value) and value > 0, name, f'must be a finite number > 0, got {value!r}')


def _int(cfg, name, low=None):
    value = getattr(cfg, name)
    _check(isinstance(value, int) and not isinstance(value, bool), name,
           f'must be an integer, got {value!r}')
    if low is not None:
        _check(value >= low, name, f'must be >= {low}, got {value}')


def _choice(cfg, name, choices):
    value = getattr(cfg, name)
    _check(value in choices, name, f'must be one of {", ".join(map(repr, choices))}, '
           f'got {value!r}')


def _rate(cfg, name):
    value = getattr(cfg, name)
    _check(_finite(value) and 0.0 <= value <= 1.0, name, f'must lie in [0, 1], got {value!r}')


@dataclass(frozen=True)
class LearnerConfig:
    """Learner node settings (see ``LEARNER_PARAMS`` for the meaning of each field)."""

    joints: tuple = ('joint1', 'joint2')
    positions: int = 8
    joint_low: tuple = (-0.5, -0.5)
    joint_high: tuple = (0.5, 0.5)
    mode: str = 'lockstep'
    control_period: float = 0.2
    algorithm: str = 'btac'
    tree_layout: str = 'alternating'
    state: str = 'commanded'
    gamma: float = 0.9
    alpha_v: float = 0.1
    alpha_pi: float = 0.1
    lambda_v: float = 0.9
    lambda_pi: float = 0.9
    pulses_per_rev: int = 200
    wheel_diameter: float = 0.03
    encoder_bits: int = 32
    reward_min: int = -128
    reward_max: int = 127
    max_pulses_per_step: int = 1000
    seed: int = 0
    checkpoint_path: str = ''
    checkpoint_interval: int = 500
    stale_timeout: float = 1.0
    resend_timeout: float = 0.25
    max_step_change: float = 0.0
    angle_tolerance: float = 0.2
    max_steps: int = 0
    steps_csv: str = ''
    summary_path: str = ''

    def __post_init__(self):
        joints = tuple(self.joints) if isinstance(self.joints, (list, tuple)) else None
        _check(joints is not None and len(joints) == 2, 'joints',
               f'must be a list of 2 joint names, got {self.joints!r}')
        _check(all(isinstance(j, str) and j for j in joints) and len(set(joints)) == 2,
               'joints', f'must be 2 distinct non-empty names, got {list(joints)}')
        object.__setattr__(self, 'joints', joints)
        _int(self, 'positions', 2)
        for name in ('joint_low', 'joint_high'):
            value = getattr(self, name)
            ok = isinstance(value, (list, tuple)) and len(value) == 2 and all(map(_finite, value))
            _check(ok, name, f'must be 2 finite angles in rad, got {value!r}')
            object.__setattr__(self, name, tuple(float(v) for v in value))
        for j in range(2):
            _check(self.joint_low[j] < self.joint_high[j], 'joint_high',
                   f'must exceed joint_low for joint {j + 1}, got {self.joint_high[j]} <= '
                   f'{self.joint_low[j]}')
        _choice(self, 'mode', MODES)
        _choice(self, 'algorithm', ALGORITHMS)
        _choice(self, 'tree_layout', TREE_LAYOUTS)
        _choice(self, 'state', STATE_SOURCES)
        _positive(self, 'control_period', 'alpha_v', 'alpha_pi', 'wheel_diameter',
                  'stale_timeout', 'resend_timeout', 'angle_tolerance')
        for name in ('gamma', 'lambda_v', 'lambda_pi'):
            _rate(self, name)
        _int(self, 'pulses_per_rev', 1)
        _int(self, 'encoder_bits')
        _choice(self, 'encoder_bits', ENCODER_BITS)
        _int(self, 'reward_min')
        _int(self, 'reward_max')
        _check(self.reward_min < self.reward_max, 'reward_max',
               f'must exceed reward_min, got {self.reward_max} <= {self.reward_min}')
        _int(self, 'max_pulses_per_step', 1)
        _int(self, 'seed', 0)
        _int(self, 'checkpoint_interval', 0)
        _int(self, 'max_steps', 0)
        _check(_finite(self.max_step_change) and self.max_step_change >= 0, 'max_step_change',
               f'must be a finite number >= 0 (0 = off), got {self.max_step_change!r}')
        for name in ('checkpoint_path', 'steps_csv', 'summary_path'):
            _check(isinstance(getattr(self, name), str), name, 'must be a string')

    @property
    def metres_per_pulse(self):
        """Return the floor distance of one pulse: pi * wheel_diameter / pulses_per_rev (m)."""
        return math.pi * self.wheel_diameter / self.pulses_per_rev

    def learner_hash(self):
        """Return a hash of the fields that fix the meaning and shape of the parameters.

        A checkpoint only loads into a learner with the same hash; learning rates, timeouts
        and paths may change between runs.
        """
        keys = ('joints', 'positions', 'joint_low', 'joint_high', 'algorithm',
                'tree_layout', 'state')
        blob = json.dumps({k: getattr(self, k) for k in keys}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def as_dict(self):
        """Return the fields as a plain dict (lists for tuples)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


@dataclass(frozen=True)
class SimulatorConfig:
    """Simulator node settings (see ``SIMULATOR_PARAMS`` for the meaning of each field)."""

    robot: str = 'a'
    mode: str = 'lockstep'
    control_period: float = 0.2
    physics_hz: float = 240.0
    servo_speed: float = 0.0
    seed: int = 0
    publish_rate: float = 50.0
    encoder_bits: int = 32
    idle_republish: float = 0.5

    def __post_init__(self):
        _choice(self, 'robot', ROBOTS)
        _choice(self, 'mode', MODES)
        _positive(self, 'control_period', 'physics_hz', 'publish_rate', 'idle_republish')
        n_sub = self.control_period * self.physics_hz
        _check(abs(n_sub - round(n_sub)) < 1e-6 and round(n_sub) >= 1, 'control_period',
               f'times physics_hz must be a whole number of physics steps, got {n_sub:g}')
        _check(_finite(self.servo_speed) and self.servo_speed >= 0, 'servo_speed',
               f"must be a finite number >= 0 (0 = the robot's default), got "
               f'{self.servo_speed!r}')
        _int(self, 'seed', 0)
        _int(self, 'encoder_bits')
        _choice(self, 'encoder_bits', (16, 32))


def from_values(cls, values):
    """Build ``cls`` from a {name: value} dict of parameter values (ints taken as floats).

    Raises ConfigError naming the first bad parameter; unknown names are a ConfigError too.
    """
    known = {f.name: f for f in fields(cls)}
    kwargs = {}
    for name, value in values.items():
        if name not in known:
            raise ConfigError(name, 'unknown parameter')
        default = known[name].default
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        kwargs[name] = value
    return cls(**kwargs)
