"""Implicit N-d binary trees (sec. 3.2-3.3, 5, 6): pi, sampling, eq. (9), dense equality."""
import itertools
import math

import numpy as np
import pytest

from btac_ros.core.actor_critic import ActorCritic
from btac_ros.core.nd_tree_policy import NdTreePolicy
from btac_ros.core.node_store import DenseNodeStore
from btac_ros.core.tile_coding import TileCoder
from btac_ros.core.tree_policy import BinaryTreePolicy

N_FEATURES = 3
LAYOUTS = ('alternating', 'sequential', 'factored')
SMALL_SHAPES = [(8,), (8, 8, 8), (3, 8, 5), (2, 1, 3)]


def _all_nodes(policy):
    """Return the node ids of every path of a small grid."""
    return sorted({j for a in range(policy.n_actions) for j, _ in policy.path(a)})


def _randomise(policy, seed, scale=1.0):
    """Give every (node, feature) of a small tree a random theta; return a random dense x."""
    rng = np.random.default_rng(seed)
    nodes = _all_nodes(policy)
    j, i = np.meshgrid(nodes, np.arange(N_FEATURES), indexing='ij')
    policy.store.load(j.ravel(), i.ravel(), rng.normal(0.0, scale, j.size))
    return rng.normal(0.0, 1.0, N_FEATURES)


@pytest.mark.parametrize('layout', LAYOUTS)
@pytest.mark.parametrize('shape', SMALL_SHAPES)
def test_node_count_and_pi_sums_to_one(shape, layout):
    p = NdTreePolicy(shape, N_FEATURES, layout)
    nodes = _all_nodes(p)
    assert len(nodes) == p.n_nodes == (sum(n - 1 for n in shape) if layout == 'factored'
                                       else math.prod(shape) - 1)
    max_path = max(len(p.path(a)) for a in range(p.n_actions))
    assert max_path == p.depth == sum(math.ceil(math.log2(n)) for n in shape)
    for seed in range(2):
        x = _randomise(p, seed)
        pi = p.probs(x)
        assert pi.shape == (p.n_actions,) and np.all(pi > 0.0)
        assert pi.sum() == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose([math.exp(p.log_prob(x, a)) for a in range(p.n_actions)],
                                   pi, rtol=1e-10)


def _box_after(shape, layout, coords, k):
    """Return the (lo, size) box of the node k decisions down the path to ``coords``.

    An independent statement of the split rule of the module docstring (grid layouts).
    """
    lo, size = [0] * len(shape), list(shape)
    for t in range(k):
        d = t % len(shape) if layout == 'alternating' else 0
        while size[d] == 1:
            d = (d + 1) % len(shape)
        n1 = (size[d] + 1) // 2
        if coords[d] < lo[d] + n1:
            size[d] = n1
        else:
            lo[d], size[d] = lo[d] + n1, size[d] - n1
    return lo, size


@pytest.mark.parametrize('layout', ['alternating', 'sequential'])
def test_eight_joints_subtree_mass_is_the_product_of_branch_probabilities(layout):
    """N = 8, P = 8: on sampled paths, sum of pi over a node's leaves = prod of f / 1 - f."""
    shape = (8,) * 8
    p = NdTreePolicy(shape, N_FEATURES, layout)
    rng = np.random.default_rng(7)
    x = rng.normal(size=N_FEATURES)
    for _ in range(3):
        a, rows, coef = p.sample(x, rng)
        # Give the path nodes and their subtrees' nodes non-zero theta.
        path = p.path(a)
        assert [j for j, _ in path] == rows.tolist() and len(path) == p.depth == 24
        coords = p.unravel(a)
        k = p.depth - 6
        lo, size = _box_after(shape, layout, coords, k)
        leaves = [sum(c * s for c, s in zip(cell, p.strides))
                  for cell in itertools.product(*[range(lo_d, lo_d + s_d)
                                                  for lo_d, s_d in zip(lo, size)])]
        assert len(leaves) == 64 and a in leaves
        nodes = sorted({j for b in leaves for j, _ in p.path(b)})
        j, i = np.meshgrid(nodes, np.arange(N_FEATURES), indexing='ij')
        p.store.load(j.ravel(), i.ravel(), rng.normal(size=j.size))
        pi = {b: math.exp(p.log_prob(x, b)) for b in leaves}
        prefix = 1.0
        for depth, (j, y) in enumerate(path):
            if depth >= k:
                # The node at this depth: its leaves' mass is the product down to it, so
                # its two children (the next depth and its sibling) sum to it.
                lo_d, size_d = _box_after(shape, layout, coords, depth)
                inside = [b for b in leaves if all(lo_d[d] <= p.unravel(b)[d]
                                                   < lo_d[d] + size_d[d] for d in range(8))]
                assert len(inside) == 2 ** (p.depth - depth)
                assert sum(pi[b] for b in inside) == pytest.approx(prefix, rel=1e-10)
            f = p.node_prob(j, x)
            prefix *= f if y else 1.0 - f
        assert pi[a] == pytest.approx(prefix, rel=1e-10)


