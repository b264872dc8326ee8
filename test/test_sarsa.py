"""SARSA(lambda) with epsilon-greedy (sec. 3.5): hand-computed updates and traces."""
import numpy as np
import pytest

from btac_ros.core.sarsa import accumulate_q_trace, Sarsa
from helpers import ScriptedRng


def test_accumulate_q_trace():
    e = np.zeros((2, 3))
    accumulate_q_trace(e, 1, np.array([0, 2]), np.array([0.5, 2.0]))
    accumulate_q_trace(e, 1, np.array([2]), np.array([1.0]))
    np.testing.assert_allclose(e, [[0, 0, 0], [0.5, 0, 3.0]])


def test_hand_computed_sarsa_lambda_updates():
    s = Sarsa(2, 2)                          # alpha 0.1, epsilon 0.1, lambda 0.9, gamma 1
    s.rng = ScriptedRng([0.5, 0.5, 0.5], [1, 0])
    x0, x1, x2 = np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([1.0, 0.0])
    assert s.start(x0) == 1                  # tie, integers(2) = 1
    # a1 first: Q(x1) = (0, 0), tie -> 0. delta = -1 + Q(x1, 0) - Q(x0, 1) = -1.
    # e[1] = x0; w = 0.1 * -1 * e -> w[1] = (-0.1, 0); e -> 0.9 e.
    assert s.step(-1.0, x1) == 0
    np.testing.assert_allclose(s.w, [[0, 0], [-0.1, 0]])
    np.testing.assert_allclose(s.e, [[0, 0], [0.9, 0]])
    # a2: Q(x2) = (0, -0.1) -> 0. delta = -1 + Q(x2, 0) - Q(x1, 0) = -1.
    # e[0] += x1 -> (0, 1); w += 0.1 * -1 * e: w[0] = (0, -0.1), w[1] = (-0.19, 0).
    assert s.step(-1.0, x2) == 0
    np.testing.assert_allclose(s.w, [[0, -0.1], [-0.19, 0]])
    np.testing.assert_allclose(s.e, [[0, 0.9], [0.81, 0]])
    # Terminal: no action drawn; delta = 5 - Q(x2, 0) = 5; e[0] += x2 -> (1, 0.9);
    # w[0] = (0.5, -0.1 + 0.45), w[1] = (-0.19 + 0.405, 0).
    assert s.step(5.0, x1, terminated=True) is None
    np.testing.assert_allclose(s.w, [[0.5, 0.35], [0.215, 0]])
    assert s.rng.uniforms == [] and s.rng.ints == []


def test_truncation_bootstraps_on_the_next_action():
    s = Sarsa(2, 2)
    s.w[:] = [[1.0, 3.0], [2.0, -1.0]]
    s.rng = ScriptedRng([0.5, 0.05], [1])
    assert s.start(np.array([1.0, 0.0])) == 1             # greedy: Q(x0) = (1, 2)
    # a' explores: integers(2) = 1, Q(x1, 1) = -1 -> delta = 0 + (-1) - 2 = -3.
    assert s.step(0.0, np.array([0.0, 1.0]), truncated=True) is None
    assert s.delta == pytest.approx(-3.0)


def test_hand_computed_update_with_discount():
    s = Sarsa(2, 2, alpha=0.1, lambda_=0.8, gamma=0.5)
    s.w[:] = [[1.0, 3.0], [2.0, -1.0]]
    s.rng = ScriptedRng([0.5, 0.5])
    x0, x1 = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    assert s.start(x0) == 1                               # greedy: Q(x0) = (1, 2)
    # a1: Q(x1) = (3, -1) -> 0. delta = 0 + 0.5 * Q(x1, 0) - Q(x0, 1) = 1.5 - 2 = -0.5.
    # e[1] = x0; w += 0.1 * -0.5 * e -> w[1] = (1.95, -1); e *= 0.5 * 0.8 -> e[1] = (0.4, 0).
    assert s.step(0.0, x1) == 0
    assert s.delta == pytest.approx(-0.5)
    np.testing.assert_allclose(s.w, [[1.0, 3.0], [1.95, -1.0]])
    np.testing.assert_allclose(s.e, [[0.0, 0.0], [0.4, 0.0]])
    # Terminal: delta = 1 + 0 - Q(x1, 0) = -2; e[0] += x1 -> (0, 1);
    # w += 0.1 * -2 * e: w[0] = (1, 3 - 0.2) = (1, 2.8), w[1] = (1.95 - 0.08, -1) = (1.87, -1).
    assert s.step(1.0, x0, terminated=True) is None
    assert s.delta == pytest.approx(-2.0)
    np.testing.assert_allclose(s.w, [[1.0, 2.8], [1.87, -1.0]])
    np.testing.assert_allclose(s.e, [[0.0, 0.4], [0.16, 0.0]])


def test_paper_defaults():
    s = Sarsa(4, 2)
    assert (s.alpha, s.epsilon, s.lambda_, s.gamma) == (0.1, 0.1, 0.9, 1.0)


def test_traces_reset_at_episode_start():
    s = Sarsa(3, 2, rng=0)
    s.start(np.ones(2))
    s.step(-1.0, np.ones(2))
    assert s.e.any()
    s.start(np.ones(2))
    assert not s.e.any()


def test_learns_a_two_armed_choice():
    # One state, action 1 pays 1 and action 0 pays 0: greedy settles on 1.
    s = Sarsa(2, 1, rng=0)
    x = np.array([1.0])
    for _ in range(200):
        a = s.start(x)
        s.step(float(a == 1), x, terminated=True)
    assert s.w[0, 0] < s.w[1, 0]
    assert s.w[1, 0] == pytest.approx(1.0, abs=0.05)


def test_state_dict_and_bad_input():
    s = Sarsa(4, 3, rng=0)
    with pytest.raises(ValueError, match="'w'"):
        s.load_state_dict({'w': np.zeros((4, 2))})
    with pytest.raises(ValueError, match='lambda_'):
        Sarsa(4, 3, lambda_=2.0)
    with pytest.raises(ValueError, match='n_actions'):
        Sarsa(0, 3)
    s.start(np.ones(3))
    with pytest.raises(ValueError, match='x_next'):
        s.step(0.0, np.ones(4))
    with pytest.raises(ValueError, match='reward'):
        s.step(np.inf, np.ones(3))
    assert not s.w.any()
