"""Binary-tree policy (sec. 3.2-3.3): structure, exact pi, gradients, sampling, layouts."""
import math

import numpy as np
import pytest

from btac_ros.core.tree_policy import BinaryTreePolicy, grid_tree, ordered_tree, points_tree, \
    sigmoid, sigmoid_array, TreeStructure
from helpers import finite_difference_gradient

N_FEATURES = 4


def _layouts():
    rng = np.random.default_rng(5)
    out = {f'ordered-{m}': BinaryTreePolicy.ordered(m, N_FEATURES)
           for m in (2, 3, 4, 6, 7, 8, 64)}
    out['random-16'] = BinaryTreePolicy.random(16, N_FEATURES, rng)
    out['labels-5'] = BinaryTreePolicy.from_labels([3, 0, 4, 1, 2], N_FEATURES)
    out['grid-8x8'] = BinaryTreePolicy.grid((8, 8), N_FEATURES)
    out['grid-3x5'] = BinaryTreePolicy.grid((3, 5), N_FEATURES)
    out['sequential-4x4'] = BinaryTreePolicy.grid((4, 4), N_FEATURES, order='sequential')
    out['sequential-2x3x2'] = BinaryTreePolicy.grid((2, 3, 2), N_FEATURES, order='sequential')
    out['factored-4x8'] = BinaryTreePolicy.factored((4, 8), N_FEATURES)
    out['factored-3x5'] = BinaryTreePolicy.factored((3, 5), N_FEATURES)
    out['points-10x2'] = BinaryTreePolicy.from_points(rng.random((10, 2)), N_FEATURES)
    return out


LAYOUTS = _layouts()


def _randomise(policy, seed):
    rng = np.random.default_rng(seed)
    policy.theta[:] = rng.normal(0.0, 1.0, policy.theta.shape)
    return rng.normal(0.0, 1.0, N_FEATURES)


@pytest.mark.parametrize('m', list(range(2, 70)))
def test_node_count_and_depth(m):
    p = BinaryTreePolicy.ordered(m, 1)
    assert p.n_nodes == m - 1 == p.theta.shape[0]
    assert p.path_len.max() == math.ceil(math.log2(m))
    assert p.path_len.min() == math.floor(math.log2(m))


def test_sigmoid_eq_8_and_no_overflow():
    for z in (-3.0, -0.5, 0.0, 0.7, 4.0):
        assert sigmoid(z) == pytest.approx(1.0 / (1.0 + math.exp(-z)), rel=1e-15)
    np.testing.assert_allclose(sigmoid_array(np.array([-3.0, 0.0, 4.0])),
                               [1 / (1 + math.exp(3.0)), 0.5, 1 / (1 + math.exp(-4.0))],
                               rtol=1e-15)
    assert sigmoid(-800.0) == 0.0 and sigmoid(800.0) == 1.0
    np.testing.assert_array_equal(sigmoid_array(np.array([-800.0, 800.0])), [0.0, 1.0])


def _leaf_sets(policy):
    """Return, per node, the set of actions whose path passes through it."""
    sets = [set() for _ in range(policy.n_nodes)]
    for a in range(policy.n_actions):
        for j in policy.path_nodes[a, :policy.path_len[a]]:
            sets[j].add(a)
    return sets


@pytest.mark.parametrize('m', [3, 5, 6, 7, 12, 33])
def test_ordered_tree_groups_neighbouring_actions(m):
    """Every subtree of the ordered tree holds a run of consecutive actions."""
    for group in _leaf_sets(BinaryTreePolicy.ordered(m, 1)):
        assert sorted(group) == list(range(min(group), max(group) + 1))


@pytest.mark.parametrize('name', sorted(LAYOUTS))
def test_every_layout_has_one_node_per_split(name):
    p = LAYOUTS[name]
    if name.startswith('factored'):
        assert p.n_nodes == sum(n - 1 for n in p.shape)
    else:
        assert p.n_nodes == p.n_actions - 1
    assert all(len(group) >= 2 for group in _leaf_sets(p))


