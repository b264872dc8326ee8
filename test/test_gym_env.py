"""RosRobotEnv: a Gymnasium env over the robot contract, against the simulator node."""
import os
import pathlib
import signal
import subprocess
import sys
import time

import gymnasium as gym
import numpy as np
import pytest

from btac_ros.control import processes
from btac_ros.robots.envs import CrawlerEnv
from btac_ros.control import contract as c
from ros_helpers import child_env, fresh_domain, node_argv

pytestmark = pytest.mark.timeout(180)


@pytest.fixture
def domain(tmp_path, monkeypatch):
    """Give the env and its simulator a domain and log folder of this test's own."""
    env = child_env(fresh_domain(), tmp_path)
    for key in ('ROS_DOMAIN_ID', 'ROS_LOG_DIR'):
        monkeypatch.setenv(key, env[key])
    return tmp_path


def ros_env(robot='a', **kw):
    from btac_ros.gym import RosRobotEnv
    return RosRobotEnv(robot, **kw)


EXAMPLE = str(pathlib.Path(__file__).resolve().parents[1] / 'examples' / 'hexapod.yaml')


# The example hexapod: a user's robot file (xacro, package:// meshes) through the simulator
# node; fewer steps (its physics and 12 joints cost the most per step).
@pytest.mark.parametrize('robot, steps', [('a', 500), ('c', 500), (EXAMPLE, 150)])
def test_rewards_equal_the_in_process_env_for_the_same_seed_and_actions(domain, robot, steps):
    env, ref = ros_env(robot, seed=0, log_dir=domain), CrawlerEnv(robot)
    try:
        obs, _ = env.reset(seed=11)
        obs_ref, _ = ref.reset(seed=11)
        np.testing.assert_array_equal(obs, obs_ref)
        rng = np.random.default_rng(3)
        rewards, expected = [], []
        for _ in range(steps):
            action = int(rng.integers(env.action_space.n))
            obs, reward, terminated, truncated, info = env.step(action)
            obs_ref, reward_ref, *_ = ref.step(action)
            np.testing.assert_array_equal(obs, obs_ref)
            rewards.append(reward)
            expected.append(reward_ref)
            assert not terminated and not truncated and not info['stale']
        assert rewards == expected and any(rewards)   # exactly, step by step
    finally:
        env.close()
        ref.close()


def test_it_passes_the_gymnasium_env_checker(domain):
    from gymnasium.utils.env_checker import check_env
    env = ros_env('a', action='multi', obs='angle', log_dir=domain)
    try:
        check_env(env, skip_render_check=True)
    finally:
        env.close()


def test_registered_id_and_bad_actions(domain):
    import btac_ros.gym as bgym
    env = gym.make(bgym.ENV_ID, robot='a', log_dir=domain)
    try:
        env.reset(seed=0)
        for bad in (64, -1, 2.5, [1, 2]):
            with pytest.raises(ValueError, match='action must be'):
                env.step(bad)
        assert env.step(9)[4]['stale'] is False           # still usable after bad actions
    finally:
        env.close()


