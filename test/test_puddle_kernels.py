"""The numba puddle kernels reproduce the readable reference learners and env step for step."""
import math

import numpy as np
import pytest

from btac_ros.core import tree_policy
from btac_ros.core.actor_critic import ActorCritic
from btac_ros.core.q_learning import QLearning
from btac_ros.core.sarsa import Sarsa
from btac_ros.core.settings import PAPER_PUDDLE as P
from btac_ros.core.softmax_policy import SoftmaxPolicy
from btac_ros.core.tile_coding import TileCoder
from btac_ros.core.tree_policy import BinaryTreePolicy, ordered_tree, random_tree
from btac_ros.puddle import env as pw
from btac_ros.puddle import kernels
from btac_ros.puddle.sweep import actor_critic_rates
from btac_ros.puddle.traces import DEFAULT_PRUNE

CODER = TileCoder()
TILES = kernels.tiles_of(CODER)
N = CODER.n_features
RATES = actor_critic_rates(P)


class StreamRng:
    """Stand-in for a numpy Generator that replays given uniforms / standard normals.

    Implements the calls the reference env and learners make, each consuming
    the streams exactly as the kernels' replay mode does.
    """

    def __init__(self, u=None, z=None):
        self.u = u
        self.z = z
        self.iu = 0
        self.iz = 0

    def _next_u(self):
        v = self.u[self.iu]
        self.iu += 1
        return float(v)

    def random(self, size=None):
        if size is None:
            return self._next_u()
        return np.array([self._next_u() for _ in range(int(np.prod(size)))]).reshape(size)

    def uniform(self, low=0.0, high=1.0, size=None):
        return low + (high - low) * self.random(size)

    def integers(self, low, high=None):
        n = low if high is None else high - low
        base = 0 if high is None else low
        return base + int(self._next_u() * n)

    def normal(self, loc=0.0, scale=1.0, size=None):
        count = 1 if size is None else int(np.prod(size))
        z = np.asarray(self.z[self.iz:self.iz + count], dtype=np.float64)
        self.iz += count
        out = loc + scale * z
        return float(out[0]) if size is None else out.reshape(size)


def streams(seed, n=200_000):
    rng = np.random.default_rng(seed)
    return rng.random(n), rng.random(n), rng.standard_normal(n)


def run_reference(agent, m, n_trials, max_steps, u_agent, u_env, z_env):
    """Run the reference agent on PuddleWorldEnv with replayed random numbers."""
    env = pw.PuddleWorldEnv(n_actions=m, max_episode_steps=max_steps)
    env.reset(seed=0)
    env.np_random = StreamRng(u=u_env, z=z_env)
    agent.rng = StreamRng(u=u_agent)
    costs = []
    for _ in range(n_trials):
        obs, _ = env.reset()
        action = agent.start(CODER.active(obs))
        cost = 0.0
        while action is not None:
            obs, r, terminated, truncated, _ = env.step(action)
            cost -= r
            action = agent.step(r, CODER.active(obs), terminated, truncated)
        costs.append(cost)
    return np.array(costs)


# Few trials and a short cap: the Python reference is slow, and truncation is
# exercised too (early episodes run into the cap).
N_TRIALS = 4
MAX_STEPS = 150


def replay(u_agent, u_env, z_env):
    """Draws that replay the streams (the seed, np.uint64 as in the sweep, is unused)."""
    return kernels.new_draws(np.uint64(0), u_agent, u_env, z_env)


@pytest.mark.parametrize('m,layout', [(4, 'ordered'), (7, 'ordered'), (8, 'random'),
                                      (64, 'ordered')])
