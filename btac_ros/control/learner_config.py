"""Validated, frozen configuration of the learner node, for any number of joints.

Each field is declared with :func:`btac_ros.core.settings.setting` (default and meaning);
the learning rates and the task values take their defaults from the paper's settings in
:mod:`btac_ros.core.settings`. ``LEARNER_PARAMS`` (the node's parameters, ``--help``) is
derived from the dataclass, and ``config/learner.yaml`` is checked against it in a test.
A bad value raises :class:`ConfigError` naming the parameter.
"""
from dataclasses import dataclass
import hashlib
import json

from btac_ros.control import progress
from btac_ros.control.contract import ENCODER_BITS, JOY, MAX_JOINTS, MODES, ODOM, POSE
from btac_ros.core import settings as paper
from btac_ros.core.agents import ALGORITHMS, estimate_actor_mb, STATE_CODINGS, TREE_LAYOUTS
from btac_ros.core.state_coding import AUTO_CODING, resolve_coding
from btac_ros.core.settings import check, ConfigError, from_values, is_finite_number, is_int, \
    param_table, RobotSettings, setting
from btac_ros.core.validation import check_rate

__all__ = ['ConfigError', 'from_values', 'LEARNER_PARAMS', 'LearnerConfig']

STATE_SOURCES = ('commanded', 'measured')
ON_BAD_TRANSFER = ('warn', 'reset')
LAYOUT_FIELDS = ('joints', 'positions', 'joint_low', 'joint_high', 'algorithm', 'tree_layout',
                 'state', 'state_coding')
"""The fields that fix the meaning and shape of the learned parameters (a checkpoint's)."""
_ROBOT = paper.PAPER_ROBOT
_TASK = paper.PAPER_TASK
# One wheel pulse (sec. 5: 200 pulses per turn of a 3 cm wheel), the default reward unit.
PULSE_M = _TASK.metres_per_pulse


def _rate_doc(name):
    return paper.doc(RobotSettings, name)


def _positive(cfg, *names):
    for name in names:
        value = getattr(cfg, name)
        check(is_finite_number(value) and value > 0, name,
              f'must be a finite number > 0, got {value!r}')


def _int(cfg, name, low=None):
    value = getattr(cfg, name)
    check(is_int(value), name, f'must be an integer, got {value!r}')
    if low is not None:
        check(value >= low, name, f'must be >= {low}, got {value}')


def _choice(cfg, name, choices):
    value = getattr(cfg, name)
    check(value in choices, name, f'must be one of {", ".join(map(repr, choices))}, '
          f'got {value!r}')


def _rate(cfg, name):
    value = getattr(cfg, name)
    try:
        check_rate(value, name, 0, 1)
    except ValueError as exc:
        raise ConfigError(name, str(exc).removeprefix(f'{name} ')) from None