def scripted(obs, t):
    """Act as a small scripted agent: joint 1 sweeps, joint 2 alternates."""
    return [t % 8, 7 * (t // 2 % 2)]


def test_a_random_and_a_scripted_agent_through_the_contract(domain):
    env = ros_env('a', action='multi', log_dir=domain)
    try:
        for agent in (lambda obs, t: env.action_space.sample(), scripted):
            obs, info = env.reset(seed=2)
            first, pulses = info['encoder_count'], 0
            for t in range(60):
                obs, reward, _, truncated, info = env.step(agent(obs, t))
                assert env.observation_space.contains(obs) and not truncated
                assert reward == max(-128, min(127, info['pulses']))
                pulses += info['pulses']
            # The counter's total moved by the unclipped pulses of the episode.
            assert info['encoder_count'] == first + pulses
    finally:
        env.close()


def test_a_vector_of_two_namespaced_robots_matches_two_in_process_envs(domain):
    from btac_ros.gym import make_vector
    vec = make_vector(2, robot='a', log_dir=domain)
    refs = [CrawlerEnv('a'), CrawlerEnv('a')]
    try:
        vec.reset(seed=20)
        for i, ref in enumerate(refs):
            ref.reset(seed=20 + i)                          # SyncVectorEnv seeds env i with 20 + i
        rng = np.random.default_rng(0)
        for _ in range(30):
            actions = rng.integers(64, size=2)
            _, rewards, _, _, _ = vec.step(actions)
            expected = [ref.step(int(a))[1] for ref, a in zip(refs, actions)]
            assert list(rewards) == expected
        names = {e.unwrapped.node.get_namespace() for e in vec.envs}
        assert names == {'/robot0', '/robot1'}
    finally:
        vec.close()
        for ref in refs:
            ref.close()


def test_a_stalled_simulator_truncates_with_stale_and_never_hangs(domain):
    env = ros_env('a', timeout=1.5, log_dir=domain)
    try:
        env.reset(seed=0)
        env.step(3)
        os.killpg(env._proc.pid, signal.SIGSTOP)            # the simulator stops answering
        try:
            start = time.monotonic()
            _, reward, terminated, truncated, info = env.step(4)
            waited = time.monotonic() - start
        finally:
            os.killpg(env._proc.pid, signal.SIGCONT)
        assert truncated and not terminated and info['stale'] and reward == 0.0
        assert info['resent'] >= 1 and 1.5 <= waited < 10.0
    finally:
        env.close()


def test_no_robot_is_a_timeout_that_names_the_topics(domain):
    start = time.monotonic()
    with pytest.raises(TimeoutError, match=c.JOINT_STATES.name):
        ros_env('a', launch_simulator=False, start_timeout=1.0)
    assert time.monotonic() - start < 10.0


def test_realtime_mode_steps_once_per_control_period(domain):
    argv = node_argv('simulator_node', mode='realtime', robot='a')
    sim = processes.start(argv, dict(os.environ), domain / 'simulator.log')
    try:
        env = ros_env('a', mode='realtime', launch_simulator=False, timeout=20.0)
        try:
            env.reset()
            start = time.monotonic()
            for _ in range(10):
                obs, reward, _, truncated, info = env.step(int(env.action_space.sample()))
                assert not truncated and reward == int(reward)
            period = (time.monotonic() - start) / 10
            assert period == pytest.approx(0.2, abs=0.06), period
        finally:
            env.close()
    finally:
        processes.stop(sim)


# The SB3 snippet of docs/gymnasium.md, made short: these replacements, each of which must hit.
SB3_SHORTER = {'n_steps=512': 'n_steps=64', 'batch_size=64': 'batch_size=32',
               'total_timesteps=5000': 'total_timesteps=128', 'range(1000)': 'range(10)'}


def documented_sb3_snippet():
    """Return the docs' Stable-Baselines3 snippet with fewer steps (SB3_SHORTER)."""
    text = (pathlib.Path(__file__).resolve().parents[1] / 'docs' / 'gymnasium.md').read_text()
    blocks = [b.split('```')[0] for b in text.split('```python\n')[1:]]
    (snippet,) = [b for b in blocks if 'stable_baselines3' in b]
    for long, short in SB3_SHORTER.items():
        assert long in snippet, f'docs/gymnasium.md no longer has {long!r}'
        snippet = snippet.replace(long, short)
    return snippet


def test_the_documented_sb3_snippet_is_the_one_the_next_test_runs():
    snippet = documented_sb3_snippet()
    compile(snippet, 'docs/gymnasium.md', 'exec')
    assert "gym.make('btac_ros/RosRobot-v0'" in snippet and 'model.learn(' in snippet


@pytest.mark.skipif(__import__('importlib').util.find_spec('stable_baselines3') is None,
                    reason='stable-baselines3 is not installed (pip install -e .[peers])')
def test_the_documented_sb3_snippet_runs_with_fewer_steps(domain):
    """Run docs/gymnasium.md's snippet as written, but 128 learning and 10 acting steps."""
    run = subprocess.run([sys.executable, '-c', documented_sb3_snippet()],
                         capture_output=True, text=True, timeout=170, env=dict(os.environ))
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.strip().endswith('cm in 1000 steps')


def test_importing_btac_ros_gym_registers_the_id_without_loading_rclpy():
    import subprocess
    code = ('import sys, gymnasium, btac_ros.gym as g; '
            'print(g.ENV_ID in gymnasium.registry, "rclpy" in sys.modules)')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=60)
    assert out.stdout.split() == ['True', 'False'], out.stderr