def test_four_actions_match_eq_4():
    p = BinaryTreePolicy.ordered(4, 1)
    p.theta[:, 0] = [0.3, -1.2, 2.0]
    f1, f2, f3 = (1.0 / (1.0 + math.exp(-z)) for z in (0.3, -1.2, 2.0))   # eq. (8)
    np.testing.assert_allclose(p.probs([1.0]), [f1 * f2, f1 * (1 - f2), (1 - f1) * f3,
                                                (1 - f1) * (1 - f3)], rtol=1e-14)


def test_fig5_trees_for_6_and_7_actions():
    # 6 = 3 + 3, each 3 = 2 + 1; 7 = 4 + 3. At theta = 0 every f_j = 1/2.
    np.testing.assert_allclose(BinaryTreePolicy.ordered(6, 1).probs([1.0]),
                               [1 / 8, 1 / 8, 1 / 4, 1 / 8, 1 / 8, 1 / 4])
    np.testing.assert_allclose(BinaryTreePolicy.ordered(7, 1).probs([1.0]),
                               [1 / 8] * 6 + [1 / 4])
    np.testing.assert_allclose(BinaryTreePolicy.ordered(8, 1).probs([1.0]), [1 / 8] * 8)


@pytest.mark.parametrize('name', sorted(LAYOUTS))
def test_pi_sums_to_one(name):
    p = LAYOUTS[name]
    for seed in range(3):
        x = _randomise(p, seed)
        pi = p.probs(x)
        assert pi.shape == (p.n_actions,)
        assert np.all(pi > 0.0)
        assert pi.sum() == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(
            [math.exp(p.log_prob(x, a)) for a in range(p.n_actions)], pi, rtol=1e-10)


@pytest.mark.parametrize('name', sorted(LAYOUTS))
def test_eligibility_is_the_gradient_of_log_pi(name):
    """Central finite differences of ln pi(a|s) against eq. (9) on every parameter."""
    p = LAYOUTS[name]
    x = _randomise(p, 11)
    h = 1e-6
    for a in np.random.default_rng(2).choice(p.n_actions, size=min(3, p.n_actions),
                                                  replace=False):
        rows, coef = p.eligibility(x, a)
        analytic = np.zeros_like(p.theta)
        analytic[rows] = np.outer(coef, x)
        numeric = finite_difference_gradient(lambda: p.log_prob(x, a), p.theta, h)
        np.testing.assert_allclose(analytic, numeric, atol=1e-7)
        # Only the path nodes carry eligibility.
        assert len(rows) == p.path_len[a]


def test_sparse_and_dense_features_agree():
    p = BinaryTreePolicy.grid((8, 8), 10)
    p.theta[:] = np.random.default_rng(0).normal(size=p.theta.shape)
    idx = np.array([1, 4, 7])
    val = np.array([0.2, -0.5, 1.5])
    dense = np.zeros(10)
    dense[idx] = val
    np.testing.assert_allclose(p.probs((idx, val)), p.probs(dense))
    r1, c1 = p.eligibility((idx, val), 17)
    r2, c2 = p.eligibility(dense, 17)
    np.testing.assert_array_equal(r1, r2)
    np.testing.assert_allclose(c1, c2)


@pytest.mark.parametrize('name', ['ordered-6', 'grid-3x5', 'factored-3x5', 'random-16'])
def test_sampling_frequencies_match_pi(name):
    p = LAYOUTS[name]
    x = _randomise(p, 3) * 0.5
    pi = p.probs(x)
    rng = np.random.default_rng(123)
    n = 8000
    counts = np.zeros(p.n_actions)
    for _ in range(n):
        a, rows, coef = p.sample(x, rng)
        counts[a] += 1
    expected = n * pi
    chi2 = ((counts - expected) ** 2 / expected).sum()
    dof = p.n_actions - 1
    # Mean dof, sd sqrt(2 dof): allow 5 sd.
    assert chi2 < dof + 5 * math.sqrt(2 * dof), (chi2, dof)


