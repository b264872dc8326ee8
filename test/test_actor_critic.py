"""Actor-critic (Fig. 3, sec. 3.3): hand-computed updates, traces, episode ends, learning."""
import math

import numpy as np
import pytest

from btac_ros.core.actor_critic import accumulate_actor_trace, ActorCritic
from btac_ros.core.nd_tree_policy import NdTreePolicy
from btac_ros.core.softmax_policy import FactoredSoftmaxPolicy, SoftmaxPolicy
from btac_ros.core.tile_coding import TileCoder
from btac_ros.core.tree_policy import BinaryTreePolicy
from btac_ros.puddle.env import PuddleWorldEnv
from helpers import ScriptedRng


def _btac(uniforms, m=4):
    ac = ActorCritic(BinaryTreePolicy.ordered(m, 2), 2)
    ac.rng = ScriptedRng(uniforms)
    return ac


def test_accumulate_actor_trace_touches_path_rows_and_active_features():
    e = np.zeros((3, 4))
    accumulate_actor_trace(e, np.array([0, 2]), np.array([0.5, -0.25]), np.array([1, 3]),
                           np.array([2.0, 4.0]))
    np.testing.assert_allclose(e, [[0, 1.0, 0, 2.0], [0, 0, 0, 0], [0, -0.5, 0, -1.0]])


def test_hand_computed_btac_updates():
    # m = 4 ordered (eq. 4): node 0 = f1, node 1 = f2 (branch 1), node 2 = f3 (branch 0).
    ac = _btac([0.2, 0.7, 0.9, 0.1])
    x0, x1, x2 = np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([1.0, 1.0])
    # theta = 0 -> every f = 0.5. Root: 0.2 < 0.5 -> y = 1; node 1: 0.7 >= 0.5 -> y = 0.
    assert ac.start(x0) == 1
    # Step 1: r = -1. V(x0) = V(x1) = 0 -> delta = -1.
    # Critic: e_v = x0 = (1, 0); w = 0.1 * -1 * e_v = (-0.1, 0); e_v -> (0.9, 0).
    # Actor: e_pi[0] = (1 - 0.5) x0 = (0.5, 0), e_pi[1] = (0 - 0.5) x0 = (-0.5, 0);
    # theta = 0.01 * -1 * e_pi; e_pi -> 0.9 e_pi.
    # Next action at x1: theta . x1 = 0 -> f = 0.5; root 0.9 -> y = 0; node 2: 0.1 -> y = 1.
    assert ac.step(-1.0, x1) == 2
    assert ac.delta == pytest.approx(-1.0)
    np.testing.assert_allclose(ac.critic.w, [-0.1, 0.0])
    np.testing.assert_allclose(ac.critic.e_v, [0.9, 0.0])
    np.testing.assert_allclose(ac.policy.theta, [[-0.005, 0], [0.005, 0], [0, 0]])
    np.testing.assert_allclose(ac.e_pi, [[0.45, 0], [-0.45, 0], [0, 0]])
    # Step 2: r = -2, terminal: delta = -2 + 0 - V(x1) = -2 - 0 = -2.
    # Critic: e_v = (0.9, 1); w = (-0.1 - 0.2 * 0.9, -0.2) = (-0.28, -0.2).
    # Actor: e_pi[0] += (0 - 0.5) x1 -> (0.45, -0.5); e_pi[2] += (1 - 0.5) x1 -> (0, 0.5);
    # theta += 0.01 * -2 * e_pi: theta[0] = (-0.005 - 0.009, 0.01), theta[1] = (0.014, 0),
    # theta[2] = (0, -0.01).
    assert ac.step(-2.0, x2, terminated=True) is None
    assert ac.delta == pytest.approx(-2.0)
    np.testing.assert_allclose(ac.critic.w, [-0.28, -0.2])
    np.testing.assert_allclose(ac.policy.theta, [[-0.014, 0.01], [0.014, 0], [0, -0.01]])
    assert ac.rng.uniforms == []