@pytest.mark.parametrize('shape, layout', [((8,), 'alternating'), ((3, 4, 2), 'alternating'),
                                           ((3, 4, 2), 'sequential'), ((3, 8, 5), 'factored')])
def test_sampling_frequencies_match_pi(shape, layout):
    p = NdTreePolicy(shape, N_FEATURES, layout)
    x = _randomise(p, 3, scale=0.5)
    pi = p.probs(x)
    rng = np.random.default_rng(123)
    n = 8000
    counts = np.bincount([p.sample(x, rng)[0] for _ in range(n)], minlength=p.n_actions)
    chi2 = ((counts - n * pi) ** 2 / (n * pi)).sum()
    dof = p.n_actions - 1
    assert chi2 < dof + 5 * math.sqrt(2 * dof), (chi2, dof)


@pytest.mark.parametrize('shape, layout, store', [
    *[((3, 8, 5), lay, st) for lay in LAYOUTS for st in ('sparse', 'dense')],
    ((8,) * 8, 'alternating', 'sparse'), ((8,) * 8, 'factored', 'sparse'),
    ((8,) * 8, 'factored', 'dense')])
def test_eligibility_is_the_gradient_of_log_pi(shape, layout, store):
    """Central finite differences of ln pi(a|s) on every stored entry against eq. (9)."""
    p = NdTreePolicy(shape, N_FEATURES, layout, store=store)
    rng = np.random.default_rng(11)
    x = rng.normal(size=N_FEATURES)
    actions = rng.integers(0, p.n_actions, size=2)
    # Stored entries: the paths of the actions and of a few others (off-path nodes).
    nodes = sorted({j for b in [*actions, *rng.integers(0, p.n_actions, size=4)]
                    for j, _ in p.path(int(b))})
    j, i = np.meshgrid(nodes, np.arange(N_FEATURES), indexing='ij')
    p.store.load(j.ravel(), i.ravel(), rng.normal(size=j.size))
    h = 1e-6
    for a in actions.tolist():
        rows, coef = p.eligibility(x, a)
        analytic = dict(zip(rows.tolist(), coef.tolist()))
        for node, feature in zip(*(e.tolist() for e in p.store.entries()[:2])):
            theta, at = _theta_at(p.store, node, feature)
            old = theta[at]
            theta[at] = old + h
            up = p.log_prob(x, a)
            theta[at] = old - h
            down = p.log_prob(x, a)
            theta[at] = old
            expected = analytic.get(node, 0.0) * x[feature]
            assert (up - down) / (2 * h) == pytest.approx(expected, abs=1e-7)


