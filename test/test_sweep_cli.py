"""``btac sweep``: cells, bad input, byte-identical CSV across executors, resume, held-out."""
import csv
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from btac_ros.cli import main
from btac_ros.core.settings import PAPER_ROBOT
from btac_ros.cli import robot_cli, sweep_cli as sweep

pytestmark = pytest.mark.timeout(240)

# Two cells x 2 robots x 2 algorithms x 2 seeds of 40 steps (+ 2 gaits): 18 short runs.
SMALL = ['--robots', 'a,b', '--algorithms', 'btac,flat', '--param', 'alpha_pi=0.1',
         '--param', 'lambda=0.5', '--runs', '2', '--steps', '40', '--no-plot']


def run_sweep_cli(out, *extra):
    assert main(['sweep', '--out', str(out)] + SMALL + list(extra)) == 0
    return (out / 'sweep.csv').read_bytes()


@pytest.fixture(scope='module')
def reference(tmp_path_factory):
    """Return the CSV of an uninterrupted sweep in this process (one local worker)."""
    return run_sweep_cli(tmp_path_factory.mktemp('ref'), '--jobs', '1')


def test_cells_one_at_a_time_and_grid():
    params = [('alpha_pi', (0.1, 0.3)), ('gamma', (0.8, 0.95))]
    one = sweep.cells(params)
    assert [(p, v) for p, v, _ in one] == [('alpha_pi', '0.1'), ('alpha_pi', '0.3'),
                                          ('gamma', '0.8'), ('gamma', '0.95')]
    grid = sweep.cells(params, grid=True)
    assert len(grid) == 4 and grid[1][:2] == ('alpha_pi;gamma', '0.1;0.95')
    s = sweep.cell_settings(PAPER_ROBOT, {'lambda': 0.5, 'alpha_pi': 0.3})
    assert (s.lambda_v, s.lambda_pi, s.alpha_pi, s.alpha_v, s.gamma) == (0.5, 0.5, 0.3, 0.1, 0.9)
    # A run's file name holds every rate it depends on.
    a = robot_cli.Task('a', 'btac', 3, 60, s)
    b = robot_cli.Task('a', 'btac', 3, 60, sweep.cell_settings(s, {'lambda_pi': 0.7}))
    assert sweep.run_name(a) != sweep.run_name(b)


@pytest.mark.parametrize('param, what', [
    ('beta=0.1', "unknown parameter 'beta'"),
    ('alpha_pi=0.1,0', 'alpha_pi=0 is outside its valid range'),
    ('gamma=1', 'gamma=1 is outside its valid range'),
    ('lambda=-0.1', 'lambda=-0.1 is outside'),
    ('alpha_v=', 'alpha_v: empty list'),
    ('alpha_v', 'alpha_v: empty list'),
    ('gamma=0.9,x', "'x' is not a number"),
])
def test_bad_param_one_line_exit_2(capsys, tmp_path, param, what):
    with pytest.raises(SystemExit) as exc:
        main(['sweep', '--out', str(tmp_path), '--param', param])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('btac sweep: error: argument --param')
    assert what in err
    assert not (tmp_path / 'sweep.csv').exists()


def test_csv_rows_and_table(reference, tmp_path, capsys):
    rows = list(csv.reader(reference.decode().splitlines()))
    assert tuple(rows[0]) == sweep.COLUMNS
    keys = [tuple(r[:5]) for r in rows[1:]]
    assert len(keys) == len(set(keys)) == 2 * 2 * 2 * 2
    assert {r[3] for r in rows[1:] if r[2] == 'lambda'} == {'0.5'}
    # The paired seeds: alpha_pi = 0.1 is the paper's setting, the rows equal `btac robot`.
    paper = robot_cli.run_sweep(('a',), ('btac',), [0], 40, jobs=1)[('a', 'btac', 0, 40)]
    row = next(r for r in rows if r[:5] == ['a', 'btac', 'alpha_pi', '0.1', '0'])
    assert row[5] == f'{robot_cli.last_distance(paper * robot_cli.CM_PER_PULSE):.4f}'


