"""Node stores (sec. 3.3 steps (6), (7)): dense equality, pruning, state, memory."""
import tracemalloc

import numpy as np
import pytest

from btac_ros.core.actor_critic import accumulate_actor_trace
from btac_ros.core.agents import estimate_actor_mb, make_agent
from btac_ros.core.critic import apply_update, decay_trace
from btac_ros.core.actor_critic import ActorCritic
from btac_ros.core.nd_tree_policy import DENSE_STORE_MAX_ENTRIES, NdTreePolicy
from btac_ros.core.node_store import DenseNodeStore, SparseNodeStore
from btac_ros.core.state_coding import make_coder, state_point


def _random_steps(seed, n_nodes, n_features, steps, episode=0):
    """Yield (rows, coef, idx, val, alpha * delta, reset) of random path updates."""
    rng = np.random.default_rng(seed)
    for t in range(steps):
        rows = rng.choice(n_nodes, size=rng.integers(1, 5), replace=False)
        idx = np.sort(rng.choice(n_features, size=3, replace=False))
        yield (rows, rng.normal(size=rows.size), idx, rng.random(3), float(rng.normal()),
               bool(episode) and t % episode == episode - 1)


def _dense_of(store, n_nodes):
    theta, e_pi = np.zeros((n_nodes, store.n_features)), np.zeros((n_nodes, store.n_features))
    for j, i, value in zip(*(a.tolist() for a in store.entries())):
        theta[j, i] = value
        e_pi[j, i] = store.trace(j, i)
    return theta, e_pi


@pytest.mark.parametrize('episode', [0, 97])
def test_exact_store_equals_dense_arrays_bit_for_bit(episode):
    """prune_tol = 0: the store's theta and e_pi are the dense rules' to the last bit."""
    n_nodes, nf, c = 10000, 6, 0.3       # small gamma * lambda: traces reach 0 (underflow)
    store = SparseNodeStore(nf, prune_tol=0.0)
    theta, e_pi = np.zeros((n_nodes, nf)), np.zeros((n_nodes, nf))
    for rows, coef, idx, val, ad, reset in _random_steps(0, n_nodes, nf, 1500, episode):
        accumulate_actor_trace(e_pi, rows, coef, idx, val)
        apply_update(theta, ad, 1.0, e_pi)
        decay_trace(e_pi, c, 1.0)
        store.accumulate(rows, coef, idx, val)
        store.update(ad, 1.0, c, 1.0)
        if reset:
            e_pi.fill(0.0)
            store.reset_trace()
    got_theta, got_e = _dense_of(store, n_nodes)
    np.testing.assert_array_equal(got_theta, theta)
    np.testing.assert_array_equal(got_e, e_pi)
    assert store.n_entries == np.count_nonzero(theta)
    # Underflowed traces left the window: the updates touch far fewer slots than exist.
    assert store.n_live < store.n_entries / 2


def test_pruned_store_stays_close_and_bounded():
    """Default pruning (departure): theta within 1e-9 of the dense rules, few live traces."""
    n_nodes, nf, c = 400, 6, 0.81
    store = SparseNodeStore(nf)
    theta, e_pi = np.zeros((n_nodes, nf)), np.zeros((n_nodes, nf))
    for rows, coef, idx, val, ad, _ in _random_steps(1, n_nodes, nf, 3000):
        accumulate_actor_trace(e_pi, rows, coef, idx, val)
        apply_update(theta, ad, 1.0, e_pi)
        decay_trace(e_pi, c, 1.0)
        store.accumulate(rows, coef, idx, val)
        store.update(ad, 1.0, c, 1.0)
    got_theta, got_e = _dense_of(store, n_nodes)
    np.testing.assert_allclose(got_theta, theta, rtol=0, atol=1e-9)
    assert np.abs(theta).max() > 0.1
    # Live: about 131 steps (ln 1e-12 / ln 0.81) of at most 4 x 3 entries, twice (window).
    assert store.n_live < 2 * (131 + 16) * 12
    assert np.count_nonzero(e_pi) > np.count_nonzero(got_e)


def test_entries_round_trip_and_bad_loads():
    store = SparseNodeStore(5)
    store.accumulate(np.array([7, 2]), np.array([0.5, -0.5]), np.array([1, 4]),
                     np.array([1.0, 2.0]))
    store.update(0.1, 2.0, 0.0, 1.0)
    nodes, features, theta = store.entries()
    assert list(zip(nodes.tolist(), features.tolist())) == [(2, 1), (2, 4), (7, 1), (7, 4)]
    np.testing.assert_allclose(theta, [-0.1, -0.2, 0.1, 0.2])
    other = SparseNodeStore(5)
    other.load(nodes, features, theta)
    assert other.preference(7, [1, 4], np.array([1.0, 1.0])) == pytest.approx(0.3)
    assert other.preference(3, [1], np.array([1.0])) == 0.0          # absent: theta 0
    assert other.trace(7, 1) == 0.0
    for bad in [([1], [5], [0.0]), ([1, 1], [0, 0], [0.0, 1.0]), ([1.5], [0], [0.0]),
                ([1], [0], [np.nan]), ([1, 2], [0], [0.0]), ([-1], [0], [0.0])]:
        with pytest.raises(ValueError, match='theta'):
            other.load(*(np.array(b) for b in bad))


