"""The two-process graph: learning end to end, same-seed determinism, STALE and recovery."""
import json
import math
import signal
import time

import numpy as np
import pytest

from btac_ros.cli import main as btac
from btac_ros.control.checkpoint import load_checkpoint
from btac_ros.control.learner_config import LearnerConfig
from btac_ros.control.controller import LearningController
from btac_ros.robots.crawler import default_servo
from btac_ros.cli import graph
from btac_ros.control import contract as c
from ros_helpers import child_env, Children, fresh_domain, InProcess, node_argv, wait_for

pytestmark = pytest.mark.timeout(120)
STEPS = 2000
SEED = 0


def run(out, steps=STEPS):
    code, _ = graph.run_graph(graph.GraphRun(
            'a', steps, SEED, out, progress=False, domain_id=fresh_domain()))
    assert code == 0, (out / 'learner.log').read_text()
    return graph.read_steps(out / 'steps.csv'), json.loads((out / 'summary.json').read_text())


def test_end_to_end_learns_within_limits_and_is_deterministic(tmp_path):
    (step, reward, distance), info = run(tmp_path / 'one')
    np.testing.assert_array_equal(step, np.arange(1, STEPS + 1))
    servo = default_servo('a')
    assert np.all(np.array(info['command_min']) >= np.array(servo.low))
    assert np.all(np.array(info['command_max']) <= np.array(servo.high))
    assert info['parameters_finite'] and info['steps'] == STEPS
    cfg = LearnerConfig(joint_low=servo.low, joint_high=servo.high)
    ckpt = load_checkpoint(tmp_path / 'one' / 'checkpoint.npz', config_hash=cfg.learner_hash(),
                           shapes=LearningController(cfg).param_shapes())
    assert ckpt['step'] == STEPS
    assert distance[-1] == pytest.approx(info['distance_m'] * 100, abs=1e-3)
    # It learns to crawl: the second 1000 steps go more than twice as far as the first.
    first, second = distance[999], distance[-1] - distance[999]
    assert second > 2 * max(first, 0.0) and second > 100.0, (first, second)
    # The same seed again: the identical reward sequence (its first 250 steps).
    (_, reward2, _), _ = run(tmp_path / 'two', 250)
    np.testing.assert_array_equal(reward[:250], reward2)


def test_realtime_mode_steps_on_the_control_period(tmp_path):
    start = time.monotonic()
    code, _ = graph.run_graph(graph.GraphRun('b', 8, 1, tmp_path, realtime=True, progress=False,
                              domain_id=fresh_domain()))
    assert code == 0, (tmp_path / 'learner.log').read_text()
    info = json.loads((tmp_path / 'summary.json').read_text())
    assert info['steps'] == 8
    # 0.2 s per step in wall-clock time: 7 periods (1.4 s) between the first and the last
    # step. The times are taken inside the callbacks, so a late first callback on a loaded
    # machine shortens the span; 3/4 of it still tells the timer from stepping on the 50 Hz
    # joint states (0.14 s), lockstep (~0.03 s) or a 0.1 s timer (0.7 s). A period may be
    # skipped when the machine stalls, hence the upper bound.
    assert 0.75 * 7 * 0.2 <= info['stepping_s'] <= 3.0
    assert time.monotonic() - start > 1.4
    servo = default_servo('b')
    assert np.all(np.array(info['command_min']) >= np.array(servo.low))
    assert np.all(np.array(info['command_max']) <= np.array(servo.high))


def test_the_learner_drives_an_8_servo_robot_through_servo_driver_on_the_simulated_bus(
        tmp_path):
    # The learner's state from the angles the servos measure.
    code, _ = graph.run_graph(graph.GraphRun(
            'c', 15, 0, tmp_path, progress=False, domain_id=fresh_domain(),
            bus='dynamixel', extra=('-p', 'state:=measured')))
    assert code == 0, (tmp_path / 'learner.log').read_text()
    info = json.loads((tmp_path / 'summary.json').read_text())
    assert info['steps'] == 15 and info['parameters_finite']
    driver = (tmp_path / 'driver.log').read_text()
    assert '8 dynamixel servos [1, 2, 3, 4, 5, 6, 7, 8] (xl430-w250)' in driver
    commands = int(driver.split('stopped after ')[1].split()[0])
    assert commands >= 14 and 'servos torque off' in driver   # every step went over the bus