@dataclass(frozen=True)
class LearnerConfig:
    """Learner node settings; each field's metadata holds its meaning."""

    joints: tuple = setting(('joint1', 'joint2'),
                            f'joint names (1 to {MAX_JOINTS}); order of the command array')
    positions: int = setting(_TASK.positions,
                             'target positions per joint: one integer for all joints or one '
                             'per joint, each >= 2 (sec. 5: 8)')
    joint_low: tuple = setting((-0.5, -0.5),
                               'angle of position 0 per joint (rad); command limit')
    joint_high: tuple = setting((0.5, 0.5),
                                'angle of the last position per joint (rad); command limit')
    mode: str = setting('lockstep', "'lockstep': one step per new observation; 'realtime': "
                                    'one step per control_period')
    control_period: float = setting(_TASK.control_period,
                                    'control period in s (sec. 5: about 0.2 s)')
    algorithm: str = setting('btac', "'btac' (binary-tree actor), 'flat' (Boltzmann over joint "
                                     "actions, eq. 10) or 'flat-factored' (one per joint)")
    tree_layout: str = setting('alternating',
                               "'alternating' (sec. 5: joint 1, 2, ..., N, 1, ...), "
                               "'sequential' or 'factored' (one tree per joint, sec. 6)")
    state_coding: str = setting('auto', "state features: 'tiles' (Fig. 6 grids 1..7 over all "
                                        "joints), 'hashed' or 'pairs'; 'auto' = tiles for up "
                                        f'to 2 joints, else {AUTO_CODING}')
    state: str = setting('commanded', "state input: 'commanded' position (sec. 5) or "
                                      "'measured' joint angles")
    gamma: float = setting(_ROBOT.gamma, _rate_doc('gamma'), live=True)
    alpha_v: float = setting(_ROBOT.alpha_v, _rate_doc('alpha_v'), live=True)
    alpha_pi: float = setting(_ROBOT.alpha_pi, _rate_doc('alpha_pi'), live=True)
    lambda_v: float = setting(_ROBOT.lambda_v, _rate_doc('lambda_v'), live=True)
    lambda_pi: float = setting(_ROBOT.lambda_pi, _rate_doc('lambda_pi'), live=True)
    pulses_per_rev: int = setting(_TASK.pulses_per_rev,
                                  paper.doc(paper.RobotTask, 'pulses_per_rev'))
    wheel_diameter: float = setting(_TASK.wheel_diameter,
                                    paper.doc(paper.RobotTask, 'wheel_diameter'))
    encoder_bits: int = setting(32, 'counter width of wheel_encoder for wrap-around: 16, 32 '
                                    'or 64')
    reward_min: int = setting(_TASK.reward_min, paper.doc(paper.RobotTask, 'reward_min'))
    reward_max: int = setting(_TASK.reward_max, paper.doc(paper.RobotTask, 'reward_max'))
    max_pulses_per_step: int = setting(1000, 'a larger encoder change in one step is '
                                             'impossible: rejected, fresh transition')
    progress_source: str = setting(progress.WHEEL, f'reward from {progress.WHEEL!r} pulses '
                                                    "(sec. 5), 'odometry' (nav_msgs/Odometry) "
                                                    "or 'pose' (geometry_msgs/PoseStamped)")
    progress_topic: str = setting('', f"odometry or pose topic ('' = {ODOM.name!r} for "
                                      f'odometry, {POSE.name!r} for pose)')
    progress_axis: str = setting('x', "odometry/pose: progress along 'x' or 'y' of the frame, "
                                      "'heading' (the heading at the run's first pose) or "
                                      "'body' (the robot's heading in the step, as a wheel)")
    progress_unit: float = setting(PULSE_M, 'odometry/pose: metres per reward unit (the '
                                            "wheel's pulse, so rewards keep its scale)")
    progress_max_jump: float = setting(0.1, 'odometry/pose: a larger move in one step (m) is '
                                            'impossible: rejected, fresh transition')
    progress_reposition: float = setting(0.25, 'odometry/pose: a jump at least this long (m) '
                                               'is the robot carried back into view: counted '
                                               'as a reposition, not as bad input')
    seed: int = setting(0, 'seed of the policy sampling')
    checkpoint_path: str = setting('', "checkpoint file (.npz); '' = no checkpoints")
    checkpoint_interval: int = setting(500, 'steps between checkpoints (0 = only on '
                                            'shutdown)', live=True)
    pretrained_exploration: float = setting(3.0, 'a pretrained checkpoint (btac pretrain): '
                                                 'temperature T0 >= 1 of its policy at load '
                                                 '(1 = as learned; higher explores more)')
    pretrained_exploration_steps: int = setting(2000, 'learning steps over which the '
                                                      'temperature falls from T0 to 1 (a half '
                                                      'cosine; 0 = T0 for good)')
    transfer_check_steps: int = setting(200, 'a pretrained checkpoint: the policy is worse '
                                             'than chance when the distance over these first '
                                             'steps is below that of learners from scratch '
                                             '(btac pretrain measures it; 0 = no check)')
    on_bad_transfer: str = setting('reset', "worse than chance: 'warn' (log, /diagnostics) "
                                            "or 'reset' (also restart the actor from zero)")
    stale_timeout: float = setting(1.0, 'wall-clock s without joint_states or encoder -> '
                                        'STALE', live=True)
    resend_timeout: float = setting(0.25, 'lockstep: wall-clock s before the last command '
                                          'is re-sent', live=True)
    max_step_change: float = setting(0.0, 'largest change of a command per step in rad '
                                          '(0 = off)', live=True)
    angle_tolerance: float = setting(0.2, 'measured angle further outside the limits (rad) '
                                          'is bad', live=True)
    max_actor_mb: float = setting(1024.0, 'largest estimated actor memory (weights and '
                                          'traces) in MB; a larger layout is refused')
    max_steps: int = setting(0, 'stop after this many steps (0 = run until shut down)')
    command_subscribers: int = setting(1, 'steps start once the command topic has this many '
                                          'subscriptions (the driver; more with a recorder or '
                                          'probe listening), so no first command is lost; 0 = '
                                          'do not wait')
    joy_topic: str = setting(JOY.name, 'sensor_msgs/Joy of a gamepad (btac_ros gamepad or '
                                    "joy_node): e-stop, pause, carry back, intervene "
                                    "(docs/hands_on.md); '' = none")
    joy_mapping: str = setting('', "YAML file of the joy buttons and axes (docs/hands_on.md); "
                                   "'' = the xpad defaults")
    joy_deadman: bool = setting(False, 'the e-stop button is held to run: released, or joy '
                                       'silent for joy_timeout, is stopped')
    joy_timeout: float = setting(0.5, 'joy_deadman: s without a joy message that stop the '
                                      'robot')
    steps_csv: str = setting('', "per-step log step,reward,distance_cm; '' = none")
    summary_path: str = setting('', "JSON summary (steps, latency, counters) at exit; '' = "
                                    'none')

    def __post_init__(self):
        self._check_joints()
        _choice(self, 'mode', MODES)
        _choice(self, 'algorithm', ALGORITHMS)
        _choice(self, 'tree_layout', TREE_LAYOUTS)
        _choice(self, 'state_coding', STATE_CODINGS)
        _choice(self, 'state', STATE_SOURCES)
        _choice(self, 'progress_source', progress.SOURCES)
        _choice(self, 'progress_axis', progress.AXES)
        _choice(self, 'on_bad_transfer', ON_BAD_TRANSFER)
        _int(self, 'transfer_check_steps', 0)
        _int(self, 'pretrained_exploration_steps', 0)
        check(is_finite_number(self.pretrained_exploration) and self.pretrained_exploration >= 1,
              'pretrained_exploration', 'must be a finite number >= 1 (a temperature; 1 = the '
              f'policy as learned), got {self.pretrained_exploration!r}')
        check(isinstance(self.progress_topic, str), 'progress_topic', 'must be a string')
        _positive(self, 'control_period', 'alpha_v', 'alpha_pi', 'wheel_diameter',
                  'stale_timeout', 'resend_timeout', 'angle_tolerance', 'max_actor_mb',
                  'progress_unit', 'progress_max_jump', 'progress_reposition')
        for name in ('gamma', 'lambda_v', 'lambda_pi'):
            _rate(self, name)
        _int(self, 'pulses_per_rev', 1)
        _int(self, 'encoder_bits')
        _choice(self, 'encoder_bits', ENCODER_BITS)
        _int(self, 'reward_min')
        _int(self, 'reward_max')
        check(self.reward_min < self.reward_max, 'reward_max',
              f'must exceed reward_min, got {self.reward_max} <= {self.reward_min}')
        _int(self, 'max_pulses_per_step', 1)
        _int(self, 'seed', 0)
        _int(self, 'checkpoint_interval', 0)
        _int(self, 'max_steps', 0)
        _int(self, 'command_subscribers', 0)
        check(is_finite_number(self.max_step_change) and self.max_step_change >= 0,
              'max_step_change',
              f'must be a finite number >= 0 (0 = off), got {self.max_step_change!r}')
        for name in ('checkpoint_path', 'steps_csv', 'summary_path', 'joy_topic',
                     'joy_mapping'):
            check(isinstance(getattr(self, name), str), name, 'must be a string')
        self._check_joy()
        mb = self.actor_mb
        check(mb <= self.max_actor_mb, 'max_actor_mb',
              f'{self.algorithm} ({self.tree_layout}) over {self.n_joints} joints needs an '
              f'estimated {mb:.0f} MB of actor memory, above max_actor_mb = '
              f'{self.max_actor_mb:g}')

    def _check_joy(self):
        from btac_ros.control.joy import load_mapping
        check(isinstance(self.joy_deadman, bool), 'joy_deadman', 'must be true or false')
        check(not self.joy_deadman or self.joy_topic, 'joy_deadman',
              'needs a joy_topic: held-to-run without a gamepad would never run')
        _positive(self, 'joy_timeout')
        try:
            mapping = load_mapping(self.joy_mapping)
        except ValueError as exc:  # the file's own one-line reason
            raise ConfigError('joy_mapping', str(exc)) from None
        object.__setattr__(self, '_joy', mapping)

    @property
    def joy(self):
        """Return the :class:`~btac_ros.control.joy.JoyMapping` of ``joy_mapping``."""
        return self._joy

    def _check_joints(self):
        joints = self.joints
        check(isinstance(joints, (list, tuple)) and 1 <= len(joints) <= MAX_JOINTS, 'joints',
              f'must be a list of 1 to {MAX_JOINTS} joint names, got {joints!r}')
        check(all(isinstance(j, str) and j for j in joints), 'joints',
              f'must be non-empty names, got {list(joints)}')
        dup = sorted({j for j in joints if list(joints).count(j) > 1})
        check(not dup, 'joints', f'must be distinct, got {dup} more than once')
        n = len(joints)
        object.__setattr__(self, 'joints', tuple(joints))
        positions = self.positions
        if is_int(positions):
            positions = (positions,) * n
        check(isinstance(positions, (list, tuple)) and all(map(is_int, positions)),
              'positions', f'must be an integer or a list of integers, got {positions!r}')
        check(len(positions) == n, 'positions',
              f'must give one value per joint ({n}), got {len(positions)}')
        check(all(p >= 2 for p in positions), 'positions',
              f'must be >= 2 per joint, got {list(positions)}')
        object.__setattr__(self, 'positions', tuple(positions))
        for name in ('joint_low', 'joint_high'):
            value = getattr(self, name)
            check(isinstance(value, (list, tuple)) and all(map(is_finite_number, value)),
                  name, f'must be a list of finite angles in rad, got {value!r}')
            check(len(value) == n, name,
                  f'must give one angle per joint ({n}), got {len(value)}')
            object.__setattr__(self, name, tuple(float(v) for v in value))
        for j in range(n):
            check(self.joint_low[j] < self.joint_high[j], 'joint_high',
                  f'must exceed joint_low for joint {j + 1}, got {self.joint_high[j]} <= '
                  f'{self.joint_low[j]}')

    @property
    def n_joints(self):
        """Return the number of joints N."""
        return len(self.joints)

    @property
    def coding(self):
        """Return the state coding in use ('auto' resolved)."""
        return resolve_coding(self.state_coding, self.n_joints)

    @property
    def actor_mb(self):
        """Return the estimated actor memory (weights and traces) in MB."""
        from btac_ros.core.agents import make_coder
        coder = make_coder(self.coding, self.positions)
        return estimate_actor_mb(self.algorithm, self.tree_layout, self.positions,
                                 coder.n_features, n_active=coder.n_active,
                                 steps=self.max_steps or None)

    @property
    def progress_topic_name(self):
        """Return the topic of the progress readings (the encoder's, or odometry's, or pose's)."""
        if self.progress_source == progress.WHEEL:
            return None
        return self.progress_topic or (ODOM if self.progress_source == progress.ODOMETRY
                                       else POSE).name

    @property
    def metres_per_pulse(self):
        """Return the floor distance of one pulse: pi * wheel_diameter / pulses_per_rev (m)."""
        return paper.metres_per_pulse(self.wheel_diameter, self.pulses_per_rev)

    def learner_hash(self):
        """Return a hash of the fields that fix the meaning and shape of the parameters.

        A checkpoint only loads into a learner with the same hash; learning rates, timeouts
        and paths may change between runs.
        """
        blob = json.dumps(self.layout(), sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def layout(self):
        """Return {field: value} of the fields in :meth:`learner_hash` (lists for tuples)."""
        return {k: list(v) if isinstance(v, tuple) else v
                for k, v in ((k, getattr(self, k)) for k in LAYOUT_FIELDS)}


LEARNER_PARAMS = param_table(LearnerConfig)
LIVE_PARAMS = tuple(p.name for p in LEARNER_PARAMS if p.live)
"""The parameters a running learner takes at its next step; the rest are read-only."""


def robot_params(robot_model):
    """Return the learner's Param rows for a robot: its robot file's learner values."""
    docs = {p.name: p.description for p in LEARNER_PARAMS}
    return tuple(paper.Param(k, v, docs[k]) for k, v in robot_model.learner_values().items())