def test_csv_is_byte_identical_for_one_and_two_local_workers(reference, tmp_path):
    assert run_sweep_cli(tmp_path, '--jobs', '2') == reference


def test_csv_is_byte_identical_on_ray(reference, tmp_path, ray_instance):
    assert run_sweep_cli(tmp_path, '--executor', 'ray', '--jobs', '2') == reference
    assert ray_instance.is_initialized()  # the caller's Ray instance was used and left running


def test_resume_after_kill_loses_and_duplicates_no_cell(reference, tmp_path):
    out = tmp_path / 'killed'
    runs = out / 'runs'
    argv = [sys.executable, '-m', 'btac_ros.cli', 'sweep', '--out', str(out), '--jobs', '1']
    proc = subprocess.Popen(argv + SMALL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if runs.is_dir() and len(list(runs.glob('*.npy'))) >= 3:
                break
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    done = len(list(runs.glob('*.npy')))
    assert 3 <= done < 18, f'the sweep should be killed midway, {done} of 18 runs were done'
    assert not (out / 'sweep.csv').exists()
    stamps = {p.name: p.stat().st_mtime_ns for p in runs.glob('*.npy')}
    assert run_sweep_cli(out, '--jobs', '2') == reference
    # The finished runs were not run again.
    assert all(pathlib.Path(runs / n).stat().st_mtime_ns == t for n, t in stamps.items())
    assert len(list(runs.glob('*.npy'))) == 18
    assert not [p for p in os.listdir(runs) if not p.endswith('.npy')]


def _rows(seed, values):
    """Rows of two cells on robots a and b: {(robot, value): last1000_cm}."""
    return [{'robot': r, 'algorithm': 'btac', 'param': 'alpha_pi', 'value': v,
             'seed': str(seed + k), 'last1000_cm': str(values[(r, v)] + k % 2)}
            for r in ('a', 'b') for v in ('0.1', '0.3') for k in range(20)]


def test_choice_never_reads_held_out_rows():
    gait = {'a': 1000.0, 'b': 500.0}
    selection = _rows(0, {('a', '0.1'): 700, ('a', '0.3'): 650,
                          ('b', '0.1'): 200, ('b', '0.3'): 400})
    # On held-out seeds the other cell wins everywhere, by far.
    held_out = _rows(1000, {('a', '0.1'): 0, ('a', '0.3'): 5000,
                            ('b', '0.1'): 5000, ('b', '0.3'): 0})
    chosen = sweep.choose(selection, gait)
    assert chosen == ({('a', 'btac'): ('alpha_pi', '0.1'), ('b', 'btac'): ('alpha_pi', '0.3')},
                      {'btac': ('alpha_pi', '0.3')})
    assert sweep.choose(held_out + selection, gait) == chosen
    assert sweep.choose(selection + held_out, gait) == chosen
    # The same rows under selection seeds would change the choice: they matter if read.
    relabelled = [dict(r, seed=str(int(r['seed']) - 1000 + 100)) for r in held_out]
    assert sweep.choose(relabelled + selection, gait, seeds=range(200)) != chosen
    assert sweep.choose(held_out, gait) == ({}, {})


def test_held_out_and_selection_seeds_are_disjoint():
    assert not set(sweep.SELECTION_SEEDS) & set(sweep.HELD_OUT_SEEDS)
    assert len(sweep.SELECTION_SEEDS) == len(sweep.HELD_OUT_SEEDS) == 20


def test_figures_and_table_are_written(tmp_path, capsys):
    out = tmp_path / 'fig'
    argv = ['sweep', '--out', str(out), '--robots', 'b', '--algorithms', 'btac',
            '--param', 'gamma=0.8,0.9', '--runs', '2', '--steps', '30', '--jobs', '1']
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert 'best on the selection seeds' in text and 'robot b btac: gamma=' in text
    assert (out / 'sweep_b.png').stat().st_size > 10_000
    assert (out / 'table.txt').read_text().splitlines()[2].startswith('robot')
    rows = sweep.read_rows(out / 'sweep.csv')
    assert np.isfinite([float(r['last1000_cm']) for r in rows]).all()