def test_sample_returns_the_eligibility_of_its_action():
    p = LAYOUTS['factored-4x8']
    x = _randomise(p, 8)
    rng = np.random.default_rng(0)
    for _ in range(50):
        a, rows, coef = p.sample(x, rng)
        r2, c2 = p.eligibility(x, a)
        np.testing.assert_array_equal(np.sort(rows), np.sort(r2))
        np.testing.assert_allclose(coef[np.argsort(rows)], c2[np.argsort(r2)])


def test_sampling_reads_only_the_path():
    """Nodes off the sampled path may hold NaN: sampling never looks at them."""
    p = BinaryTreePolicy.ordered(8, 1)
    p.theta[:] = np.nan
    p.theta[0] = 50.0              # root: branch 1 (actions 0-3) almost surely
    p.theta[1] = -50.0             # then branch 0: actions 2-3
    p.theta[4] = 0.0               # node 4 splits actions 2 and 3
    rng = np.random.default_rng(0)
    actions = set()
    for _ in range(100):
        a, rows, coef = p.sample([1.0], rng)
        assert rows.tolist() == [0, 1, 4]
        assert np.all(np.isfinite(coef))
        actions.add(a)
    assert actions == {2, 3}


def test_grid_alternating_layers_follow_section_5():
    p = BinaryTreePolicy.grid((8, 8), 1)
    for a in range(64):
        i1, i2 = p.unravel(a)
        assert a == i1 * 8 + i2
        # Branch 1 = lower half: joint 1, joint 2, joint 1, joint 2, ...
        expected = [i1 < 4, i2 < 4, i1 % 4 < 2, i2 % 4 < 2, i1 % 2 == 0, i2 % 2 == 0]
        assert p.path_y[a].tolist() == [float(e) for e in expected]


def test_grid_sequential_resolves_dimension_0_first():
    p = BinaryTreePolicy.grid((8, 8), 1, order='sequential')
    for a in range(64):
        i1, i2 = p.unravel(a)
        expected = [i1 < 4, i1 % 4 < 2, i1 % 2 == 0, i2 < 4, i2 % 4 < 2, i2 % 2 == 0]
        assert p.path_y[a].tolist() == [float(e) for e in expected]


def test_factored_pi_is_the_product_of_per_dimension_trees():
    p = BinaryTreePolicy.factored((8, 8), 3)
    assert p.n_nodes == 14
    x = np.array([0.3, -0.2, 1.0])
    p.theta[:] = np.random.default_rng(4).normal(size=p.theta.shape)
    t1 = BinaryTreePolicy.ordered(8, 3)
    t2 = BinaryTreePolicy.ordered(8, 3)
    t1.theta[:] = p.theta[:7]
    t2.theta[:] = p.theta[7:]
    np.testing.assert_allclose(p.probs(x), np.outer(t1.probs(x), t2.probs(x)).ravel(),
                               rtol=1e-12)


def test_points_layout_halves_the_widest_dimension():
    # 1-D points in order give the ordered tree.
    for m in (5, 8, 13):
        np.testing.assert_array_equal(points_tree(np.arange(m)).children,
                                      ordered_tree(m).children)
    # A square 8 x 8 lattice alternates dimensions, like the grid layout.
    coords = np.array(np.unravel_index(np.arange(64), (8, 8)), dtype=float).T
    np.testing.assert_array_equal(points_tree(coords).children, grid_tree((8, 8)).children)
    # Points spread mostly along y: the root splits on y.
    pts = np.array([[0.0, 0.0], [0.1, 5.0], [0.2, 1.0], [0.05, 4.0]])
    p = BinaryTreePolicy.from_points(pts, 1)
    assert p.path_y[[0, 2], 0].tolist() == [1.0, 1.0]
    assert p.path_y[[1, 3], 0].tolist() == [0.0, 0.0]