def test_bus_refuses_bag_and_other_progress(capsys):
    for extra in (['--bag'], ['--progress', 'odometry']):
        assert btac(['graph', '--bus', 'feetech', *extra]) == 2
        err = capsys.readouterr().err
        assert err.startswith('btac graph: error: --bus:') and err.count('\n') == 1


def test_variant_scale_is_for_held_out_variants_and_reaches_the_simulator(capsys, tmp_path):
    assert btac(['graph', '--variant-seed', '999', '--variant-scale', '2']) == 2
    err = capsys.readouterr().err
    assert err.startswith('btac graph: error: --variant-scale:') and err.count('\n') == 1
    sim, _ = graph.node_commands('a', 10, 0, tmp_path, variant=1000, variant_scale=2.0)
    assert 'variant:=1000' in sim and 'variant_scale:=2.0' in sim
    assert not any('variant_scale' in a for a in graph.node_commands('a', 10, 0, tmp_path)[0])


def test_graph_honours_a_set_ros_domain_id(tmp_path, capsys, monkeypatch):
    domain = fresh_domain()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
    assert graph.graph_domain() == domain and graph.graph_domain(0) == 0
    assert btac(['graph', '--steps', '20', '--no-progress', '--out', str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert f'ROS domain {domain}' in out.splitlines()[0]
    assert graph.graph_domain(7) == 7                          # --domain wins
    assert graph.ros_env(tmp_path, 7)['ROS_DOMAIN_ID'] == '7'
    monkeypatch.delenv('ROS_DOMAIN_ID')
    assert all(1 <= graph.graph_domain() <= 90 for _ in range(20))


def test_sigterm_stops_the_run_and_every_node(tmp_path):
    import subprocess
    import sys
    out = tmp_path / 'run'
    proc = subprocess.Popen([sys.executable, '-m', 'btac_ros.cli', 'graph', '--realtime',
                             '--steps', '100000', '--no-progress', '--out', str(out),
                             '--domain', str(fresh_domain())], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        log = out / 'learner.log'
        wait_for(lambda: log.exists() and 'stepping' in log.read_text(), 60, None,
                 'the learner stepping')
        time.sleep(0.5)
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    left = subprocess.run(['pgrep', '-f', str(out)], capture_output=True, text=True).stdout
    assert proc.returncode != 0 and left == '', left


def test_graph_checks_its_params_file_before_starting_anything(tmp_path, capsys):
    path = tmp_path / 'typo.yaml'
    path.write_text('learner:\n  ros__parameters:\n    joint_lo: [-0.3, -0.3]\n')
    assert btac(['graph', '--params-file', str(path), '--out', str(tmp_path / 'run')]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and "did you mean 'joint_low'?" in err
    assert not (tmp_path / 'run').exists()


def test_cli_rejects_bad_options(capsys):
    for argv, words in ((['--steps', '0'], 'argument --steps: must be >= 1, got 0'),
                        (['--robot', 'z'], "argument --robot: robot must be one of 'a', 'b', "
                                           "'c' or a robot file"),
                        (['--algorithm', 'q'], "argument --algorithm: invalid choice: 'q'"),
                        (['--seed', 'x'], "argument --seed: expected a number, got 'x'"),
                        (['--domain', '233'], 'argument --domain: must be a ROS_DOMAIN_ID')):
        with pytest.raises(SystemExit) as exit_info:
            btac(['graph', *argv])
        assert exit_info.value.code == 2
        err = capsys.readouterr().err
        assert err.startswith(f'btac graph: error: {words}') and err.count('\n') == 1


def test_simulator_stop_makes_the_learner_stale_then_it_recovers(tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    domain = fresh_domain()
    kids = Children(child_env(domain, tmp_path), tmp_path)
    g = InProcess(domain)
    diags = []
    g.node('watcher').create_subscription(DiagnosticArray, c.DIAGNOSTICS.name, diags.append, 10)

    def learner_status():
        for d in reversed(diags):
            if d.status[0].name.startswith('learner'):
                return d.status[0].level, {kv.key: kv.value for kv in d.status[0].values}
        return None, {}
    sim_argv = node_argv('simulator_node', use_sim_time='true')
    try:
        sim = kids.start('simulator', sim_argv)
        kids.start('learner', node_argv('learner_node', use_sim_time='true',
                                        stale_timeout=1.0))
        wait_for(lambda: int(learner_status()[1].get('step', 0)) > 20, 60, g.spin,
                 'learning steps')
        sim.send_signal(signal.SIGINT)
        sim.wait(timeout=10)
        # STALE after the 1 s timeout (plus slack for a loaded machine).
        wait_for(lambda: learner_status()[0] == b'\x03', 4.0, g.spin, 'STALE')
        stale_step = int(learner_status()[1]['step'])
        kids.start('simulator2', sim_argv)
        wait_for(lambda: int(learner_status()[1].get('step', 0)) > stale_step + 20, 60,
                 g.spin, 'learning again')
        level, values = learner_status()
        assert level in (b'\x00', b'\x01') and values['state'] == 'OK'
        # >= 1: a loaded machine may add a spurious stall past the timeout.
        assert int(values['stale_events']) >= 1 and int(values['fresh_transitions']) >= 2
        assert int(values['time_backwards']) >= 1  # the new simulator starts at t = 0
    finally:
        kids.close()
        g.close()


def test_the_learner_learns_from_the_simulators_odometry(tmp_path):
    code, _ = graph.run_graph(graph.GraphRun(
            'a', 300, 2, tmp_path, progress=False, domain_id=fresh_domain(),
            source='odometry'))
    assert code == 0, (tmp_path / 'learner.log').read_text()
    step, reward, distance = graph.read_steps(tmp_path / 'steps.csv')
    info = json.loads((tmp_path / 'summary.json').read_text())
    # No bad input; the lockstep's own re-publications and re-sends at start (the first
    # odometry message still on its way) may show (seen once in a fresh-clone CI run).
    seen = {k for k, v in info['counters'].items() if v}
    assert info['steps'] == 300 and seen <= {'duplicate_joint_states', 'resent_commands'}, \
        info['counters']
    # Rewards are displacements along x in wheel pulses (pi * 0.03 / 200 m), not whole
    # pulses; none is clipped in a step of a crawler, so they add up to the distance.
    assert np.any(reward != np.round(reward))
    unit_cm = math.pi * 3.0 / 200
    assert reward.sum() * unit_cm == pytest.approx(distance[-1], abs=1e-3)
    assert distance[-1] == pytest.approx(info['distance_m'] * 100, abs=1e-3)


def test_btac_graph_learns_from_the_camera_and_writes_the_tracker_table(tmp_path, capsys):
    code = btac(['graph', '--robot', 'a', '--steps', '300', '--progress', 'camera', '--out',
                 str(tmp_path), '--no-progress'])
    out = capsys.readouterr().out
    assert code == 0, (tmp_path / 'learner.log').read_text()[-2000:]
    table = np.loadtxt(tmp_path / 'tracker.csv', delimiter=',', skiprows=1, ndmin=2)
    assert (tmp_path / 'tracker.csv').read_text().startswith('step,x,y,true_x,true_y\n')
    assert len(table) >= 290 and (tmp_path / 'tracker.png').exists()
    error = np.hypot(table[:, 1] - table[:, 3], table[:, 2] - table[:, 4])
    assert np.median(error) < 0.005 and np.percentile(error, 95) < 0.015
    assert 'tracking: ' in out and 'error median' in out
    info = json.loads((tmp_path / 'summary.json').read_text())
    assert info['steps'] == 300 and info['parameters_finite']
    # No bad input: only carry-backs, frames without the marker, and the lockstep's own
    # re-publications and re-sends (while the first pose is on its way).
    seen = {k for k, v in info['counters'].items() if v}
    assert seen <= {'repositions', 'missing_pose', 'duplicate_joint_states',
                    'resent_commands'}, info['counters']
