"""Gymnasium crawler envs (2 and 8 joints): check_env, seeding, actions, observations, reward."""
from gymnasium.utils.env_checker import check_env
import numpy as np
import pytest

from btac_ros.robots.envs import CrawlerAEnv, CrawlerBEnv, CrawlerCEnv, CrawlerEnv, ENV_CLASSES
from btac_ros.robots.models import ROBOTS


@pytest.fixture(scope='module')
def env_a():
    env = CrawlerAEnv()
    yield env
    env.close()


@pytest.mark.parametrize('cls, kwargs', [
    (CrawlerAEnv, {}),
    (CrawlerBEnv, {}),
    (CrawlerAEnv, {'obs': 'angle', 'action': 'multi', 'measured': True}),
    (CrawlerBEnv, {'obs': 'index', 'action': 'multi', 'measured': True}),
    (CrawlerCEnv, {}),
    (CrawlerCEnv, {'obs': 'angle', 'action': 'multi', 'measured': True}),
])
def test_check_env(cls, kwargs):
    env = cls(**kwargs)
    try:
        check_env(env, skip_render_check=True)
    finally:
        env.close()


def _rollout(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    trace = [tuple(obs)]
    for a in actions:
        obs, r, terminated, truncated, info = env.step(a)
        trace.append((tuple(obs), r, info['encoder_count']))
    return trace


def test_reset_seed_is_deterministic(env_a):
    actions = np.random.default_rng(0).integers(0, 64, 15)
    first = _rollout(env_a, 11, actions)
    _rollout(env_a, 12, actions[:5])
    assert _rollout(env_a, 11, actions) == first
    starts = {tuple(env_a.reset(seed=s)[0]) for s in range(6)}
    assert len(starts) > 1


def test_flat_action_is_row_major(env_a):
    env_a.reset(seed=0)
    obs, *_ = env_a.step(8 * 5 + 2)
    assert tuple(obs) == (5, 2)  # observation = commanded indices
    np.testing.assert_array_equal(env_a.decode_action(np.int64(63)), (7, 7))


def test_eight_joint_spaces_and_row_major_flat_action():
    env = CrawlerCEnv()
    try:
        assert env.n_joints == 8 and env.action_space.n == 8 ** 8
        np.testing.assert_array_equal(env.observation_space.nvec, [8] * 8)
        index = (1, 0, 2, 7, 3, 6, 4, 5)
        flat = env.encode_action(index)
        assert flat == int(''.join(map(str, index)), 8)  # row-major = base-8 digits
        np.testing.assert_array_equal(env.decode_action(flat), index)
        np.testing.assert_array_equal(env.decode_action(8 ** 8 - 1), [7] * 8)
        env.reset(seed=0)
        obs, *_ = env.step(flat)
        np.testing.assert_array_equal(obs, index)
        for bad in (8 ** 8, -1, (1, 2)):
            with pytest.raises(ValueError, match='action'):
                env.step(bad)
    finally:
        env.close()
    env = CrawlerCEnv(action='multi')
    try:
        env.reset(seed=0)
        with pytest.raises(ValueError, match='action'):
            env.step(np.zeros(2, dtype=np.int64))
        obs, *_ = env.step(np.arange(8))
        np.testing.assert_array_equal(obs, np.arange(8))
    finally:
        env.close()


def test_reset_seed_is_deterministic_eight_joints():
    env = CrawlerCEnv()
    try:
        actions = np.random.default_rng(0).integers(0, 8 ** 8, 10)
        first = _rollout(env, 4, actions)
        _rollout(env, 5, actions[:3])
        assert _rollout(env, 4, actions) == first
        starts = {tuple(env.reset(seed=s)[0]) for s in range(4)}
        assert len(starts) > 1
    finally:
        env.close()


@pytest.mark.parametrize('bad', [64, -1, 3.5, True, (1, 2), '3', None])
def test_bad_discrete_action(env_a, bad):
    env_a.reset(seed=0)
    with pytest.raises(ValueError, match='action'):
        env_a.step(bad)


@pytest.mark.parametrize('bad', [(8, 0), (0, -1), (1.0, 2.0), 5, (1, 2, 3)])
def test_bad_multi_action(bad):
    env = CrawlerAEnv(action='multi')
    try:
        env.reset(seed=0)
        with pytest.raises(ValueError, match='action'):
            env.step(np.asarray(bad))
    finally:
        env.close()


def test_commanded_vs_measured_state():
    env = CrawlerAEnv(measured=True)
    try:
        env.reset(seed=0, options={'start_index': (0, 0)})
        obs, *_ = env.step(8 * 0 + 7)  # a 7-position elbow jump: not reached in 0.2 s
        assert obs[1] < 7
        env.reset(seed=0, options={'start_index': (0, 0)})
        obs, *_ = env.step(8 * 0 + 1)
        assert tuple(obs) == (0, 1)
    finally:
        env.close()


def test_reward_is_the_clipped_pulse_count(env_a):
    env_a.reset(seed=0)
    for a in (7, 47, 40, 0):
        _, r, _, _, info = env_a.step(a)
        assert r == max(-128, min(127, info['pulses']))
    env_a.sim.wheel.roll(1.0)  # the wheel jumps 1 m forward during the next step
    _, r, _, _, info = env_a.step(0)
    assert info['pulses'] > 127 and r == 127.0
    env_a.sim.wheel.roll(-1.0)
    _, r, _, _, info = env_a.step(0)
    assert info['pulses'] < -128 and r == -128.0


def test_resting_robot_gets_zero_reward(env_a):
    env_a.reset(seed=0, options={'start_index': (0, 3)})
    env_a.step(3)
    rewards = [env_a.step(3)[1] for _ in range(3)]  # keep the same targets: at rest
    assert rewards == [0.0, 0.0, 0.0]


def test_truncation_and_bad_options():
    env = CrawlerEnv('b', max_episode_steps=3)
    try:
        env.reset(seed=0)
        flags = [env.step(0)[3] for _ in range(3)]
        assert flags == [False, False, True]
    finally:
        env.close()
    with pytest.raises(ValueError, match='obs'):
        CrawlerEnv('a', obs='pixels')
    with pytest.raises(ValueError, match='max_episode_steps'):
        CrawlerEnv('a', max_episode_steps=0)


def test_registered_with_gymnasium():
    import gymnasium as gym
    assert tuple(ENV_CLASSES) == ROBOTS
    for robot, n in (('b', 2), ('c', 8)):
        env = gym.make(f'btac_ros.robots.envs:Crawler{robot.upper()}-v0', action='multi')
        try:
            obs, _ = env.reset(seed=2)
            assert env.action_space.shape == (n,) and obs.shape == (n,)
            assert env.unwrapped.robot == robot
        finally:
            env.close()
