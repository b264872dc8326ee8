"""Learner node: --help without ROS, one-line errors, services, kill -9 / SIGTERM and resume."""
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from btac_ros.control.checkpoint import load_checkpoint
from btac_ros.control.learner_config import LearnerConfig
from btac_ros.control.controller import LearningController
from btac_ros.control import contract as c
from ros_helpers import (child_env, Children, fresh_domain, InProcess, node_argv, wait_for)

pytestmark = pytest.mark.timeout(90)


def test_help_prints_parameters_without_ros():
    code = ('import sys; from btac_ros.ros import learner_node, simulator_node; '
            "learner_node.main(['learner', '--help']); "
            "simulator_node.main(['simulator', '-h']); print('rclpy' in sys.modules)")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    assert 'alpha_pi' in out.stdout and 'checkpoint_interval' in out.stdout
    assert 'physics_hz' in out.stdout and 'publish_rate' in out.stdout
    assert out.stdout.strip().endswith('False')  # rclpy never imported


@pytest.mark.parametrize('params, words', [
    ({'alpha_v': -1.0}, "learner: invalid parameter 'alpha_v': must be a finite number > 0"),
    ({'joints': "['joint1', 'joint1']"}, "learner: invalid parameter 'joints'"),
    ({'joints': "['a', 'b', 'c']"}, "learner: invalid parameter 'joint_low'"),
])
def test_bad_parameter_exits_with_one_line(tmp_path, params, words):
    env = child_env(fresh_domain(), tmp_path)
    out = subprocess.run(node_argv('learner_node', **params), env=env, capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(words), out.stderr


def learner_node(g, **params):
    """Build a LearnerNode in ``g`` as the node's main does: declared parameters."""
    from btac_ros.control.learner_config import LEARNER_PARAMS
    from btac_ros.core.settings import from_values
    from btac_ros.ros.learner_node import LearnerNode
    from btac_ros.ros.params import declare
    node = g.node('learner', **params)
    cfg = from_values(LearnerConfig, declare(node, LEARNER_PARAMS))
    return cfg, LearnerNode(node, cfg)


@pytest.fixture
def inproc(tmp_path):
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64, Float64MultiArray, Int32
    from std_srvs.srv import SetBool, Trigger
    from btac_ros.ros.qos import RELIABLE_QOS
    g = InProcess(fresh_domain())
    try:
        g.cfg, g.learner = learner_node(g, checkpoint_path=str(tmp_path / 'c.npz'),
                                        checkpoint_interval=0, stale_timeout=30.0,
                                        resend_timeout=30.0)
        probe = g.node('probe')
        g.commands, g.rewards, g.distances = [], [], []
        g.pub_js = probe.create_publisher(JointState, c.JOINT_STATES.name, RELIABLE_QOS)
        g.pub_enc = probe.create_publisher(Int32, c.WHEEL_ENCODER.name, RELIABLE_QOS)
        subs = [probe.create_subscription(Float64MultiArray,
                                          c.COMMANDS.name,
                                          g.commands.append, RELIABLE_QOS),
                probe.create_subscription(Float64, c.REWARD.absolute().lstrip('/'),
                                          g.rewards.append, 10),
                probe.create_subscription(Float64, c.DISTANCE.absolute().lstrip('/'),
                                          g.distances.append, 10)]
        g.save = probe.create_client(Trigger, c.SAVE_CHECKPOINT.on(c.LEARNER_NODE))
        g.set_learning = probe.create_client(SetBool, c.SET_LEARNING.on(c.LEARNER_NODE))
        g.Trigger, g.SetBool, g.JointState, g.Int32 = Trigger, SetBool, JointState, Int32
        g.wait_matched(g.pub_js, g.pub_enc, *subs, g.learner.sub_js, g.learner.sub_enc,
                       g.learner.pub_cmd, g.learner.pub_reward, g.learner.pub_distance)
        yield g
    finally:
        g.close()


def drive(g, steps, t0=0):
    """Play a toy simulator for ``steps`` lockstep steps: pulses follow joint 1's command."""
    count, t = 0, t0
    for _ in range(steps):
        msg = g.JointState(name=['joint1', 'joint2'], position=[0.0, 0.0])
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t * 200_000_000, 10**9)
        n = len(g.commands)
        g.pub_js.publish(msg)
        g.pub_enc.publish(g.Int32(data=count))
        wait_for(lambda: len(g.commands) > n, 10, g.spin, 'a command')
        count += int(round(30 * g.commands[-1].data[0]))
        t += 1
    return t