def test_nbytes_is_an_honest_count():
    """The store's own byte count agrees with tracemalloc on the same run."""
    tracemalloc.start()
    try:
        store = SparseNodeStore(50)
        for rows, coef, idx, val, ad, _ in _random_steps(2, 10 ** 6, 50, 2000):
            store.accumulate(rows, coef, idx, val)
            store.update(ad, 1.0, 0.81, 1.0)
        traced = tracemalloc.get_traced_memory()[0]
    finally:
        tracemalloc.stop()
    assert store.n_entries > 10000
    assert 0.8 * traced < store.nbytes() < 1.2 * traced


@pytest.mark.parametrize('coding', ['hashed', 'pairs'])
def test_memory_of_a_5000_step_run_at_8_joints(coding):
    """N = 8, P = 8 (16.7 million actions): weights and traces of 5000 steps below 200 MB.

    'pairs' (Robot C's default coder) has 56 active features: ~4 million entries.
    """
    shape = (8,) * 8
    coder = make_coder(coding, shape)
    agent = make_agent('btac', 'alternating', shape, coder.n_features, rng=0)
    store = agent.policy.store
    rng = np.random.default_rng(0)
    a = agent.start_trusted(*coder.active(state_point(np.unravel_index(0, shape), 8)))
    steps = 5000
    for _ in range(steps):
        # The state is the commanded target (sec. 5), the reward random.
        x = coder.active(state_point(np.unravel_index(a, shape), 8))
        a = agent.step_trusted(float(rng.normal()), *x)
    mb = store.nbytes() / 1e6
    assert store.n_entries > 100 * steps          # the run did touch many new entries
    assert mb < 200.0, mb
    assert mb < estimate_actor_mb('btac', 'alternating', shape, coder.n_features,
                                  n_active=coder.n_active, steps=steps)


@pytest.mark.parametrize('shape', [(8,) * 8, (3, 8, 5)])
def test_dense_store_equals_the_exact_sparse_store_bit_for_bit(shape):
    """Factored trees, 'pairs' coder: same actions, theta, e_pi and state as prune_tol = 0."""
    coder = make_coder('pairs', shape)
    nf = coder.n_features
    policies = [NdTreePolicy(shape, nf, 'factored', prune_tol=0.0, store=s)
                for s in ('dense', 'sparse')]
    assert isinstance(policies[0].store, DenseNodeStore)
    agents = [ActorCritic(p, nf, gamma=0.9, alpha_pi=0.1, lambda_pi=0.9, rng=5)
              for p in policies]
    rng = np.random.default_rng(1)
    cells = [rng.integers(0, shape) for _ in range(400)]
    x = coder.active(state_point(cells[0], shape))
    actions = [[ac.start_trusted(*x)] for ac in agents]
    for t, cell in enumerate(cells[1:]):
        # The state is the last action's target half of the time (sec. 5), else random.
        if t % 2:
            cell = np.unravel_index(actions[0][-1], shape)
        x = coder.active(state_point(cell, shape))
        r = float(rng.normal())
        done = t % 170 == 169
        for ac, acts in zip(agents, actions):
            acts.append(ac.step_trusted(r, *x, terminated=done))
            if done:
                acts.append(ac.start_trusted(*x))
    assert actions[0] == actions[1] and len(set(actions[0])) > 50
    dense, sparse = (p.store for p in policies)
    assert dense.n_entries == sparse.n_entries > 1000
    states = [ac.state_dict() for ac in agents]
    assert states[0].keys() == states[1].keys()
    for key in states[0]:
        np.testing.assert_array_equal(states[0][key], states[1][key])
    nodes, features, _ = dense.entries()
    np.testing.assert_array_equal([dense.trace(j, i) for j, i in zip(nodes, features)],
                                  [sparse.trace(j, i) for j, i in zip(nodes, features)])
    assert np.count_nonzero(dense.e_pi) > 100
    # Checkpoints cross over: a sparse state loads into the dense store and back.
    agents[0].load_state_dict(states[1])
    agents[1].load_state_dict(agents[0].state_dict())
    for key in states[0]:
        np.testing.assert_array_equal(agents[1].state_dict()[key], states[1][key])