def test_tree_actor_critic_matches_reference(m, layout):
    u_agent, u_env, z_env = streams(m)
    structure = ordered_tree(m) if layout == 'ordered' else \
        random_tree(m, np.random.default_rng(1))
    agent = ActorCritic(BinaryTreePolicy(structure, N), N, gamma=P.gamma, alpha_v=P.alpha_v,
                        alpha_pi=P.alpha_pi, lambda_v=P.lambda_v, lambda_pi=P.lambda_pi)
    ref_costs = run_reference(agent, m, N_TRIALS, MAX_STEPS, u_agent, u_env, z_env)
    w = np.zeros(N)
    theta = np.zeros((m - 1) * N)
    costs = np.zeros(N_TRIALS)
    kernels.run_btac(structure.children.astype(np.int64), RATES, MAX_STEPS, DEFAULT_PRUNE,
                     TILES, replay(u_agent, u_env, z_env), w, theta, costs)
    np.testing.assert_allclose(costs, ref_costs, rtol=1e-9)
    np.testing.assert_allclose(w, agent.critic.w, rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(theta.reshape(m - 1, N), agent.policy.theta, rtol=1e-9,
                               atol=1e-11)
    assert np.abs(agent.policy.theta).max() > 1e-3  # the comparison saw real learning


@pytest.mark.parametrize('m', [4, 64])
def test_flat_actor_critic_matches_reference(m):
    u_agent, u_env, z_env = streams(100 + m)
    agent = ActorCritic(SoftmaxPolicy(m, N), N, gamma=P.gamma, alpha_v=P.alpha_v,
                        alpha_pi=P.alpha_pi, lambda_v=P.lambda_v, lambda_pi=P.lambda_pi)
    ref_costs = run_reference(agent, m, N_TRIALS, MAX_STEPS, u_agent, u_env, z_env)
    w = np.zeros(N)
    theta = np.zeros(m * N)
    costs = np.zeros(N_TRIALS)
    kernels.run_flat_ac(m, RATES, MAX_STEPS, DEFAULT_PRUNE, TILES,
                        replay(u_agent, u_env, z_env), w, theta, costs)
    np.testing.assert_allclose(costs, ref_costs, rtol=1e-9)
    np.testing.assert_allclose(w, agent.critic.w, rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(theta.reshape(N, m).T, agent.policy.theta, rtol=1e-9, atol=1e-11)


@pytest.mark.parametrize('m', [4, 64])
def test_q_learning_matches_reference(m):
    u_agent, u_env, z_env = streams(200 + m)
    agent = QLearning(m, N, alpha=P.q_alpha, epsilon=P.q_epsilon, gamma=P.gamma)
    ref_costs = run_reference(agent, m, N_TRIALS, MAX_STEPS, u_agent, u_env, z_env)
    w = np.zeros(m * N)
    costs = np.zeros(N_TRIALS)
    kernels.run_q_learning(m, P.gamma, P.q_alpha, P.q_epsilon, MAX_STEPS, TILES,
                           replay(u_agent, u_env, z_env), w, costs)
    np.testing.assert_allclose(costs, ref_costs, rtol=1e-9)
    np.testing.assert_allclose(w.reshape(N, m).T, agent.w, rtol=1e-9, atol=1e-11)


@pytest.mark.parametrize('m', [4, 64])
def test_sarsa_matches_reference(m):
    u_agent, u_env, z_env = streams(300 + m)
    agent = Sarsa(m, N, alpha=P.sarsa_alpha, epsilon=P.sarsa_epsilon, lambda_=P.sarsa_lambda,
                  gamma=P.gamma)
    ref_costs = run_reference(agent, m, N_TRIALS, MAX_STEPS, u_agent, u_env, z_env)
    w = np.zeros(m * N)
    costs = np.zeros(N_TRIALS)
    kernels.run_sarsa(m, P.gamma, P.sarsa_alpha, P.sarsa_epsilon, P.sarsa_lambda, MAX_STEPS,
                      DEFAULT_PRUNE, TILES, replay(u_agent, u_env, z_env), w, costs)
    np.testing.assert_allclose(costs, ref_costs, rtol=1e-9)
    np.testing.assert_allclose(w.reshape(N, m).T, agent.w, rtol=1e-9, atol=1e-11)


def test_env_step_matches_puddle_world():
    rng = np.random.default_rng(5)
    for _ in range(2000):
        x, y = rng.random(2)
        m = int(rng.integers(2, 70))
        k = int(rng.integers(m))
        nx_, ny_ = rng.normal(0.0, 0.03, 2)
        dx, dy = pw.action_direction(k, m)
        kx, ky, r, term = kernels.env_step(x, y, dx, dy, nx_, ny_)
        ex, ey = pw.move(x, y, dx, dy, nx_, ny_)
        assert (kx, ky) == (ex, ey)
        assert r == pytest.approx(pw.reward_at(ex, ey), rel=1e-12, abs=1e-12)
        assert term == pw.is_goal(ex, ey)
        assert kernels.puddle_depth(x, y) == pytest.approx(pw.puddle_depth(x, y), abs=1e-15)
    dxs, dys = kernels.directions(8)
    for k in range(8):
        assert (dxs[k], dys[k]) == pw.action_direction(k, 8)


def test_kernels_compile_the_envs_and_the_trees_own_functions():
    for name in ('move', 'is_goal', 'action_direction', 'segment_distance'):
        assert getattr(kernels, name).py_func is getattr(pw, name), name
    assert kernels.sigmoid.py_func is tree_policy.sigmoid
    for z in (-800.0, -3.5, 0.0, 1e-3, 40.0, 800.0):
        assert kernels.sigmoid(z) == tree_policy.sigmoid(z)


def test_tile_index_matches_tile_coder():
    rng = np.random.default_rng(6)
    idx = np.empty(7, np.int64)
    val = np.empty(7)
    points = np.vstack([rng.random((500, 2)), [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0],
                                              [0.5, 0.5], [1 / 7, 6 / 7]]])
    for x, y in points:
        kernels.tile_active(x, y, *TILES, idx, val)
        ref_idx, ref_val = CODER.active(np.array([x, y]))
        np.testing.assert_array_equal(idx, ref_idx)
        np.testing.assert_array_equal(val, ref_val)


def test_generator_is_uniform_and_normal():
    rng = np.array([123], np.uint64)
    u = np.array([kernels.next_uniform(rng) for _ in range(20000)])
    assert 0.0 <= u.min() and u.max() < 1.0
    assert abs(u.mean() - 0.5) < 0.01 and abs(u.var() - 1 / 12) < 0.003
    z = np.array([kernels.next_normal_pair(rng) for _ in range(10000)]).ravel()
    assert abs(z.mean()) < 0.03 and abs(z.std() - 1.0) < 0.03
    assert abs(np.corrcoef(z[0::2], z[1::2])[0, 1]) < 0.03
    assert math.isfinite(z.max())
