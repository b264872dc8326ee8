"""``btac check-driver``: check a running robot driver against the btac_ros topic contract.

This module parses and validates the options (reading the learner's parameter file if
given) into a :class:`btac_ros.control.driver_checks.DriverCheckConfig`, then runs the rclpy
probe :mod:`btac_ros.ros.check_driver_probe` as a child process with them as JSON, inheriting
this process's environment, standard output and error. Exit status: the probe's (0 when no
check fails, 1 when any fails), 2 for bad options. The contract is written out in
docs/driver_contract.md.
"""
import argparse
import math
import re
import subprocess
import sys

from btac_ros.control import progress
from btac_ros.control.contract import ENCODER_BITS, MAX_JOINTS, ODOM, POSE
from btac_ros.control.driver_checks import DriverCheckConfig
from btac_ros.experiments.args import name_list, nonnegative_float, positive_float

DEFAULT_JOINTS = ('joint1', 'joint2')
DEFAULT_MAX_PULSE_RATE = 2000.0   # pulses/s: 10 revolutions/s of the paper's 200-pulse wheel
PROBE = 'btac_ros.ros.check_driver_probe'
PROG = 'btac check-driver'


def limit_pairs(text):
    """Parse ``LOW:HIGH[,LOW:HIGH...]`` (rad) into (low, high) pairs, each finite, low < high."""
    pairs = []
    for item in text.split(','):
        parts = item.split(':')
        try:
            if len(parts) != 2:
                raise ValueError
            low, high = float(parts[0]), float(parts[1])
        except ValueError:
            raise argparse.ArgumentTypeError(f'{item!r} is not LOW:HIGH in rad') from None
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise argparse.ArgumentTypeError(f'range {item} must be finite with low < high')
        pairs.append((low, high))
    return tuple(pairs)


def ros_namespace(text):
    """Parse a ROS namespace; a missing leading '/' is added, a trailing one dropped."""
    namespace = text.strip()
    if namespace and not namespace.startswith('/'):
        namespace = '/' + namespace
    namespace = namespace.rstrip('/')
    if not re.fullmatch(r'(/[A-Za-z_][A-Za-z0-9_]*)*', namespace):
        raise argparse.ArgumentTypeError(f'{text!r} is not a valid ROS namespace')
    return namespace


def add_arguments(parser):
    parser.add_argument('--params-file', metavar='YAML',
                        help='learner parameter file (e.g. config/learner.yaml): joints, '
                             'joint_low, joint_high, angle_tolerance, encoder_bits, '
                             'max_pulses_per_step and control_period are read from it')
    parser.add_argument('--joints', metavar='NAMES', type=name_list(MAX_JOINTS),
                        help=f'comma-separated joint names, 1 to {MAX_JOINTS} (default: from '
                             '--params-file, else joint1,joint2)')
    parser.add_argument('--limits', metavar='LOW:HIGH[,LOW:HIGH...]', type=limit_pairs,
                        help='joint angle range in rad, one pair for all joints or one per '
                             'joint; write --limits=-0.8:0.8 for negative values (default: '
                             'from --params-file, else no range check)')
    parser.add_argument('--duration', type=positive_float, default=2.0, metavar='S',
                        help='listening time in s, after discovery (default 2.0)')
    parser.add_argument('--discovery-timeout', type=positive_float, default=5.0, metavar='S',
                        help='time allowed for the driver topics to appear in the ROS graph '
                             '(default 5.0)')
    parser.add_argument('--min-rate', type=positive_float, default=10.0, metavar='HZ',
                        help='lowest usable rate of joint_states and wheel_encoder in Hz '
                             '(default 10)')
    parser.add_argument('--namespace', type=ros_namespace, default='', metavar='NS',
                        help='namespace of the driver topics (default: none)')
    parser.add_argument('--move', action='store_true',
                        help='also command a small move of every joint within the limits and '
                             'check that joint_states follow (moves the robot)')
    parser.add_argument('--move-size', type=positive_float, default=0.1, metavar='RAD',
                        help='size of the commanded move per joint in rad (default 0.1)')
    parser.add_argument('--move-timeout', type=positive_float, default=2.0, metavar='S',
                        help='time allowed for the move to show in joint_states (default 2.0)')
    parser.add_argument('--tolerance', type=positive_float, default=0.05, metavar='RAD',
                        help='how close a joint must get to the commanded angle (default 0.05)')
    parser.add_argument('--limit-margin', type=nonnegative_float, metavar='RAD',
                        help='how far outside the range a reading may be (default: the '
                             "learner's angle_tolerance, else 0.05)")
    parser.add_argument('--encoder-bits', type=int, choices=ENCODER_BITS, metavar='BITS',
                        help="width of the driver's pulse counter: 16, 32 or 64 (default: the "
                             "learner's encoder_bits, else 32)")
    parser.add_argument('--progress-source', choices=progress.SOURCES,
                        help="where the learner's reward comes from (default: the learner's "
                             "progress_source, else wheel_encoder); odometry and pose are "
                             'checked instead of wheel_encoder: rate, stamps, frame, motion')
    parser.add_argument('--progress-topic', metavar='TOPIC',
                        help="the odometry or pose topic (default: the learner's "
                             "progress_topic, else odom or pose)")
    parser.add_argument('--max-pulse-rate', type=positive_float, metavar='PPS',
                        help='fastest physically possible encoder change in pulses/s '
                             "(default: the learner's max_pulses_per_step / control_period, "
                             f'else {DEFAULT_MAX_PULSE_RATE:g}, 10 rev/s of a 200-pulse wheel)')


def run(args) -> int:
    try:
        config = config_from_args(args)
    except ValueError as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return 2
    argv = [sys.executable, '-m', PROBE, '--config-json', config.to_json()]
    return subprocess.run(argv, check=False).returncode