def test_truncation_bootstraps_and_termination_does_not():
    x0, x1, x2 = np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([1.0, 1.0])
    ac = _btac([0.2, 0.7, 0.9, 0.1])
    ac.start(x0)
    ac.step(-1.0, x1)
    # As above, w = (-0.1, 0) now; truncated: delta = -2 + V(x2) - V(x1) = -2 - 0.1 - 0.
    assert ac.step(-2.0, x2, truncated=True) is None
    assert ac.delta == pytest.approx(-2.1)
    with pytest.raises(RuntimeError, match='start'):
        ac.step(-1.0, x1)


def test_hand_computed_update_with_discount_and_distinct_lambdas():
    """gamma, lambda_v and lambda_pi all differ from 1 and from each other (sec. 5 uses 0.9)."""
    ac = ActorCritic(BinaryTreePolicy.ordered(2, 2), 2, gamma=0.9, alpha_v=0.2, alpha_pi=0.1,
                     lambda_v=0.5, lambda_pi=0.8)
    ac.rng = ScriptedRng([0.2, 0.7])
    ac.critic.w[:] = [1.0, 2.0]
    x0, x1, x2 = np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([1.0, 1.0])
    # m = 2: one node, branch 1 = action 0. f = 0.5; 0.2 < 0.5 -> y = 1, coef = 0.5.
    assert ac.start(x0) == 0
    # delta = -1 + 0.9 * V(x1) - V(x0) = -1 + 0.9 * 2 - 1 = -0.2.
    # Critic: e_v = x0; w = (1, 2) + 0.2 * -0.2 * (1, 0) = (0.96, 2); e_v *= 0.9 * 0.5.
    # Actor: e_pi = 0.5 * x0; theta = 0.1 * -0.2 * (0.5, 0) = (-0.01, 0); e_pi *= 0.9 * 0.8.
    # Next, at x1: theta . x1 = 0 -> f = 0.5; 0.7 >= 0.5 -> y = 0 (action 1), coef = -0.5.
    assert ac.step(-1.0, x1) == 1
    assert ac.delta == pytest.approx(-0.2)
    np.testing.assert_allclose(ac.critic.w, [0.96, 2.0])
    np.testing.assert_allclose(ac.critic.e_v, [0.45, 0.0])
    np.testing.assert_allclose(ac.policy.theta, [[-0.01, 0.0]])
    np.testing.assert_allclose(ac.e_pi, [[0.36, 0.0]])
    # Truncated: delta = 0.5 + 0.9 * V(x2) - V(x1) = 0.5 + 0.9 * 2.96 - 2 = 1.164.
    # Critic: e_v = (0.45, 1); w += 0.2 * 1.164 * e_v = (0.10476, 0.2328) -> (1.06476, 2.2328).
    # Actor: e_pi = (0.36, 0) - 0.5 * x1 = (0.36, -0.5);
    # theta += 0.1 * 1.164 * e_pi = (0.041904, -0.0582) -> (0.031904, -0.0582).
    # Then e_v *= 0.45 -> (0.2025, 0.45) and e_pi *= 0.72 -> (0.2592, -0.36).
    assert ac.step(0.5, x2, truncated=True) is None
    assert ac.delta == pytest.approx(1.164)
    np.testing.assert_allclose(ac.critic.w, [1.06476, 2.2328])
    np.testing.assert_allclose(ac.policy.theta, [[0.031904, -0.0582]])
    np.testing.assert_allclose(ac.critic.e_v, [0.2025, 0.45])
    np.testing.assert_allclose(ac.e_pi, [[0.2592, -0.36]])
    assert ac.rng.uniforms == []