def test_factored_pi_is_the_product_of_the_per_joint_trees():
    shape = (3, 8, 5)
    p = NdTreePolicy(shape, N_FEATURES, 'factored')
    x = _randomise(p, 4)
    nodes, features, theta = p.store.entries()
    pi = np.ones(1)
    for d, n in enumerate(shape):
        tree = NdTreePolicy((n,), N_FEATURES)
        mine = nodes % len(shape) == d
        tree.store.load(nodes[mine] // len(shape), features[mine], theta[mine])
        pi = np.multiply.outer(pi, tree.probs(x)).ravel()
    np.testing.assert_allclose(p.probs(x), pi, rtol=1e-12)


def _theta_at(store, node, feature):
    """Return (array, index) of theta_ji in either store."""
    if isinstance(store, DenseNodeStore):
        return store.theta, (node - store.first, feature)
    return store.theta, store.slot(node, feature)


def _dense_rows(dense, sparse):
    """Map the sparse policy's node ids to the dense BinaryTreePolicy's rows (same walk)."""
    children = dense.structure.children
    ids = {}
    roots = dense.structure.roots
    tree_joints = [d for d, n in enumerate(sparse.shape) if n > 1]
    for t, root in enumerate(roots):
        stack = [(int(root), 1)]
        while stack:
            row, key = stack.pop()
            ids[key * sparse.n_dims + tree_joints[t] if sparse.layout == 'factored'
                else key] = row
            for y in (0, 1):
                child = int(children[row, y])
                if child >= 0:
                    stack.append((child, 2 * key + 1 - y))
    return ids


@pytest.mark.parametrize('store', ['sparse', 'dense'])
@pytest.mark.parametrize('layout', LAYOUTS)
@pytest.mark.parametrize('shape', [(8, 8), (3, 8, 5)])
def test_node_stores_equal_the_dense_tree_bit_for_bit(shape, layout, store):
    """Same seed: same actions, and theta / e_pi equal to the last bit (prune_tol = 0)."""
    coder = TileCoder(grids=(1, 2, 3), low=(0.0,) * len(shape), high=(1.0,) * len(shape))
    nf = coder.n_features
    dense = BinaryTreePolicy.factored(shape, nf) if layout == 'factored' \
        else BinaryTreePolicy.grid(shape, nf, order=layout)
    sparse = NdTreePolicy(shape, nf, layout, prune_tol=0.0, store=store)
    agents = [ActorCritic(p, nf, gamma=0.9, alpha_pi=0.1, rng=5) for p in (dense, sparse)]
    rng = np.random.default_rng(1)
    x = coder.active(rng.random(len(shape)))
    actions = [[ac.start(x)] for ac in agents]
    for t in range(400):
        x = coder.active(rng.random(len(shape)))
        r = rng.normal()
        done = t % 150 == 149
        for ac, acts in zip(agents, actions):
            acts.append(ac.step(r, x, terminated=done))
            if done:
                acts.append(ac.start(x))
    assert actions[0] == actions[1]
    assert len(set(actions[0])) > 20
    rows = _dense_rows(dense, sparse)
    theta = np.zeros_like(dense.theta)
    e_pi = np.zeros_like(dense.theta)
    for node, i in zip(*(e.tolist() for e in sparse.store.entries()[:2])):
        store_theta, at = _theta_at(sparse.store, node, i)
        theta[rows[node], i] = store_theta[at]
        e_pi[rows[node], i] = sparse.store.trace(node, i)
    np.testing.assert_array_equal(theta, dense.theta)
    np.testing.assert_array_equal(e_pi, agents[0].e_pi)
    assert np.count_nonzero(dense.theta) == sparse.store.n_entries


def test_default_pruning_keeps_the_live_traces_bounded():
    """Departure (pruning): traces below 1e-12 of the largest increment are dropped."""
    shape = (8,) * 8
    p = NdTreePolicy(shape, N_FEATURES)
    ac = ActorCritic(p, N_FEATURES, gamma=0.9, lambda_pi=0.9, rng=0)
    rng = np.random.default_rng(0)
    idx = np.arange(N_FEATURES)
    ac.start_trusted(idx, rng.random(N_FEATURES))
    for _ in range(400):
        ac.step_trusted(float(rng.normal()), idx, rng.random(N_FEATURES))
    # A trace lives ln(1e-12) / ln(0.81) = 131 steps after its last increment (+ PRUNE_EVERY).
    assert p.store.n_live <= (131 + 16 + 1) * p.depth * N_FEATURES
    assert p.store.n_entries > p.store.n_live


@pytest.mark.parametrize('kwargs', [
    {'shape': (8, 0)}, {'shape': (1, 1)}, {'shape': ()}, {'shape': (2.5, 2)},
    {'layout': 'spiral'}, {'n_features': 0}, {'prune_tol': -1.0}])
def test_bad_construction(kwargs):
    args = {'shape': (4, 4), 'n_features': 2, 'layout': 'alternating', **kwargs}
    with pytest.raises(ValueError):
        NdTreePolicy(**args)


def test_bad_input():
    p = NdTreePolicy((4, 4, 4), 2)
    with pytest.raises(ValueError, match='action'):
        p.eligibility(np.ones(2), 64)
    with pytest.raises(ValueError, match='x'):
        p.sample(np.ones(3))
    with pytest.raises(ValueError, match='actions'):
        NdTreePolicy((8,) * 8, 2).probs(np.ones(2))
