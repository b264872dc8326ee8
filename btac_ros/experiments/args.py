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
