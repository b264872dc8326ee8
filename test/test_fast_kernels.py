"""The numba puddle kernels reproduce the readable reference learners and env step for step."""
import math

import numpy as np
import pytest

from btac_ros.core.actor_critic import ActorCritic
from btac_ros.core.envs import puddle_world as pw
from btac_ros.core.fast import kernels, sweep
from btac_ros.core.q_learning import QLearning
from btac_ros.core.sarsa import Sarsa
from btac_ros.core.softmax_policy import SoftmaxPolicy
from btac_ros.core.tile_coding import TileCoder
from btac_ros.core.tree_policy import BinaryTreePolicy, ordered_tree, random_tree

TILES = TileCoder()
GRIDS = np.array(TILES.grids, dtype=np.int64)
OFFSETS = np.array(TILES.offsets, dtype=np.int64)
VALUES = np.array(TILES.values)
N = TILES.n_features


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
        action = agent.start(TILES.active(obs))
        cost = 0.0
        while action is not None:
            obs, r, terminated, truncated, _ = env.step(action)
            cost -= r
            action = agent.step(r, TILES.active(obs), terminated, truncated)
        costs.append(cost)
    return np.array(costs)


# Few trials and a short cap: the Python reference is slow, and truncation is
# exercised too (early episodes run into the cap).
N_TRIALS = 4
MAX_STEPS = 150
# Unused in replay mode; np.uint64 as in the sweep, so each kernel compiles only once.
SEED = np.uint64(0)


@pytest.mark.parametrize('m,layout', [(4, 'ordered'), (7, 'ordered'), (8, 'random'),
                                      (64, 'ordered')])
