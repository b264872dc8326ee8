"""Q-learning with epsilon-greedy (sec. 3.5): hand-computed updates, tie-breaking, bad input."""
import numpy as np
import pytest

from btac_ros.core.q_learning import epsilon_greedy, greedy_action, QLearning
from helpers import ScriptedRng


def test_epsilon_greedy_draws():
    q = np.array([0.0, 2.0, 2.0, -1.0])
    # u = 0.05 < epsilon: uniform action from integers(4).
    assert epsilon_greedy(q, 0.1, ScriptedRng([0.05], [3])) == 3
    # u = 0.5: greedy; two ties (1, 2) -> integers(2) = 1 picks action 2.
    assert epsilon_greedy(q, 0.1, ScriptedRng([0.5], [1])) == 2
    # A single best action draws no tie-breaker.
    assert greedy_action(np.array([0.0, 1.0]), ScriptedRng([])) == 1


def test_ties_are_broken_uniformly():
    rng = np.random.default_rng(0)
    counts = np.bincount([greedy_action(np.array([1.0, 0.0, 1.0, 1.0]), rng)
                          for _ in range(3000)], minlength=4)
    assert counts[1] == 0
    assert np.all(np.abs(counts[[0, 2, 3]] - 1000) < 100)


def test_hand_computed_q_learning_updates():
    q = QLearning(2, 2)                        # alpha 0.5, epsilon 0.1, gamma 1
    q.rng = ScriptedRng([0.5, 0.5, 0.5], [1, 0])
    x0, x1, x2 = np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([1.0, 0.0])
    # w = 0: greedy with a tie, integers(2) = 1.
    assert q.start(x0) == 1
    # delta = -1 + max_a Q(x1, a) - Q(x0, 1) = -1; w[1] += 0.5 * -1 * x0.
    # Next: Q(x1) = (0, 0), tie, integers(2) = 0.
    assert q.step(-1.0, x1) == 0
    np.testing.assert_allclose(q.w, [[0, 0], [-0.5, 0]])
    # delta = -1 + max(Q(x2, 0) = 0, Q(x2, 1) = -0.5) - Q(x1, 0) = -1; w[0] += 0.5 * -1 * x1.
    # Next: Q(x2) = (0, -0.5): greedy 0, no tie.
    assert q.step(-1.0, x2) == 0
    np.testing.assert_allclose(q.w, [[0, -0.5], [-0.5, 0]])
    # Terminal: delta = 10 - Q(x2, 0) = 10; w[0] += 0.5 * 10 * x2.
    assert q.step(10.0, x1, terminated=True) is None
    assert q.delta == pytest.approx(10.0)
    np.testing.assert_allclose(q.w, [[5.0, -0.5], [-0.5, 0]])
    assert q.rng.uniforms == [] and q.rng.ints == []


def test_truncation_bootstraps():
    q = QLearning(2, 2)
    q.w[:] = [[1.0, 3.0], [2.0, -1.0]]
    q.rng = ScriptedRng([0.5])
    assert q.start(np.array([1.0, 0.0])) == 1          # Q(x0) = (1, 2)
    # delta = 0 + max(3, -1) - 2 = 1.
    assert q.step(0.0, np.array([0.0, 1.0]), truncated=True) is None
    assert q.delta == pytest.approx(1.0)
    np.testing.assert_allclose(q.w[1], [2.5, -1.0])


def test_discount_gamma():
    q = QLearning(2, 2, gamma=0.5)
    q.w[:] = [[1.0, 3.0], [2.0, -1.0]]
    q.rng = ScriptedRng([0.5])
    assert q.start(np.array([1.0, 0.0])) == 1
    # delta = 0 + 0.5 * max(3, -1) - 2 = -0.5; w[1] += 0.5 * -0.5 * (1, 0).
    assert q.step(0.0, np.array([0.0, 1.0]), truncated=True) is None
    assert q.delta == pytest.approx(-0.5)
    np.testing.assert_allclose(q.w[1], [1.75, -1.0])


def test_next_action_is_chosen_after_the_update():
    q = QLearning(2, 1)
    q.w[:] = [[0.1], [0.0]]
    q.rng = ScriptedRng([0.5, 0.5])
    x = np.array([1.0])
    assert q.start(x) == 0                   # Q(x) = (0.1, 0)
    # delta = -1 + max(0.1, 0) - 0.1 = -1; w[0] = 0.1 + 0.5 * -1 = -0.4: Q(x) = (-0.4, 0),
    # so the new weights pick action 1 (the old ones would pick 0).
    assert q.step(-1.0, x) == 1
    np.testing.assert_allclose(q.w, [[-0.4], [0.0]])


def test_paper_defaults():
    q = QLearning(4, 2)
    assert (q.alpha, q.epsilon, q.gamma) == (0.5, 0.1, 1.0)


def test_same_seed_same_run_and_state_dict():
    def run(seed):
        q = QLearning(8, 5, rng=seed)
        rng = np.random.default_rng(0)
        actions = [q.start(rng.random(5))]
        actions += [q.step(rng.normal(), rng.random(5)) for _ in range(50)]
        return actions, q.state_dict()['w']
    (a1, w1), (a2, w2) = run(1), run(1)
    assert a1 == a2
    np.testing.assert_array_equal(w1, w2)
    q = QLearning(8, 5)
    q.load_state_dict({'w': w1})
    np.testing.assert_array_equal(q.w, w1)
    with pytest.raises(ValueError, match="'w'"):
        q.load_state_dict({'w': np.zeros((5, 8))})


def test_bad_input():
    with pytest.raises(ValueError, match='n_actions'):
        QLearning(1, 3)
    with pytest.raises(ValueError, match='epsilon'):
        QLearning(4, 3, epsilon=1.5)
    q = QLearning(4, 3, rng=0)
    with pytest.raises(RuntimeError):
        q.step(0.0, np.ones(3))
    with pytest.raises(ValueError, match='x'):
        q.start(np.ones(2))
    q.start(np.ones(3))
    with pytest.raises(ValueError, match='x_next'):
        q.step(0.0, [np.nan, 0, 0])
    with pytest.raises(ValueError, match='reward'):
        q.step(None, np.ones(3))
    assert not q.w.any()
