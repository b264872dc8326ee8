"""Puddle world (Fig. 1, sec. 2.2): geometry, dynamics, episode end, Gymnasium API."""
import math
import warnings

import gymnasium
from gymnasium.utils.env_checker import check_env
import numpy as np
import pytest

from btac_ros.puddle.env import action_direction, ENV_ID, GOAL_SUM, is_goal, move, \
    puddle_depth, PuddleWorldEnv, reward_at


@pytest.mark.parametrize('point, depth', [
    ((0.275, 0.75), 0.1),    # centre of the horizontal puddle's axis
    ((0.45, 0.6), 0.1),      # on the vertical puddle's axis
    ((0.45, 0.75), 0.2),     # on both axes: both puddles count
    ((0.05, 0.75), 0.05),    # 0.05 beyond the left end point
    ((0.45, 0.35), 0.05),    # 0.05 below the lower end point
    ((0.5, 0.5), 0.05),      # 0.05 right of the vertical axis
    ((0.2, 0.8), 0.05),      # 0.05 above the horizontal axis
    ((0.0, 0.75), 0.0),      # exactly on the edge
    ((0.9, 0.1), 0.0),
])
def test_known_depths_and_rewards(point, depth):
    assert puddle_depth(*point) == pytest.approx(depth, abs=1e-12)
    assert reward_at(*point) == pytest.approx(-1.0 - 400.0 * depth, abs=1e-9)


def test_depth_at_segment_centre_gives_minus_41():
    assert reward_at(0.275, 0.75) == pytest.approx(-41.0)


def test_goal_test():
    assert is_goal(1.0, 0.95) and is_goal(0.95, 1.0) and is_goal(1.0, 1.0)
    assert not is_goal(0.9, 0.95) and not is_goal(0.0, 1.0)
    # The boundary belongs to the goal: 0.95 + 0.95 == 1.9 exactly in float64.
    assert 0.95 + 0.95 == GOAL_SUM and is_goal(0.95, 0.95)
    assert not is_goal(0.95, 0.95 - 1e-12)
    assert GOAL_SUM == 1.9


@pytest.mark.parametrize('k, m, expected', [
    (0, 4, (0.05, 0.0)), (1, 4, (0.0, 0.05)), (2, 4, (-0.05, 0.0)), (3, 4, (0.0, -0.05)),
    (1, 8, (0.05 / math.sqrt(2), 0.05 / math.sqrt(2))), (48, 64, (0.0, -0.05))])
def test_action_directions_counter_clockwise_from_plus_x(k, m, expected):
    np.testing.assert_allclose(action_direction(k, m), expected, atol=1e-15)


def test_move_clips_to_the_unit_square():
    assert move(0.99, 0.5, 0.05, 0.0, 0.0, 0.0) == (1.0, 0.5)
    assert move(0.01, 0.02, -0.05, -0.05, 0.001, 0.0) == (0.0, 0.0)
    assert move(0.5, 0.5, 0.05, 0.0, 0.001, -0.002) == pytest.approx((0.551, 0.498))


def test_env_clips_at_the_wall():
    env = PuddleWorldEnv(4)
    env.reset(seed=0, options={'state': (1.0, 0.5)})
    for _ in range(5):
        obs, *_ = env.step(0)    # push into the right wall
        assert obs[0] == 1.0
    env.reset(options={'state': (0.3, 0.0)})
    obs, *_ = env.step(3)
    assert obs[1] == 0.0


def test_step_mean_and_noise_match_the_rule():
    m = 8
    env = PuddleWorldEnv(m)
    env.reset(seed=3)
    for k in (0, 3, 5):
        d = []
        for _ in range(400):
            env.reset(options={'state': (0.5, 0.5)})
            obs, *_ = env.step(k)
            d.append(obs - 0.5)
        d = np.array(d)
        np.testing.assert_allclose(d.mean(axis=0), action_direction(k, m), atol=0.0015)
        np.testing.assert_allclose(d.std(axis=0), [0.01, 0.01], rtol=0.15)


def test_reward_is_charged_at_the_state_entered_and_info():
    env = PuddleWorldEnv(16)
    env.reset(seed=1, options={'state': (0.25, 0.7)})
    obs, reward, *_, info = env.step(4)     # up, into the horizontal puddle
    assert reward == pytest.approx(reward_at(*obs))
    assert info['puddle_depth'] == pytest.approx(puddle_depth(*obs))
    assert reward < -10.0