def test_tree_actor_critic_matches_reference(m, layout):
    u_agent, u_env, z_env = streams(m)
    structure = ordered_tree(m) if layout == 'ordered' else \
        random_tree(m, np.random.default_rng(1))
    agent = ActorCritic(BinaryTreePolicy(structure, N), N)
    ref_costs = run_reference(agent, m, N_TRIALS, MAX_STEPS, u_agent, u_env, z_env)
    w = np.zeros(N)
    theta = np.zeros((m - 1) * N)
    costs = np.zeros(N_TRIALS)
    kernels.run_actor_critic(True, m, structure.children.astype(np.int64), SEED, N_TRIALS, 1.0,
                             0.1, 0.01, 0.9, 0.9, MAX_STEPS, kernels.DEFAULT_PRUNE, GRIDS,
                             OFFSETS, VALUES, w, theta, costs, u_agent, u_env, z_env)
    np.testing.assert_allclose(costs, ref_costs, rtol=1e-9)
    np.testing.assert_allclose(w, agent.critic.w, rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(theta.reshape(m - 1, N), agent.policy.theta, rtol=1e-9,
                               atol=1e-11)
    assert np.abs(agent.policy.theta).max() > 1e-3  # the comparison saw real learning


@pytest.mark.parametrize('m', [4, 64])
def test_flat_actor_critic_matches_reference(m):
    u_agent, u_env, z_env = streams(100 + m)
    agent = ActorCritic(SoftmaxPolicy(m, N), N)
    ref_costs = run_reference(agent, m, N_TRIALS, MAX_STEPS, u_agent, u_env, z_env)
    w = np.zeros(N)
    theta = np.zeros(m * N)
    costs = np.zeros(N_TRIALS)
    kernels.run_actor_critic(False, m, np.zeros((1, 2), np.int64), SEED, N_TRIALS, 1.0, 0.1,
                             0.01, 0.9, 0.9, MAX_STEPS, kernels.DEFAULT_PRUNE, GRIDS, OFFSETS,
                             VALUES, w, theta, costs, u_agent, u_env, z_env)
    np.testing.assert_allclose(costs, ref_costs, rtol=1e-9)
    np.testing.assert_allclose(w, agent.critic.w, rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(theta.reshape(N, m).T, agent.policy.theta, rtol=1e-9, atol=1e-11)


@pytest.mark.parametrize('m', [4, 64])
def test_q_learning_matches_reference(m):
    u_agent, u_env, z_env = streams(200 + m)
    agent = QLearning(m, N)
    ref_costs = run_reference(agent, m, N_TRIALS, MAX_STEPS, u_agent, u_env, z_env)
    w = np.zeros(m * N)
    costs = np.zeros(N_TRIALS)
    kernels.run_q_learning(m, SEED, N_TRIALS, 1.0, 0.5, 0.1, MAX_STEPS, GRIDS, OFFSETS, VALUES,
                           w, costs, u_agent, u_env, z_env)
    np.testing.assert_allclose(costs, ref_costs, rtol=1e-9)
    np.testing.assert_allclose(w.reshape(N, m).T, agent.w, rtol=1e-9, atol=1e-11)


@pytest.mark.parametrize('m', [4, 64])
def test_sarsa_matches_reference(m):
    u_agent, u_env, z_env = streams(300 + m)
    agent = Sarsa(m, N)
    ref_costs = run_reference(agent, m, N_TRIALS, MAX_STEPS, u_agent, u_env, z_env)
    w = np.zeros(m * N)
    costs = np.zeros(N_TRIALS)
    kernels.run_sarsa(m, SEED, N_TRIALS, 1.0, 0.1, 0.1, 0.9, MAX_STEPS, kernels.DEFAULT_PRUNE,
                      GRIDS, OFFSETS, VALUES, w, costs, u_agent, u_env, z_env)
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


def test_tile_index_matches_tile_coder():
    rng = np.random.default_rng(6)
    idx = np.empty(7, np.int64)
    val = np.empty(7)
    points = np.vstack([rng.random((500, 2)), [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0],
                                              [0.5, 0.5], [1 / 7, 6 / 7]]])
    for x, y in points:
        kernels.tile_active(x, y, GRIDS, OFFSETS, VALUES, idx, val)
        ref_idx, ref_val = TILES.active(np.array([x, y]))
        np.testing.assert_array_equal(idx, ref_idx)
        np.testing.assert_array_equal(val, ref_val)


def test_deferred_trace_equals_dense_update():
    """E/S/H deferral with folds reproduces e <- c e + phi; w <- w + alpha delta e."""
    rng = np.random.default_rng(7)
    size, c, alpha = 50, 0.9, 0.1
    w_dense = np.zeros(size)
    e = np.zeros(size)
    w0 = np.zeros(size)
    E, H, live, live_idx, acc = kernels.new_trace(size)
    for t in range(400):
        if t == 250:  # episode boundary: traces reset
            e[:] = 0.0
            kernels.trace_fold(w0, E, H, live, live_idx, acc, False, 0.0)
        p = rng.choice(size, 3, replace=False)
        phi = rng.normal(size=3)
        delta = rng.normal()
        read = np.array([kernels.trace_read(w0, E, H, acc, q) for q in range(size)])
        np.testing.assert_allclose(read, w_dense, rtol=1e-10, atol=1e-12)
        e[p] += phi
        w_dense += alpha * delta * e
        e *= c
        for q, g in zip(p, phi):
            kernels.trace_add(E, H, live, live_idx, acc, q, g)
        kernels.trace_advance(acc, alpha * delta, 1.0 / c)
        if acc[1] > kernels.FOLD_SCALE:
            kernels.trace_fold(w0, E, H, live, live_idx, acc, True, 0.0)
            np.testing.assert_allclose(E, e, rtol=1e-10, atol=1e-14)
    kernels.trace_fold(w0, E, H, live, live_idx, acc, False, 0.0)
    np.testing.assert_allclose(w0, w_dense, rtol=1e-10, atol=1e-12)
    assert live[-1] == 0 and not E.any()


def test_packed_trace_equals_separate_arrays():
    """The tree actor's packed rows give the separate arrays' values, bit for bit."""
    rng = np.random.default_rng(8)
    size, inv_c = 40, 1.0 / 0.9
    w0 = rng.normal(size=size)
    E, H, live, live_idx, acc = kernels.new_trace(size)
    T, packed_idx, n_live = kernels.new_packed_trace(w0)
    packed_acc = acc.copy()
    for t in range(300):
        if t == 200:
            kernels.trace_fold(w0, E, H, live, live_idx, acc, False, 1e-6)
            kernels.packed_fold(T, packed_idx, n_live, packed_acc, False, 1e-6)
        for q, phi in zip(rng.choice(size, 4, replace=False), rng.normal(size=4)):
            kernels.trace_add(E, H, live, live_idx, acc, q, phi)
            kernels.packed_add(T, packed_idx, n_live, packed_acc, q, phi)
        alpha_delta = 0.1 * rng.normal()
        kernels.trace_advance(acc, alpha_delta, inv_c)
        kernels.trace_advance(packed_acc, alpha_delta, inv_c)
        if acc[1] > kernels.FOLD_SCALE:
            kernels.trace_fold(w0, E, H, live, live_idx, acc, True, 1e-6)
            kernels.packed_fold(T, packed_idx, n_live, packed_acc, True, 1e-6)
            assert n_live[0] == live[-1] > 0
        reads = [kernels.trace_read(w0, E, H, acc, q) for q in range(size)]
        assert reads == [kernels.packed_read(T, packed_acc, q) for q in range(size)]
    np.testing.assert_array_equal(T[:, 0], w0)
    np.testing.assert_array_equal(T[:, 1], E)
    np.testing.assert_array_equal(T[:, 3], live[:-1])


def test_prune_does_not_change_costs():
    a = sweep.run_one('btac', 16, 0, 30, 3)
    b = sweep.run_one('btac', 16, 0, 30, 3, sweep.Settings(prune=0.0))
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_allclose(a[2]['theta'], b[2]['theta'], rtol=1e-12, atol=1e-15)


def test_runs_are_seeded_and_distinct():
    a = sweep.run_one('sarsa', 8, 0, 5, 11)
    b = sweep.run_one('sarsa', 8, 0, 5, 11)
    c = sweep.run_one('sarsa', 8, 1, 5, 11)
    np.testing.assert_array_equal(a[0], b[0])
    assert not np.array_equal(a[0], c[0])


def test_generator_is_uniform_and_normal():
    rng = np.array([123], np.uint64)
    u = np.array([kernels.next_uniform(rng) for _ in range(20000)])
    assert 0.0 <= u.min() and u.max() < 1.0
    assert abs(u.mean() - 0.5) < 0.01 and abs(u.var() - 1 / 12) < 0.003
    z = np.array([kernels.next_normal_pair(rng) for _ in range(10000)]).ravel()
    assert abs(z.mean()) < 0.03 and abs(z.std() - 1.0) < 0.03
    assert abs(np.corrcoef(z[0::2], z[1::2])[0, 1]) < 0.03
    assert math.isfinite(z.max())