def test_services_pause_resume_and_save(inproc):
    g = inproc
    t = drive(g, 30)
    wait_for(lambda: len(g.rewards) >= 29 and len(g.distances) >= 29, 5, g.spin, 'rewards')
    assert g.distances[-1].data == pytest.approx(g.learner.loop.ctl.distance_m)
    response = g.call(g.set_learning, g.SetBool.Request(data=False))
    assert response.success and not g.learner.loop.ctl.learning
    before = {k: v.copy() for k, v in g.learner.loop.ctl.agent.state_dict().items()}
    t = drive(g, 20, t)
    for k, v in g.learner.loop.ctl.agent.state_dict().items():
        np.testing.assert_array_equal(v, before[k])  # paused: acted, nothing learned
    assert g.call(g.set_learning, g.SetBool.Request(data=True)).success
    drive(g, 20, t)
    after = g.learner.loop.ctl.agent.state_dict()
    assert any(not np.array_equal(after[k], before[k]) for k in after)
    response = g.call(g.save, g.Trigger.Request())
    assert response.success, response.message
    ckpt = load_checkpoint(g.cfg.checkpoint_path, config_hash=g.cfg.learner_hash(),
                           shapes=LearningController(g.cfg).param_shapes())
    assert ckpt['step'] == g.learner.loop.ctl.step_count == 69
    np.testing.assert_array_equal(ckpt['params']['theta'], after['theta'])


def test_read_only_parameters_are_rejected_live_ones_apply_at_the_next_step(inproc):
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    g = inproc
    client = AsyncParameterClient(g.nodes[-1], 'learner')
    wait_for(lambda: client.services_are_ready(), 10, g.spin, 'parameter services')

    def set_params(**values):
        future = client.set_parameters([Parameter(k, value=v) for k, v in values.items()])
        wait_for(future.done, 10, g.spin, 'set_parameters')
        return future.result().results
    t = drive(g, 5)
    for name, value in [('joints', ['a', 'b']), ('positions', 4), ('algorithm', 'flat'),
                        ('checkpoint_path', '/tmp/x.npz'), ('mode', 'realtime')]:
        (result,) = set_params(**{name: value})
        assert not result.successful and 'read-only' in result.reason and name in result.reason
    assert g.learner.cfg.joints == ('joint1', 'joint2')
    (bad,) = set_params(alpha_pi=-1.0)
    assert not bad.successful and "'alpha_pi'" in bad.reason
    ok = set_params(alpha_pi=0.05, max_step_change=0.1, stale_timeout=20)
    assert all(r.successful for r in ok)
    assert g.learner.loop.ctl.agent.alpha_pi == 0.1  # taken at the next step, not before
    drive(g, 1, t)
    assert g.learner.loop.ctl.agent.alpha_pi == 0.05 and g.learner.loop.ctl.safety.max_step == 0.1
    assert g.learner.loop.watchdog.timeout == 20.0 and g.learner.loop.cfg.stale_timeout == 20.0
    assert g.call(g.save, g.Trigger.Request()).success
    ckpt = load_checkpoint(g.cfg.checkpoint_path, config_hash=g.cfg.learner_hash(),
                           shapes=LearningController(g.cfg).param_shapes())
    assert ckpt['live']['alpha_pi'] == 0.05 and ckpt['live']['max_step_change'] == 0.1


