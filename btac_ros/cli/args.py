"""Argument types shared by the ``btac`` sub-commands: argparse reports a bad value in one line.

Each callable is an argparse ``type=``: it returns the parsed value or raises
``argparse.ArgumentTypeError`` with the reason, which argparse prints as
``btac <command>: error: argument --name: <reason>`` and exits with status 2.
"""
import argparse
import sys


def _number(kind, text):
    try:
        return kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None


def positive_int(text):
    """Parse an int >= 1."""
    value = _number(int, text)
    if value < 1:
        raise argparse.ArgumentTypeError(f'must be >= 1, got {value}')
    return value


def nonnegative_int(text):
    """Parse an int >= 0."""
    value = _number(int, text)
    if value < 0:
        raise argparse.ArgumentTypeError(f'must be >= 0, got {value}')
    return value


ROS_DOMAINS = range(0, 233)  # the ROS_DOMAIN_ID values rmw accepts with the default ports


def domain_id(text):
    """Parse a ROS_DOMAIN_ID (0-232)."""
    value = _number(int, text)
    if value not in ROS_DOMAINS:
        raise argparse.ArgumentTypeError(f'must be a ROS_DOMAIN_ID of 0-232, got {value}')
    return value


def positive_float(text):
    """Parse a finite float > 0."""
    value = _number(float, text)
    if not 0.0 < value < float('inf'):
        raise argparse.ArgumentTypeError(f'must be a finite number > 0, got {text}')
    return value


def nonnegative_float(text):
    """Parse a finite float >= 0."""
    value = _number(float, text)
    if not 0.0 <= value < float('inf'):
        raise argparse.ArgumentTypeError(f'must be a finite number >= 0, got {text}')
    return value


def name_list(max_items):
    """Return a type that parses a comma list of 1 to ``max_items`` distinct, non-empty names."""
    def parse(text):
        items = [x.strip() for x in text.split(',')]
        if not 1 <= len(items) <= max_items or not all(items) or len(set(items)) != len(items):
            raise argparse.ArgumentTypeError(
                f'must be a comma list of 1 to {max_items} distinct non-empty names, '
                f'got {text!r}')
        return tuple(items)
    parse.__name__ = 'name list'
    return parse


def comma_list(choices):
    """Return a type that parses a comma list of distinct names out of ``choices``."""
    def parse(text):
        items = [x.strip() for x in text.split(',') if x.strip()]
        bad = [x for x in items if x not in choices]
        if not items or bad or len(set(items)) != len(items):
            raise argparse.ArgumentTypeError(
                f'must be a comma list of distinct {"/".join(choices)}, got {text!r}')
        return tuple(items)
    parse.__name__ = 'comma list'
    return parse


def add_no_plot(parser, what):
    """Add ``--no-plot`` (one spelling for every sub-command): skip writing ``what``."""
    parser.add_argument('--no-plot', action='store_true', help=f'skip {what}')


def fail(command, message):
    """Print ``btac <command>: error: <message>`` (one line) on stderr; return exit status 2."""
    sys.stderr.write(f'btac {command}: error: {message}\n')
    return 2


def robot_arg(text):
    """Parse a robot: a shipped name (a, b, c) or a robot file, loaded and checked.

    Returns the name, or the file's absolute path (what the simulator node and worker
    processes take).
    """
    from btac_ros.robots.models import model, spec
    try:
        model(text)
        return spec(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_robot_argument(parser):
    """Add ``--robot``: a shipped robot or a robot file (one spelling for every command)."""
    parser.add_argument('--robot', default='a', type=robot_arg,
                        help='simulated robot: a, b, c (the 8-servo quadruped) or a robot file '
                             '(docs/your_robot.md) (a)')


def robot_list(text):
    """Parse a comma list of distinct robots (names or robot files, as :func:`robot_arg`)."""
    items = [x.strip() for x in text.split(',') if x.strip()]
    if not items:
        raise argparse.ArgumentTypeError(f'must be a comma list of robots, got {text!r}')
    robots = tuple(robot_arg(x) for x in items)
    if len(set(robots)) != len(robots):
        raise argparse.ArgumentTypeError(f'a robot is named twice in {text!r}')
    from btac_ros.robots.models import label
    names = [label(r) for r in robots]
    if len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f'two robots have the same name in {text!r} '
                                         f'({", ".join(names)}): rename one in its file')
    return robots


robot_list.__name__ = 'robot list'
