"""Executors: every task once, results independent of the executor and the worker count."""
import sys

import pytest

from btac_ros.cli import executors, robot_cli

pytestmark = pytest.mark.timeout(180)

TASKS = [robot_cli.Task(r, a, s, 8) for r in ('a', 'b') for a in ('btac', 'random')
         for s in (0, 1)]


def results(executor, jobs):
    out = {}
    for task, curve in executors.run(robot_cli.run_task, TASKS, executor, jobs):
        assert task not in out
        out[task] = curve.tolist()
    assert set(out) == set(TASKS)
    return out


def test_local_one_and_two_workers_agree():
    one = results('local', 1)
    assert one == results('local', 2)
    assert one[TASKS[0]] != one[TASKS[2]] or one[TASKS[1]] != one[TASKS[3]]


def test_no_tasks_and_unknown_executor():
    assert list(executors.run(robot_cli.run_task, [], 'local', 2)) == []
    with pytest.raises(ValueError, match='dask'):
        list(executors.run(robot_cli.run_task, TASKS, 'dask', 1))


def test_missing_ray_is_one_line_exit_2(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, 'ray', None)  # import ray raises ImportError
    with pytest.raises(executors.ExecutorError, match=r'pip install'):
        list(executors.run(robot_cli.run_task, TASKS, 'ray', 2))
    from btac_ros.cli import main
    argv = ['robot', '--executor', 'ray', '--runs', '1', '--steps', '5', '--no-plot',
            '--out', str(tmp_path)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('btac robot: error: --executor ray')


def test_worker_environment_is_restored(monkeypatch):
    monkeypatch.setenv('OMP_NUM_THREADS', '7')
    monkeypatch.delenv('MKL_NUM_THREADS', raising=False)
    with executors._environ(executors.WORKER_ENV):
        import os
        assert os.environ['OMP_NUM_THREADS'] == '1'
    assert os.environ['OMP_NUM_THREADS'] == '7' and 'MKL_NUM_THREADS' not in os.environ
