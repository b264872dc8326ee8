"""``btac puddle``: files and columns, same seed -> same bytes, --jobs invariance, bad options."""
import csv
import hashlib
import subprocess
import sys

import pytest

from btac_ros.cli import puddle_cli

TINY = ['--runs', '3', '--trials', '4', '--actions', '4,8', '--dp-grid', '21']
GOLDEN_ARGS = ['--runs', '3', '--trials', '5', '--actions', '4,16', '--dp-grid', '21',
               '--seed', '7', '--jobs', '1', '--no-plot']
GOLDEN_CURVES_SHA256 = 'e1a2c291e6a308f7661f8aee4d1f810b2f73083125d5fa967b2060d28ec95305'
"""SHA-256 of curves.csv of ``btac puddle`` with GOLDEN_ARGS, computed with the code as it
landed. Refactoring the kernels must keep every cost, hence this file, byte for byte."""


def run_btac(*args):
    return subprocess.run([sys.executable, '-m', 'btac_ros.cli', 'puddle', *args],
                          capture_output=True, text=True, timeout=120)


def cli(tmp_path, name, *extra):
    from btac_ros.cli import main
    out = tmp_path / name
    assert main(['puddle', *TINY, '--out', str(out), *extra]) == 0
    return out


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv('BTAC_CACHE_DIR', str(tmp_path / 'cache'))


def test_end_to_end_files_and_columns(tmp_path, capsys):
    out = cli(tmp_path, 'a', '--jobs', '1')
    with open(out / 'curves.csv', newline='') as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ['algorithm', 'actions', 'trial', 'mean_cost', 'se_cost', 'runs']
    assert len(rows) == 5 * 2 * 4
    assert {r['algorithm'] for r in rows} == {'btac', 'btac-random', 'flat', 'q', 'sarsa'}
    assert all(float(r['mean_cost']) >= 1.0 and r['runs'] == '3' for r in rows)
    with open(out / 'optimum.csv', newline='') as f:
        opt = list(csv.DictReader(f))
    assert [r['actions'] for r in opt] == ['4', '8']
    assert all(10.0 < float(r['optimal_cost']) < 40.0 for r in opt)
    for name in ('btac', 'btac-random', 'flat', 'q', 'sarsa'):
        assert (out / f'{name}.png').read_bytes()[:4] == b'\x89PNG'
    printed = capsys.readouterr().out
    assert 'trials 1-4' in printed and 'm=8 / m=4' in printed
    assert printed.strip() == (out / 'summary.txt').read_text().strip()


def test_curves_csv_matches_golden_hash(tmp_path):
    from btac_ros.cli import main
    out = tmp_path / 'golden'
    assert main(['puddle', *GOLDEN_ARGS, '--out', str(out)]) == 0
    digest = hashlib.sha256((out / 'curves.csv').read_bytes()).hexdigest()
    assert digest == GOLDEN_CURVES_SHA256


def test_same_seed_same_bytes_and_jobs_invariant(tmp_path):
    a = cli(tmp_path, 'a', '--jobs', '1', '--no-plot', '--seed', '5')
    b = cli(tmp_path, 'b', '--jobs', '2', '--no-plot', '--seed', '5')
    c = cli(tmp_path, 'c', '--jobs', '1', '--no-plot', '--seed', '6')
    assert (a / 'curves.csv').read_bytes() == (b / 'curves.csv').read_bytes()
    assert (a / 'optimum.csv').read_bytes() == (b / 'optimum.csv').read_bytes()
    assert (a / 'curves.csv').read_bytes() != (c / 'curves.csv').read_bytes()


@pytest.mark.parametrize('args,needle', [
    (['--algorithms', 'btac,dqn'], 'dqn'),
    (['--algorithms', 'q,q'], '--algorithms'),
    (['--actions', '4,1'], '--actions'),
    (['--actions', '4,x'], '--actions'),
    (['--actions', '4,4'], '--actions'),
    (['--runs', '0'], '--runs'),
    (['--runs', 'many'], '--runs'),
    (['--trials', '0'], '--trials'),
    (['--jobs', '0'], '--jobs'),
    (['--seed', '-1'], '--seed'),
    (['--dp-grid', '5'], '--dp-grid'),
])
def test_bad_option_is_one_line_exit_2(tmp_path, capsys, args, needle):
    from btac_ros.cli import main
    with pytest.raises(SystemExit) as exc:
        main(['puddle', *args, '--out', str(tmp_path / 'never')])
    assert exc.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and lines[0].startswith('btac puddle: error')
    assert not (tmp_path / 'never').exists()


def test_bad_option_exits_2_from_the_command_line(tmp_path):
    result = run_btac('--runs', '0', '--out', str(tmp_path / 'never'))
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        'btac puddle: error: argument --runs: must be >= 1, got 0']
    assert not (tmp_path / 'never').exists()


def test_unwritable_out_is_one_line_exit_2(tmp_path, capsys):
    from btac_ros.cli import main
    (tmp_path / 'file').write_text('')
    assert main(['puddle', *TINY, '--out', str(tmp_path / 'file' / 'sub')]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('btac puddle: error: cannot create --out')


def test_summary_ratio_uses_4_and_64():
    import numpy as np

    class R:
        costs = {('btac', m): np.full((2, 3), float(m)) for m in (4, 16, 64)}

    lines = puddle_cli.summary_table(['btac'], [4, 16, 64], R(), {4: 1.0, 16: 1.0, 64: 1.0}, 3)
    text = '\n'.join(lines)
    assert 'm=64 / m=4' in text and '16.00' in text