def test_next_action_is_drawn_from_the_updated_policy():
    """Sec. 3.3 step (8) -> (3): a_{t+1} and its eligibility use theta after step (6)."""
    ac = _btac([0.2, 0.51], m=2)
    x = np.array([1.0, 0.0])
    assert ac.start(x) == 0                  # f = 0.5, 0.2 < 0.5 -> y = 1 (action 0)
    # delta = 10 + V(x) - V(x) = 10: w = 0.1 * 10 * x = (1, 0);
    # theta = 0.01 * 10 * (1 - 0.5) x = (0.05, 0); e_pi -> 0.9 * 0.5 x = (0.45, 0).
    # Now f = sigmoid(0.05) = 0.5125 > 0.51 -> action 0 (the old f = 0.5 would give 1).
    assert ac.step(10.0, x) == 0
    np.testing.assert_allclose(ac.policy.theta, [[0.05, 0.0]])
    f = 1.0 / (1.0 + math.exp(-0.05))
    # Terminal: delta = 0 - V(x) = -1; e_pi = (0.45 + (1 - f), 0);
    # theta = 0.05 + 0.01 * -1 * (0.45 + 1 - f).
    assert ac.step(0.0, x, terminated=True) is None
    assert ac.delta == pytest.approx(-1.0)
    np.testing.assert_allclose(ac.policy.theta, [[0.05 - 0.01 * (1.45 - f), 0.0]], rtol=1e-12)


def test_paper_defaults():
    ac = ActorCritic(BinaryTreePolicy.ordered(4, 2), 2)
    assert (ac.gamma, ac.critic.alpha_v, ac.alpha_pi, ac.critic.lambda_v, ac.lambda_pi) == \
        (1.0, 0.1, 0.01, 0.9, 0.9)


def test_hand_computed_flat_actor_critic_update():
    ac = ActorCritic(SoftmaxPolicy(3, 2), 2)
    # theta = 0: Pr = 1/3 each; u = 0.5 falls in the second third -> action 1.
    ac.rng = ScriptedRng([0.5])
    assert ac.start((np.array([0]), np.array([1.0]))) == 1
    # delta = 3 - V(x0) = 3; w = 0.1 * 3 * x0 = (0.3, 0);
    # e_pi = (1[j = 1] - 1/3) x0 -> theta = 0.01 * 3 * e_pi.
    assert ac.step(3.0, np.array([0.0, 1.0]), terminated=True) is None
    np.testing.assert_allclose(ac.critic.w, [0.3, 0.0])
    np.testing.assert_allclose(ac.policy.theta, [[-0.01, 0], [0.02, 0], [-0.01, 0]])


def test_traces_reset_at_episode_start():
    ac = ActorCritic(BinaryTreePolicy.ordered(8, 3), 3, rng=0)
    x = np.array([0.2, 0.3, 0.5])
    ac.start(x)
    ac.step(-1.0, x)
    assert ac.critic.e_v.any() and ac.e_pi.any()
    ac.start(x)
    assert not ac.critic.e_v.any() and not ac.e_pi.any()
    # The first update of the new episode uses only x: e_v = x before the decay.
    w = ac.critic.w.copy()
    ac.step(0.0, x, terminated=True)
    np.testing.assert_allclose(ac.critic.w - w, 0.1 * ac.delta * x)


def test_not_learning_only_acts():
    ac = ActorCritic(BinaryTreePolicy.grid((8, 8), 3), 3, rng=1)
    ac.learning = False
    x = np.array([0.2, 0.3, 0.5])
    a = ac.start(x)
    for _ in range(10):
        a = ac.step(-5.0, x)
        assert 0 <= a < 64
    assert not ac.critic.w.any() and not ac.policy.theta.any()


def test_same_seed_same_actions_and_parameters():
    def run(seed):
        tc = TileCoder()
        ac = ActorCritic(BinaryTreePolicy.ordered(16, 140), 140, rng=seed)
        rng = np.random.default_rng(0)
        actions = [ac.start(tc.active(rng.random(2)))]
        for _ in range(100):
            actions.append(ac.step(rng.normal(), tc.active(rng.random(2))))
        return actions, ac.state_dict()
    a1, s1 = run(3)
    a2, s2 = run(3)
    a3, _ = run(4)
    assert a1 == a2 and a1 != a3
    np.testing.assert_array_equal(s1['theta'], s2['theta'])


