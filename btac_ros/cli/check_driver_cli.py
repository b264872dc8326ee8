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
from btac_ros.control.contract import ENCODER_BITS, LEARNER_NODE, MAX_JOINTS, ODOM, POSE, \
    WHEEL_ENCODER_BITS
from btac_ros.control.driver_checks import DriverCheckConfig
from btac_ros.cli.args import name_list, nonnegative_float, positive_float

DEFAULT_JOINTS = ('joint1', 'joint2')
DEFAULT_MAX_PULSE_RATE = 2000.0   # pulses/s: 10 revolutions/s of the paper's 200-pulse wheel
DEFAULT_LIMIT_MARGIN = 0.05  # rad outside --limits, without a learner's parameters file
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
                        help="the learner's parameters file (e.g. config/learner.yaml), "
                             'checked as the learner checks it: joints, joint_low, joint_high, '
                             'angle_tolerance, encoder_bits, max_pulses_per_step / '
                             "control_period and progress_source come from it (the learner's "
                             'defaults where it has none)')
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


def learner_config(path):
    """Return the :class:`LearnerConfig` that parameters file ``path`` gives the learner.

    Checked as the learner node checks it (unknown keys and sections, then types and
    ranges), so every value not in the file is the learner's own default. ValueError: one
    line naming the file and the field.
    """
    from btac_ros.control.learner_config import LEARNER_PARAMS, LearnerConfig
    from btac_ros.control.params_file import node_values, ParamsFileError
    from btac_ros.core.settings import ConfigError, from_values
    try:
        return from_values(LearnerConfig, node_values(path, LEARNER_NODE, LEARNER_PARAMS))
    except ParamsFileError as error:
        raise ValueError(f'--params-file: {error}') from None
    except ConfigError as error:
        raise ValueError(f'--params-file: {path}: {error}') from None


def config_from_args(args):
    """Validate the parsed options together; raise ValueError naming the bad one.

    Options win over the learner's parameters file; without a file, the joints are
    ``DEFAULT_JOINTS`` and nothing else comes from the learner.
    """
    learner = learner_config(args.params_file) if args.params_file else None
    joints = args.joints or (learner.joints if learner else DEFAULT_JOINTS)
    if args.limits is not None:
        pairs = args.limits * len(joints) if len(args.limits) == 1 else args.limits
        if len(pairs) != len(joints):
            raise ValueError(f'--limits: {len(pairs)} ranges for {len(joints)} joints')
        limits = tuple(p[0] for p in pairs), tuple(p[1] for p in pairs)
    elif learner is not None and len(learner.joints) == len(joints):
        limits = learner.joint_low, learner.joint_high
    else:
        limits = None
    low, high = limits if limits is not None else ((-math.inf,) * len(joints),
                                                   (math.inf,) * len(joints))
    if args.max_pulse_rate is not None:
        max_pulse_rate = args.max_pulse_rate
    elif learner is not None:
        max_pulse_rate = learner.max_pulses_per_step / learner.control_period
    else:
        max_pulse_rate = DEFAULT_MAX_PULSE_RATE
    limit_margin = args.limit_margin if args.limit_margin is not None \
        else learner.angle_tolerance if learner else DEFAULT_LIMIT_MARGIN
    encoder_bits = args.encoder_bits if args.encoder_bits is not None \
        else learner.encoder_bits if learner else WHEEL_ENCODER_BITS
    if args.move and limits is None:
        raise ValueError('--move needs the joint limits (--limits or --params-file)')
    if args.move and args.move_size <= args.tolerance:
        raise ValueError(f'--move-size ({args.move_size}) must exceed --tolerance '
                         f'({args.tolerance}), or a motionless driver would pass')
    source = args.progress_source or (learner.progress_source if learner else progress.WHEEL)
    topic = args.progress_topic or (learner.progress_topic if learner else '')
    if source != progress.WHEEL and not topic:
        topic = (ODOM if source == progress.ODOMETRY else POSE).name
    return DriverCheckConfig(
        progress_source=source, progress_topic=topic if source != progress.WHEEL else '',
        joints=tuple(joints), low=tuple(low), high=tuple(high), duration=args.duration,
        discovery_timeout=args.discovery_timeout, min_rate=args.min_rate,
        namespace=args.namespace, move=args.move, move_size=args.move_size,
        move_timeout=args.move_timeout, tolerance=args.tolerance, limit_margin=limit_margin,
        encoder_bits=encoder_bits, max_pulse_rate=max_pulse_rate)