def test_a_step_never_uses_an_observation_from_the_future(tmp_path):
    """Realtime, wall clock: a joint state stamped 10 s ahead is never the one a step uses."""
    import time
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray, Int32
    from btac_ros.ros.qos import RELIABLE_QOS
    g = InProcess(fresh_domain())
    try:
        _, learner = learner_node(g, mode='realtime', control_period=0.05)
        probe = g.node('probe')
        commands = []
        pub_js = probe.create_publisher(JointState, c.JOINT_STATES.name, RELIABLE_QOS)
        pub_enc = probe.create_publisher(Int32, c.WHEEL_ENCODER.name, RELIABLE_QOS)
        sub = probe.create_subscription(Float64MultiArray,
                                        c.COMMANDS.name,
                                        commands.append, RELIABLE_QOS)
        g.wait_matched(pub_js, pub_enc, sub, learner.sub_js, learner.sub_enc, learner.pub_cmd)
        stamps = []
        for ahead in (0, 10 * 10**9):
            stamp = time.time_ns() - 10**6 + ahead
            msg = JointState(name=['joint1', 'joint2'], position=[0.1, -0.1])
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 10**9)
            pub_js.publish(msg)
            pub_enc.publish(Int32(data=len(stamps)))
            stamps.append(stamp)
        wait_for(lambda: commands, 10, g.spin, 'a command')
        assert learner.loop.last_obs_stamp == stamps[0]
        assert min(learner.loop.stats.age) >= 0.0
        assert commands[0].layout.dim[0].label.startswith('period:')
    finally:
        g.close()


def test_kill_9_then_restart_resumes_from_the_checkpoint(tmp_path):
    env = child_env(fresh_domain(), tmp_path)
    kids = Children(env, tmp_path)
    ckpt_path = tmp_path / 'ckpt.npz'
    interval = 50
    learner_params = {'use_sim_time': 'true', 'checkpoint_path': ckpt_path,
                      'checkpoint_interval': interval, 'steps_csv': tmp_path / 'steps.csv'}
    try:
        kids.start('simulator', node_argv('simulator_node', use_sim_time='true'))
        learner = kids.start('learner', node_argv('learner_node', **learner_params))

        def last_step():
            path = tmp_path / 'steps.csv'
            # Complete lines only (a buffer flush may end mid-line).
            lines = path.read_text().split('\n')[:-1] if path.exists() else []
            return int(lines[-1].split(',')[0]) if len(lines) > 1 else 0
        # The step log is flushed every 100 rows and at each checkpoint.
        wait_for(lambda: last_step() >= 200, 60, what='200 steps')
        os.killpg(learner.pid, signal.SIGKILL)
        learner.wait(timeout=10)
        logged = last_step()
        shapes = LearningController(LearnerConfig()).param_shapes()
        ckpt = load_checkpoint(ckpt_path, config_hash=LearnerConfig().learner_hash(),
                               shapes=shapes)  # intact: loads and checks
        assert ckpt['step'] % interval == 0 and 0 <= logged - ckpt['step'] <= interval
        # The kill may land inside a checkpoint write (row 200 is flushed just before the
        # step-200 checkpoint): then its temporary file is left; the restart removes it.
        leftovers = set(tmp_path.glob('ckpt.npz.*.tmp'))
        interrupted = bool(leftovers)
        # Restart; then SIGTERM: it saves a checkpoint of its last step on the way out.
        learner = kids.start('learner2', node_argv('learner_node', **learner_params))
        wait_for(lambda: last_step() >= ckpt['step'] + 100, 60, what='100 more steps')
        assert f'resumed from {ckpt_path} at step {ckpt["step"]}' in kids.log('learner2')
        # The running learner may be inside a write of its own: only the old ones must be gone.
        assert not leftovers & set(tmp_path.glob('ckpt.npz.*.tmp'))
        assert ('interrupted write' in kids.log('learner2')) == interrupted
        learner.send_signal(signal.SIGTERM)
        assert learner.wait(timeout=20) == 0, kids.log('learner2')
        assert not list(tmp_path.glob('ckpt.npz.*.tmp'))  # a clean exit leaves none
        final = load_checkpoint(ckpt_path, config_hash=LearnerConfig().learner_hash(),
                                shapes=shapes)
        assert final['step'] == last_step() >= ckpt['step'] + 100
        assert not np.array_equal(final['params']['theta'], ckpt['params']['theta'])
        steps = [int(line.split(',')[0])
                 for line in (tmp_path / 'steps.csv').read_text().splitlines()[1:]]
        assert steps == list(range(1, final['step'] + 1))  # each step logged once
    finally:
        kids.close()