def test_state_dict_round_trip_and_bad_shapes():
    ac = ActorCritic(SoftmaxPolicy(4, 3), 3, rng=0)
    ac.start(np.ones(3))
    ac.step(1.0, np.ones(3))
    state = ac.state_dict()
    other = ActorCritic(SoftmaxPolicy(4, 3), 3)
    other.load_state_dict(state)
    np.testing.assert_array_equal(other.policy.theta, ac.policy.theta)
    np.testing.assert_array_equal(other.critic.w, ac.critic.w)
    state['w'][0] = 99.0                      # a copy: the learner is unchanged
    assert ac.critic.w[0] != 99.0
    with pytest.raises(ValueError, match="'theta'"):
        other.load_state_dict({'w': np.zeros(3), 'theta': np.zeros((3, 3))})
    with pytest.raises(ValueError, match="'w'"):
        other.load_state_dict({'theta': np.zeros((4, 3))})
    with pytest.raises(ValueError, match="'w'"):
        other.load_state_dict({'w': [np.nan, 0, 0], 'theta': np.zeros((4, 3))})
    np.testing.assert_array_equal(other.policy.theta, ac.policy.theta)


def test_bad_input():
    with pytest.raises(ValueError, match='n_features'):
        ActorCritic(BinaryTreePolicy.ordered(4, 3), 5)
    with pytest.raises(ValueError, match='alpha_pi'):
        ActorCritic(BinaryTreePolicy.ordered(4, 3), 3, alpha_pi=-1.0)
    ac = ActorCritic(BinaryTreePolicy.ordered(4, 3), 3, rng=0)
    with pytest.raises(RuntimeError, match='start'):
        ac.step(0.0, np.ones(3))
    with pytest.raises(ValueError, match='x'):
        ac.start(np.ones(4))
    ac.start(np.ones(3))
    with pytest.raises(ValueError, match='x_next'):
        ac.step(0.0, [1.0, np.nan, 0.0])
    with pytest.raises(ValueError, match='reward'):
        ac.step(np.nan, np.ones(3))
    # Rejected input changed nothing: the episode goes on, and learns from the next step.
    assert not ac.policy.theta.any() and not ac.critic.w.any()
    assert ac.step(1.0, np.ones(3)) in range(4)
    np.testing.assert_allclose(ac.critic.w, ac.critic.alpha_v * 1.0 * np.ones(3))


def test_btac_improves_on_puddle_world():
    """50 episodes of BTAC at m = 8: late episodes cost far less than the first ones."""
    m = 8
    tc = TileCoder()
    env = PuddleWorldEnv(m)
    seeds = np.random.SeedSequence(2024).spawn(2)
    ac = ActorCritic(BinaryTreePolicy.ordered(m, tc.n_features), tc.n_features, rng=seeds[0])
    obs, _ = env.reset(seed=int(seeds[1].generate_state(1)[0]))
    costs = []
    for episode in range(50):
        if episode:
            obs, _ = env.reset()
        a = ac.start(tc.active(obs))
        cost = 0.0
        while a is not None:
            obs, r, terminated, truncated, _ = env.step(a)
            cost -= r
            a = ac.step(r, tc.active(obs), terminated, truncated)
        costs.append(cost)
    early, late = np.mean(costs[:5]), np.mean(costs[40:])
    assert late < 0.4 * early, (early, late)


def test_reused_feature_buffers_do_not_leak_into_the_update():
    def run(reuse):
        ac = ActorCritic(BinaryTreePolicy.ordered(4, 3), 3, rng=0)
        buf_idx, buf_val = np.array([0, 2]), np.array([0.5, 0.5])
        ac.start((buf_idx, buf_val))
        if reuse:                     # overwrite the caller's arrays in place
            buf_idx[:] = [1, 2]
            buf_val[:] = [9.0, 9.0]
            ac.step(-1.0, (buf_idx, buf_val))
        else:
            ac.step(-1.0, (np.array([1, 2]), np.array([9.0, 9.0])))
        return ac.state_dict()
    a, b = run(True), run(False)
    np.testing.assert_array_equal(a['w'], b['w'])
    np.testing.assert_array_equal(a['theta'], b['theta'])


