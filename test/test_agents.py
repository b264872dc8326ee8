"""The learner factory: policies by name, the 2-joint learners unchanged, memory estimates."""
import math

import numpy as np
import pytest

from btac_ros.core.actor_critic import ActorCritic
from btac_ros.core.agents import ALGORITHMS, check_actor_memory, estimate_actor_mb, \
    make_agent, make_coder, make_policy, STATE_CODINGS, TREE_LAYOUTS
from btac_ros.core.nd_tree_policy import NdTreePolicy
from btac_ros.core.node_store import DenseNodeStore, SparseNodeStore
from btac_ros.core.settings import PAPER_ROBOT
from btac_ros.core.softmax_policy import FactoredSoftmaxPolicy, SoftmaxPolicy
from btac_ros.core.tile_coding import TileCoder
from btac_ros.core.tree_policy import BinaryTreePolicy


def test_names():
    assert ALGORITHMS == ('btac', 'flat', 'flat-factored')
    assert TREE_LAYOUTS == ('alternating', 'sequential', 'factored')
    assert 'hashed' in STATE_CODINGS and 'pairs' in STATE_CODINGS


def _run(policy, seed=3, steps=300):
    """Return the actions and state of a sec. 5 learner on random 2-joint states."""
    coder = TileCoder()
    ac = ActorCritic(policy, coder.n_features, rng=seed, gamma=0.9, alpha_pi=0.1)
    rng = np.random.default_rng(0)
    actions = [ac.start(coder.active(rng.random(2)))]
    for _ in range(steps):
        actions.append(ac.step(float(rng.integers(-128, 128)), coder.active(rng.random(2))))
    return actions, ac.state_dict()


@pytest.mark.parametrize('layout', TREE_LAYOUTS)
def test_two_joint_trees_are_todays_dense_policies(layout):
    """make_policy gives the BinaryTreePolicy of ``btac robot`` / the ROS learner, bit for bit."""
    p = make_policy('btac', layout, (8, 8), 140)
    ref = BinaryTreePolicy.factored((8, 8), 140) if layout == 'factored' \
        else BinaryTreePolicy.grid((8, 8), 140, order=layout)
    assert type(p) is BinaryTreePolicy
    np.testing.assert_array_equal(p.structure.children, ref.structure.children)
    assert p.structure.roots == ref.structure.roots
    a1, s1 = _run(p)
    a2, s2 = _run(ref)
    assert a1 == a2
    np.testing.assert_array_equal(s1['theta'], s2['theta'])


def test_flat_is_the_softmax_over_joint_actions():
    p = make_policy('flat', 'alternating', (8, 8), 140)
    assert type(p) is SoftmaxPolicy and p.theta.shape == (64, 140)
    a1, s1 = _run(p)
    a2, s2 = _run(SoftmaxPolicy(64, 140))
    assert a1 == a2
    np.testing.assert_array_equal(s1['theta'], s2['theta'])


def test_large_grids_are_implicit_trees_and_flat_factored_is_per_joint():
    for layout in TREE_LAYOUTS:
        p = make_policy('btac', layout, (8,) * 8, 64)
        assert isinstance(p, NdTreePolicy) and p.layout == layout
        assert p.n_actions == 8 ** 8
    p = make_policy('flat-factored', 'alternating', (3, 8, 5), 10)
    assert isinstance(p, FactoredSoftmaxPolicy) and p.theta.shape == (16, 10)


def test_make_agent_uses_the_rates():
    ac = make_agent('btac', 'alternating', (8, 8), 140)
    assert (ac.gamma, ac.critic.alpha_v, ac.alpha_pi, ac.critic.lambda_v, ac.lambda_pi) == \
        (PAPER_ROBOT.gamma, PAPER_ROBOT.alpha_v, PAPER_ROBOT.alpha_pi, PAPER_ROBOT.lambda_v,
         PAPER_ROBOT.lambda_pi)
    a1, _ = _run(make_agent('btac', 'alternating', (8, 8), 140, rng=3).policy)
    assert len(a1) == 301


@pytest.mark.parametrize('algorithm, layout, shape', [
    ('flat', 'alternating', (8, 8)), ('flat-factored', 'alternating', (3, 8, 5)),
    ('btac', 'alternating', (8, 8)), ('btac', 'factored', (4, 8, 8))])
def test_dense_estimates_cover_the_arrays(algorithm, layout, shape):
    nf = 140
    ac = ActorCritic(make_policy(algorithm, layout, shape, nf), nf)
    arrays = ac.policy.theta.nbytes + ac.e_pi.nbytes + ac._scratch.nbytes
    for name in ('path_nodes', 'path_y', 'path_mask', 'path_len'):
        arrays += getattr(ac.policy, name).nbytes if hasattr(ac.policy, name) else 0
    mb = estimate_actor_mb(algorithm, layout, shape, nf)
    assert arrays / 1e6 <= mb < 1.05 * arrays / 1e6 + 0.01


def test_dense_store_estimate_is_its_bytes():
    """The factored tree at N = 8 with the 'pairs' coder: a dense node store of 56 rows."""
    nf = make_coder('pairs', (8,) * 8).n_features
    p = make_policy('btac', 'factored', (8,) * 8, nf)
    assert isinstance(p, NdTreePolicy) and isinstance(p.store, DenseNodeStore)
    assert estimate_actor_mb('btac', 'factored', (8,) * 8, nf) == p.store.nbytes() / 1e6
    assert isinstance(make_policy('btac', 'alternating', (8,) * 8, nf).store, SparseNodeStore)


def test_estimates_by_formula_and_refusal():
    # Flat softmax at 8 joints: 8^8 x 140 x 3 arrays x 8 bytes.
    assert estimate_actor_mb('flat', 'alternating', (8,) * 8, 140) == \
        pytest.approx(8 ** 8 * 140 * 24 / 1e6)
    sparse = estimate_actor_mb('btac', 'alternating', (8,) * 8, 4096, n_active=8, steps=5000)
    assert sparse == pytest.approx(5000 * 24 * 8 * 50 / 1e6)
    assert estimate_actor_mb('btac', 'alternating', (8,) * 8, 4096, n_active=8) < sparse
    with pytest.raises(ValueError, match=r'^max_actor_mb: .* needs about 56371 MB'):
        check_actor_memory('flat', 'alternating', (8,) * 8, 140, 1024.0)
    assert check_actor_memory('flat', 'alternating', (8, 8), 140, 1024.0) == \
        pytest.approx(64 * 140 * 24 / 1e6)
    assert math.isfinite(estimate_actor_mb('flat-factored', 'factored', (8,) * 8, 4096))


@pytest.mark.parametrize('args, match', [
    (('dqn', 'alternating', (8, 8), 140), 'algorithm'),
    (('btac', 'spiral', (8, 8), 140), 'tree_layout'),
    (('btac', 'alternating', (8, 0), 140), 'shape'),
    (('btac', 'alternating', (8, 8), 0), 'n_features')])
def test_bad_names(args, match):
    with pytest.raises(ValueError, match=match):
        make_policy(*args)
    with pytest.raises(ValueError, match=match):
        estimate_actor_mb(*args)
