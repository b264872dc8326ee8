"""Nodes check their parameters file first, refuse a wrong peer, say what they wait for.

A lockstep learner refuses a driver; each node says what it waits for, the learner how the
run ended.
"""
import os
import pathlib
import re
import signal
import subprocess
import sys
import time

import pytest

from ros_helpers import child_env, Children, fresh_domain, node_argv

pytestmark = pytest.mark.timeout(120)
ROOT = pathlib.Path(__file__).resolve().parents[1]

NODES = {'learner': 'learner_node', 'simulator': 'simulator_node',
         'servo_driver': 'servo_driver_node', 'marker_tracker': 'marker_tracker_node',
         'recorder': 'recorder_node', 'gamepad': 'gamepad_node'}
# A key of each node to misspell, and the spelling.
TYPOS = {'learner': ('alpah_v', 'alpha_v'), 'simulator': ('robt', 'robot'),
         'servo_driver': ('pulse_hi_us', 'pulse_high_us'),
         'marker_tracker': ('marker_hieght', 'marker_height'), 'recorder': ('topcs', 'topics'),
         'gamepad': ('autorepeat', 'autorepeat_rate')}
CASES = ('unknown key', 'unknown section', 'missing file', 'not YAML', 'unknown -p')


def bad_file(tmp_path, node, case):
    """Return (argv tail, what the one line must say) of one bad case."""
    typo, right = TYPOS[node]
    path = tmp_path / f'{node}_{case.replace(" ", "_")}.yaml'
    if case == 'unknown key':
        path.write_text(f'{node}:\n  ros__parameters:\n    {typo}: 1\n')
        return ['--params-file', str(path)], f"'{typo}' is not a {node} parameter; did you " \
                                             f"mean '{right}'?"
    if case == 'unknown section':
        path.write_text(f'{node}x:\n  ros__parameters:\n    {right}: 1\n')
        return ['--params-file', str(path)], f"section '{node}x' matches no node; did you " \
                                             f"mean '{node}'?"
    if case == 'missing file':
        return ['--params-file', str(path)], 'no such parameters file'
    if case == 'not YAML':
        path.write_text(f'{node}:\n  ros__parameters:\n    {right}: [1, 2\n')
        return ['--params-file', str(path)], 'not valid YAML at line 4, column 1'
    return ['-p', f'{typo}:=1'], f"'{typo}' is not a {node} parameter; did you mean '{right}'?"


@pytest.fixture(scope='module')
def refusals(tmp_path_factory):
    """Start every node with every bad case, all at once; return {(node, case): result}."""
    tmp = tmp_path_factory.mktemp('bad_files')
    env = child_env(fresh_domain(), tmp)
    procs = {}
    for node, module in NODES.items():
        for case in CASES:
            tail, expected = bad_file(tmp, node, case)
            argv = [sys.executable, '-m', f'btac_ros.ros.{module}', '--ros-args', *tail]
            procs[node, case] = (subprocess.Popen(
                argv, env=env, text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL), expected)
    results = {}
    try:
        for key, (proc, expected) in procs.items():
            out, _ = proc.communicate(timeout=90)
            results[key] = (proc.returncode, out, expected)
    finally:
        for proc, _ in procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    return results


@pytest.mark.parametrize('node', NODES)
@pytest.mark.parametrize('case', CASES)
def test_a_bad_parameters_file_is_one_line_and_exit_2(refusals, node, case):
    status, out, expected = refusals[node, case]
    lines = out.strip().splitlines()
    assert status == 2 and len(lines) == 1, out
    assert lines[0].startswith(f'{node}: ') and expected in lines[0], lines[0]


@pytest.fixture
def kids(tmp_path):
    domain = fresh_domain()
    children = Children(child_env(domain, tmp_path), tmp_path)
    children.domain = domain
    yield children
    children.close()


def wait_exit(proc, timeout):
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        return None


def test_a_lockstep_learner_refuses_a_driver_and_says_to_use_realtime(kids, tmp_path):
    kids.start('driver', node_argv('servo_driver_node', hardware='mock', encoder='none'))
    ckpt = tmp_path / 'run.npz'
    learner = kids.start('learner', node_argv('learner_node', checkpoint_path=ckpt))
    t0 = time.monotonic()
    assert wait_exit(learner, 60) == 2, kids.log('learner')
    took = time.monotonic() - t0
    lines = [line for line in kids.log('learner').splitlines() if 'lockstep is for' in line]
    assert len(lines) == 1, kids.log('learner')
    assert lines[0].startswith('learner: mode is lockstep, but the joint states come every ')
    assert 'a driver needs mode: realtime' in lines[0]
    assert not ckpt.exists()  # a refused run writes no checkpoint
    print(f'refused {took:.1f} s after start (start-up included)')


def test_the_shipped_real_robot_file_runs_against_the_same_driver(kids):
    kids.start('driver', node_argv('servo_driver_node', hardware='mock', encoder='none'))
    learner = kids.start('learner', [*node_argv('learner_node', max_steps=5), '--params-file',
                                     str(ROOT / 'config' / 'real_robot.yaml')])
    assert wait_exit(learner, 60) == 0, kids.log('learner')
    log = kids.log('learner')
    assert 'lockstep is for' not in log
    assert re.search(r'stopped after 5 steps, -?\d+\.\d{3} m; no checkpoint', log), log


def test_a_bad_joy_mapping_is_one_line_and_exit_2(tmp_path):
    path = tmp_path / 'pad.yaml'
    path.write_text('estop: 1\nresme: 7\n')
    run = subprocess.run(node_argv('learner_node', joy_mapping=path), capture_output=True,
                         text=True, timeout=60, env=child_env(fresh_domain(), tmp_path))
    assert run.returncode == 2 and run.stderr.strip().splitlines() == [
        f"learner: invalid parameter 'joy_mapping': {path}: 'resme' is not a joy mapping "
        "parameter; did you mean 'resume'?"]


def test_a_node_without_peers_says_what_it_waits_for_and_how_it_ended(kids):
    from btac_ros.control.contract import COMMANDS, JOINT_STATES, WHEEL_ENCODER
    learner = kids.start('learner', node_argv('learner_node'))
    sim_waits = 'waiting on ROS domain'
    deadline = time.monotonic() + 60
    while sim_waits not in kids.log('learner') and time.monotonic() < deadline:
        time.sleep(0.2)
    line = next(line for line in kids.log('learner').splitlines() if sim_waits in line)
    assert f'waiting on ROS domain {kids.domain} for: ' in line
    for topic in (COMMANDS.name, JOINT_STATES.name, WHEEL_ENCODER.name):
        assert topic in line
    os.killpg(learner.pid, signal.SIGINT)
    assert wait_exit(learner, 20) == 0
    assert 'stopped after 0 steps, 0.000 m; no checkpoint' in kids.log('learner')