def _trusted_vs_checked(make_policy, coder, steps=200):
    """Run the same learner with step() and with step_trusted(); return both states."""
    out = []
    for trusted in (False, True):
        ac = ActorCritic(make_policy(), coder.n_features, gamma=0.9, alpha_pi=0.1, rng=7)
        rng = np.random.default_rng(1)
        x = coder.active(rng.random(coder.n_dims))
        actions = [ac.start_trusted(*x) if trusted else ac.start(x)]
        for t in range(steps):
            x = coder.active(rng.random(coder.n_dims))
            r = float(rng.normal())
            end = t % 70 == 69
            actions.append(ac.step_trusted(r, *x, terminated=end) if trusted
                           else ac.step(r, x, terminated=end))
            if end:
                actions.append(ac.start_trusted(*x) if trusted else ac.start(x))
        out.append((actions, ac.state_dict()))
    return out


@pytest.mark.parametrize('name', ['btac-2', 'flat-2', 'flat-factored-3', 'sparse-3'])
def test_trusted_steps_equal_checked_steps(name):
    n_dims = int(name[-1])
    coder = TileCoder(grids=(1, 2, 3, 4), low=(0.0,) * n_dims, high=(1.0,) * n_dims)
    nf = coder.n_features
    make = {'btac-2': lambda: BinaryTreePolicy.grid((8, 8), nf),
            'flat-2': lambda: SoftmaxPolicy(64, nf),
            'flat-factored-3': lambda: FactoredSoftmaxPolicy((8, 8, 8), nf),
            'sparse-3': lambda: NdTreePolicy((8, 8, 8), nf)}[name]
    (a1, s1), (a2, s2) = _trusted_vs_checked(make, coder)
    assert a1 == a2 and len(set(a1)) > 10
    assert s1.keys() == s2.keys()
    for k in s1:
        np.testing.assert_array_equal(s1[k], s2[k])


def test_sparse_state_dict_round_trip_and_bad_input():
    ac = ActorCritic(NdTreePolicy((8,) * 8, 3), 3, rng=0)
    x = (np.array([0, 2]), np.array([0.5, 0.5]))
    ac.start(x)
    for _ in range(20):
        ac.step(1.0, x)
    state = ac.state_dict()
    assert set(state) == {'w', 'theta_nodes', 'theta_features', 'theta'}
    assert state['theta'].size == ac.policy.store.n_entries > 0
    other = ActorCritic(NdTreePolicy((8,) * 8, 3), 3, rng=1)
    other.load_state_dict(state)
    np.testing.assert_array_equal(other.state_dict()['theta'], state['theta'])
    np.testing.assert_array_equal(other.critic.w, ac.critic.w)
    a = ac.policy.sample(x, np.random.default_rng(4))
    b = other.policy.sample(x, np.random.default_rng(4))
    assert a[0] == b[0]
    with pytest.raises(ValueError, match="'theta_features'"):
        other.load_state_dict({k: v for k, v in state.items() if k != 'theta_features'})
    with pytest.raises(ValueError, match='theta'):
        other.load_state_dict({**state, 'theta_features': state['theta_features'] + 3})


@pytest.mark.parametrize('make_policy', [
    lambda: BinaryTreePolicy.ordered(8, 4),
    lambda: SoftmaxPolicy(8, 4),
    lambda: FactoredSoftmaxPolicy((2, 4), 4),
    lambda: NdTreePolicy((2, 4), 4, layout='factored'),
])
def test_take_learns_along_the_taken_actions_path(make_policy):
    x = np.array([1.0, 0.0, 0.0, 0.0])
    agent = ActorCritic(make_policy(), 4, gamma=0.0, alpha_pi=0.5, rng=0)
    sampled = agent.start(x)
    person = (sampled + 3) % 8
    agent.take(person)
    before = agent.policy.log_prob(x, person)
    agent.step(10.0, x)                       # delta = 10 - V(s) > 0 along the taken path
    assert agent.policy.log_prob(x, person) > before
    rows, coef = agent.policy.eligibility(x, person)
    assert len(rows) and np.all(np.isfinite(coef))
    with pytest.raises(RuntimeError, match='before start'):
        ActorCritic(make_policy(), 4).take(0)