def test_termination_on_entering_the_goal():
    env = PuddleWorldEnv(4)
    env.reset(seed=2, options={'state': (1.0, 0.86)})
    obs, reward, terminated, truncated, _ = env.step(1)   # up by 0.05 to about 0.91
    assert terminated and not truncated
    assert obs.sum() >= 1.9
    assert reward == pytest.approx(-1.0)


def test_truncation_at_the_step_cap():
    env = PuddleWorldEnv(4, max_episode_steps=3)
    env.reset(seed=0, options={'state': (0.1, 0.1)})
    flags = [env.step(2)[2:4] for _ in range(3)]
    assert flags == [(False, False), (False, False), (False, True)]


def test_start_is_uniform_over_non_goal_states_and_seeded():
    env = PuddleWorldEnv(4)
    starts = np.array([env.reset(seed=s)[0] for s in range(1500)])
    assert np.all(starts.sum(axis=1) < 1.9)
    assert np.all((starts >= 0.0) & (starts <= 1.0))
    np.testing.assert_allclose(starts.mean(axis=0), [0.5, 0.5], atol=0.03)
    np.testing.assert_array_equal(env.reset(seed=7)[0], PuddleWorldEnv(4).reset(seed=7)[0])


def test_same_seed_same_trajectory():
    def run(seed):
        env = PuddleWorldEnv(32)
        obs, _ = env.reset(seed=seed)
        out = [obs]
        actions = np.random.default_rng(0).integers(32, size=200)
        for a in actions:
            obs, r, term, trunc, _ = env.step(int(a))
            out.append(np.append(obs, r))
            if term:
                break
        return np.concatenate(out)
    np.testing.assert_array_equal(run(11), run(11))
    assert not np.array_equal(run(11), run(12))


def test_check_env_passes():
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        for m in (2, 4, 64):
            check_env(PuddleWorldEnv(m), skip_render_check=True)


def test_spaces():
    env = PuddleWorldEnv(64)
    assert env.action_space.n == 64
    assert env.observation_space.shape == (2,)
    assert env.observation_space.dtype == np.float64


@pytest.mark.parametrize('m', [1, 0, -4, 2.5, True, '4'])
def test_bad_number_of_actions(m):
    with pytest.raises(ValueError, match='n_actions'):
        PuddleWorldEnv(m)


@pytest.mark.parametrize('action', [4, -1, 1.5, None, True, np.array([1])])
def test_bad_action(action):
    env = PuddleWorldEnv(4)
    env.reset(seed=0)
    with pytest.raises(ValueError, match='action'):
        env.step(action)


@pytest.mark.parametrize('action', [np.int64(3), np.array(2), np.uint8(1)])
def test_numpy_integer_action_is_accepted(action):
    numpy_env, int_env = PuddleWorldEnv(4), PuddleWorldEnv(4)
    numpy_env.reset(seed=0)
    int_env.reset(seed=0)
    obs, reward, *flags = numpy_env.step(action)
    obs_int, reward_int, *flags_int = int_env.step(int(action))
    np.testing.assert_array_equal(obs, obs_int)
    assert reward == reward_int and flags == flags_int


@pytest.mark.parametrize('state', [(1.0, 0.95), (0.5, 1.2), (np.nan, 0.1), (0.1,)])
def test_bad_start_state(state):
    with pytest.raises(ValueError, match='state'):
        PuddleWorldEnv(4).reset(seed=0, options={'state': state})


def test_step_before_reset():
    with pytest.raises(RuntimeError):
        PuddleWorldEnv(4).step(0)


def test_bad_step_cap():
    with pytest.raises(ValueError, match='max_episode_steps'):
        PuddleWorldEnv(4, max_episode_steps=0)


def test_make_puddle_world_matches_direct_construction():
    made = gymnasium.make(ENV_ID, n_actions=16)
    direct = PuddleWorldEnv(n_actions=16)
    assert ENV_ID == 'btac_ros/PuddleWorld-v0'
    assert made.action_space.n == 16
    obs_made, _ = made.reset(seed=3)
    obs_direct, _ = direct.reset(seed=3)
    np.testing.assert_array_equal(obs_made, obs_direct)
    step_made = made.step(5)
    step_direct = direct.step(5)
    np.testing.assert_array_equal(step_made[0], step_direct[0])
    assert step_made[1:4] == step_direct[1:4]