def test_dense_store_rules_match_the_dense_arrays():
    """The dense store's steps are accumulate_actor_trace, apply_update and decay_trace."""
    n_nodes, nf = 40, 6
    store = DenseNodeStore(nf, n_nodes, first=3)
    theta, e_pi = np.zeros((n_nodes, nf)), np.zeros((n_nodes, nf))
    for rows, coef, idx, val, ad, reset in _random_steps(4, n_nodes, nf, 500, episode=61):
        accumulate_actor_trace(e_pi, rows, coef, idx, val)
        apply_update(theta, ad, 1.0, e_pi)
        decay_trace(e_pi, 0.81, 1.0)
        store.accumulate(rows + 3, coef, idx, val)
        store.update(ad, 1.0, 0.81, 1.0)
        if reset:
            e_pi.fill(0.0)
            store.reset_trace()
    np.testing.assert_array_equal(store.theta, theta)
    np.testing.assert_array_equal(store.e_pi, e_pi)
    assert 0 < store.n_live <= n_nodes * nf
    store.reset_trace()
    assert store.n_live == 0 and not store.e_pi.any()


def test_dense_store_entries_round_trip_and_bad_loads():
    store = DenseNodeStore(5, 10, first=2)
    store.accumulate(np.array([7, 2]), np.array([0.5, -0.5]), np.array([1, 4]),
                     np.array([1.0, 2.0]))
    store.update(0.1, 2.0, 0.0, 1.0)
    nodes, features, theta = store.entries()
    assert list(zip(nodes.tolist(), features.tolist())) == [(2, 1), (2, 4), (7, 1), (7, 4)]
    np.testing.assert_allclose(theta, [-0.1, -0.2, 0.1, 0.2])
    other = DenseNodeStore(5, 10, first=2)
    other.load(nodes, features, theta)
    assert other.preference(7, [1, 4], np.array([1.0, 1.0])) == pytest.approx(0.3)
    assert other.trace(7, 1) == 0.0 and other.n_entries == 4
    with pytest.raises(ValueError, match='node id'):
        other.preference(12, [1], np.array([1.0]))
    for bad in [([2], [5], [0.0]), ([2, 2], [0, 0], [0.0, 1.0]), ([2.5], [0], [0.0]),
                ([2], [0], [np.nan]), ([2, 3], [0], [0.0]), ([1], [0], [0.0]),
                ([12], [0], [0.0])]:
        with pytest.raises(ValueError, match='theta'):
            other.load(*(np.array(b) for b in bad))
    assert other.nbytes() == 3 * 10 * 5 * 8 + 10 * 5


def test_store_choice():
    """'auto': dense up to DENSE_STORE_MAX_ENTRIES rows x features, else sparse."""
    p = NdTreePolicy((8,) * 8, 1820, 'factored')
    assert isinstance(p.store, DenseNodeStore) and p.n_rows == 56 == p.n_nodes
    assert p.store.theta.shape == (56, 1820)
    assert isinstance(NdTreePolicy((8,) * 8, 1820).store, SparseNodeStore)
    p = NdTreePolicy((3, 8, 5), 4, 'alternating')
    assert isinstance(p.store, DenseNodeStore) and p.n_rows == 255 >= p.n_nodes
    big = DENSE_STORE_MAX_ENTRIES // 56 + 1
    assert isinstance(NdTreePolicy((8,) * 8, big, 'factored').store, SparseNodeStore)
    assert isinstance(NdTreePolicy((8,) * 8, big - 1, 'factored').store, DenseNodeStore)
    with pytest.raises(ValueError, match='store'):
        NdTreePolicy((4, 4), 2, store='hashed')


def test_hash_table_matches_a_dict_through_growth_and_reload():
    """Node ids up to 2^50 (the heap keys of deep trees), many growths, a reload."""
    nf = 7
    store = SparseNodeStore(nf, prune_tol=0.0)
    model = {}
    rng = np.random.default_rng(3)
    for _ in range(400):
        rows = np.unique(rng.integers(0, 1 << 50, size=6))
        idx = np.sort(rng.choice(nf, size=3, replace=False))
        coef, val = rng.normal(size=rows.size), rng.random(3)
        store.accumulate(rows, coef, idx, val)
        for j, c in zip(rows.tolist(), coef.tolist()):
            for i, v in zip(idx.tolist(), val.tolist()):
                model[(j, i)] = model.get((j, i), 0.0) + c * v
    assert store.n_entries == len(model) and store._keys.size > 2 * 1024
    for (j, i), e in list(model.items())[::97]:
        assert store.trace(j, i) == e and store.slot(j, i) > 0
        absent = [k for k in range(nf) if (j, k) not in model]
        assert all(store.slot(j, k) == 0 for k in absent)
    assert store.slot(1 << 51, 0) == 0 and store.trace(1 << 51, 0) == 0.0
    nodes, features, _ = store.entries()
    assert list(zip(nodes.tolist(), features.tolist())) == sorted(model)
    store.update(1.0, 1.0, 1.0, 1.0)   # theta = e_pi
    other = SparseNodeStore(nf)
    other.load(*store.entries())
    for (j, i), e in list(model.items())[::53]:
        assert other.preference(j, [i], np.array([1.0])) == e
