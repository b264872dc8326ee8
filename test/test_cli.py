"""The btac command line: sub-commands and one-line errors."""
import subprocess
import sys


def run_btac(*args):
    return subprocess.run([sys.executable, '-m', 'btac_ros.cli', *args],
                          capture_output=True, text=True, timeout=60)


def test_unknown_command_is_one_line_exit_2():
    result = run_btac('no-such-command')
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1
    assert 'no-such-command' in result.stderr


def test_help_lists_commands():
    result = run_btac('--help')
    assert result.returncode == 0
    from btac_ros.cli import COMMANDS
    for name in COMMANDS:
        assert name in result.stdout


def test_help_works_under_python_OO():
    """``python -OO`` drops docstrings: every --help must be built from plain strings."""
    runs = [['-m', 'btac_ros.cli', '--help']]
    from btac_ros.cli import COMMANDS
    runs += [['-m', 'btac_ros.cli', name, '--help'] for name in COMMANDS]
    runs += [['-m', f'btac_ros.ros.{node}', '--help']
             for node in ('learner_node', 'simulator_node', 'servo_driver_node', 'recorder_node',
                          'marker_tracker_node', 'gamepad_node', 'viewer_node')]
    for argv in runs:
        result = subprocess.run([sys.executable, '-OO', *argv], capture_output=True,
                                text=True, timeout=60)
        assert result.returncode == 0 and result.stdout.startswith('usage: '), \
            (argv, result.stderr[-500:])