def load_learner_params(path):
    """Return the ``ros__parameters`` mapping of the first node in a ROS parameter file."""
    import yaml

    try:
        with open(path, encoding='utf-8') as stream:
            data = yaml.safe_load(stream)
    except OSError as error:
        raise ValueError(f'--params-file: cannot read {path}: {error.strerror}') from None
    except yaml.YAMLError as error:
        raise ValueError(f'--params-file: {path} is not valid YAML: '
                         f'{str(error).splitlines()[0]}') from None
    if isinstance(data, dict):
        for node_params in data.values():
            if isinstance(node_params, dict) and isinstance(
                    node_params.get('ros__parameters'), dict):
                return node_params['ros__parameters']
    raise ValueError(f'--params-file: {path} has no <node>: ros__parameters: mapping')


def _param_number(params, field, default):
    value = params.get(field, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f'--params-file: {field} must be a number, got {value!r}')
    return value


def _per_joint(value, n_joints, field):
    values = value if isinstance(value, (list, tuple)) else [value]
    try:
        values = [float(v) for v in values]
    except (TypeError, ValueError):
        raise ValueError(f'--params-file: {field} must be a number or a list of numbers, '
                         f'got {value!r}') from None
    if len(values) == 1:
        values = values * n_joints
    if len(values) != n_joints:
        raise ValueError(f'--params-file: {field} has {len(values)} values for {n_joints} '
                         'joints')
    return tuple(values)


def limits_from_params(params, joints):
    """Angle range per joint from the learner's ``joint_low``/``joint_high``, or None."""
    if 'joint_low' not in params and 'joint_high' not in params:
        return None
    low = _per_joint(params.get('joint_low'), len(joints), 'joint_low')
    high = _per_joint(params.get('joint_high'), len(joints), 'joint_high')
    for name, lo, hi in zip(joints, low, high):
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f'--params-file: range of {name} must be finite with joint_low < '
                             f'joint_high, got {lo}:{hi}')
    return low, high


def _joints(args, params):
    if args.joints is not None:
        return args.joints
    if 'joints' not in params:
        return DEFAULT_JOINTS
    joints = params['joints']
    if not (isinstance(joints, list) and 1 <= len(joints) <= MAX_JOINTS
            and all(isinstance(j, str) and j for j in joints) and len(set(joints)) == len(joints)):
        raise ValueError(f'--params-file: joints must be a list of 1 to {MAX_JOINTS} distinct '
                         f'names, got {joints!r}')
    return tuple(joints)


def config_from_args(args):
    """Validate the parsed options together; raise ValueError naming the bad one."""
    params = load_learner_params(args.params_file) if args.params_file else {}
    joints = _joints(args, params)
    if args.limits is not None:
        pairs = args.limits * len(joints) if len(args.limits) == 1 else args.limits
        if len(pairs) != len(joints):
            raise ValueError(f'--limits: {len(pairs)} ranges for {len(joints)} joints')
        limits = tuple(p[0] for p in pairs), tuple(p[1] for p in pairs)
    else:
        limits = limits_from_params(params, joints)
    low, high = limits if limits is not None else ((-math.inf,) * len(joints),
                                                   (math.inf,) * len(joints))
    if args.max_pulse_rate is not None:
        max_pulse_rate = args.max_pulse_rate
    elif 'max_pulses_per_step' in params:
        period = _param_number(params, 'control_period', 0.2)
        if not period > 0:
            raise ValueError(f'--params-file: control_period must be > 0, got {period}')
        max_pulse_rate = _param_number(params, 'max_pulses_per_step', 0) / period
        if not max_pulse_rate > 0:
            raise ValueError('--params-file: max_pulses_per_step must be > 0')
    else:
        max_pulse_rate = DEFAULT_MAX_PULSE_RATE
    limit_margin = (args.limit_margin if args.limit_margin is not None
                    else _param_number(params, 'angle_tolerance', 0.05))
    if not (math.isfinite(limit_margin) and limit_margin >= 0):
        raise ValueError(f'--params-file: angle_tolerance must be >= 0, got {limit_margin}')
    encoder_bits = (args.encoder_bits if args.encoder_bits is not None
                    else params.get('encoder_bits', 32))
    if encoder_bits not in ENCODER_BITS:
        raise ValueError(f'--params-file: encoder_bits must be 16, 32 or 64, got {encoder_bits}')
    if args.move and limits is None:
        raise ValueError('--move needs the joint limits (--limits or --params-file)')
    if args.move and args.move_size <= args.tolerance:
        raise ValueError(f'--move-size ({args.move_size}) must exceed --tolerance '
                         f'({args.tolerance}), or a motionless driver would pass')
    source = args.progress_source or params.get('progress_source', progress.WHEEL)
    if source not in progress.SOURCES:
        raise ValueError(f'--params-file: progress_source must be one of '
                         f'{", ".join(progress.SOURCES)}, got {source!r}')
    topic = args.progress_topic or params.get('progress_topic') or ''
    if source != progress.WHEEL and not topic:
        topic = (ODOM if source == progress.ODOMETRY else POSE).name
    return DriverCheckConfig(
        progress_source=source, progress_topic=topic if source != progress.WHEEL else '',
        joints=tuple(joints), low=tuple(low), high=tuple(high), duration=args.duration,
        discovery_timeout=args.discovery_timeout, min_rate=args.min_rate,
        namespace=args.namespace, move=args.move, move_size=args.move_size,
        move_timeout=args.move_timeout, tolerance=args.tolerance, limit_margin=limit_margin,
        encoder_bits=encoder_bits, max_pulse_rate=max_pulse_rate)
