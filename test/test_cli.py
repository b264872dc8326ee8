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
    for name in ('puddle', 'robot', 'graph', 'check-driver'):
        assert name in result.stdout