def test_labels_and_random_permutation():
    p = BinaryTreePolicy.from_labels([2, 0, 1, 3], 1)
    p.theta[:, 0] = [0.4, 0.9, -0.3]
    f1, f2 = 1.0 / (1.0 + math.exp(-0.4)), 1.0 / (1.0 + math.exp(-0.9))
    assert p.probs([1.0])[2] == pytest.approx(f1 * f2)      # leaf 0 carries action 2
    assert p.probs([1.0])[0] == pytest.approx(f1 * (1 - f2))
    a = BinaryTreePolicy.random(32, 1, np.random.default_rng(9)).structure.children
    b = BinaryTreePolicy.random(32, 1, np.random.default_rng(9)).structure.children
    c = BinaryTreePolicy.random(32, 1, np.random.default_rng(10)).structure.children
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert sorted(-(a[a < 0]) - 1) == list(range(32))


def test_extreme_parameters_stay_finite():
    p = BinaryTreePolicy.ordered(8, 1)
    p.theta[:] = 1e4
    pi = p.probs([1.0])
    assert np.all(np.isfinite(pi)) and pi[0] == pytest.approx(1.0)
    a, rows, coef = p.sample([1.0], np.random.default_rng(0))
    assert a == 0 and np.all(np.isfinite(coef))


@pytest.mark.parametrize('m', [1, 0, -3, 2.0, True])
def test_bad_number_of_actions(m):
    with pytest.raises(ValueError, match='n_actions'):
        BinaryTreePolicy.ordered(m, 4)


@pytest.mark.parametrize('make', [
    lambda: BinaryTreePolicy.from_labels([0, 0, 1], 2),
    lambda: BinaryTreePolicy.from_labels([0, 1, 3], 2),
    lambda: BinaryTreePolicy.from_labels([0], 2),
    lambda: BinaryTreePolicy.grid((8, 0), 2),
    lambda: BinaryTreePolicy.grid((1, 1), 2),
    lambda: BinaryTreePolicy.grid((4, 4), 2, order='spiral'),
    lambda: BinaryTreePolicy.factored((2.5, 2), 2),
    lambda: BinaryTreePolicy.from_points([[0.0, np.nan], [1.0, 1.0]], 2),
    lambda: BinaryTreePolicy.from_points([[0.0, 1.0]], 2),
    lambda: BinaryTreePolicy.ordered(4, 0),
])
def test_bad_layouts(make):
    with pytest.raises(ValueError):
        make()


@pytest.mark.parametrize('children, roots', [
    ([[1, -1], [0, -2]], (0,)),            # cycle 0 -> 1 -> 0
    ([[0, -1]], (0,)),                     # node is its own child
    ([[1, -1]], (0,)),                     # child 1 does not exist
    ([[-1, -2]], (1,)),                    # root 1 does not exist
    ([[-1, -2], [-1, -2]], (0, 0)),        # one node used as two roots
])
def test_malformed_structure_raises(children, roots):
    structure = TreeStructure(np.array(children, dtype=np.int64), roots, (1,) * len(roots),
                              (2,) * len(roots))
    with pytest.raises(ValueError, match='tree'):
        BinaryTreePolicy(structure, 2)


@pytest.mark.parametrize('x', [np.ones(3), np.ones(5), [1.0, np.nan, 0.0, 0.0],
                               (np.array([0, 4]), np.array([1.0, 1.0])),
                               (np.array([2, 1]), np.array([1.0, 1.0])),
                               (np.array([1]), np.array([np.inf])),
                               (np.array([0.5]), np.array([1.0]))])
def test_bad_features(x):
    p = BinaryTreePolicy.ordered(4, 4)
    with pytest.raises(ValueError, match='x'):
        p.probs(x)
    with pytest.raises(ValueError, match='x'):
        p.sample(x, np.random.default_rng(0))


@pytest.mark.parametrize('a', [4, -1, 1.0, None])
def test_bad_action(a):
    p = BinaryTreePolicy.ordered(4, 4)
    with pytest.raises(ValueError, match='action'):
        p.eligibility(np.ones(4), a)
