"""N-d state coders: the state point, the coders' contract, 'pairs' = Fig. 6 at N = 2."""
import numpy as np
import pytest

from btac_ros.core.state_coding import HashedTileCoder, make_coder, PairsTileCoder, \
    resolve_coding, state_point, STATE_CODINGS
from btac_ros.core.tile_coding import TileCoder

CODERS = {
    'hashed-8': lambda: HashedTileCoder(8),
    'hashed-3': lambda: HashedTileCoder(3, resolutions=(2, 3, 5), n_tilings=3, table_size=900),
    'pairs-8': lambda: PairsTileCoder(8, grids=(1, 2, 3)),
    'pairs-3': lambda: PairsTileCoder(3),
    'tiles-3': lambda: make_coder('tiles', 3),
}


def test_state_point_is_the_cell_centre():
    np.testing.assert_array_equal(state_point([0, 7, 3], 8), [0.5 / 8, 7.5 / 8, 3.5 / 8])
    np.testing.assert_array_equal(state_point((2, 0), (3, 5)), [2.5 / 3, 0.5 / 5])
    np.testing.assert_array_equal(state_point(np.array([1.25]), 4), [1.75 / 4])


@pytest.mark.parametrize('name', sorted(CODERS))
def test_coder_contract(name):
    """Bounded, strictly increasing indices; n_active values summing to 1; determinism."""
    coder = CODERS[name]()
    rng = np.random.default_rng(0)
    states = rng.random((300, coder.n_dims))
    seen = set()
    for s in states:
        idx, val = coder.active(s)
        assert idx.dtype == np.int64 and val.dtype == np.float64
        assert idx.shape == val.shape == (coder.n_active,)
        assert np.all(np.diff(idx) > 0) and idx[0] >= 0 and idx[-1] < coder.n_features
        assert np.all(val > 0) and val.sum() == pytest.approx(1.0)
        np.testing.assert_array_equal(coder.active(s.copy())[0], idx)
        np.testing.assert_array_equal(np.flatnonzero(coder.features(s)), idx)
        seen.add(tuple(idx.tolist()))
    # Distinct states mostly get distinct feature sets.
    assert len(seen) > 0.9 * len(states)
    # The box edges and clipping.
    np.testing.assert_array_equal(coder.active(np.full(coder.n_dims, 2.0))[0],
                                  coder.active(np.ones(coder.n_dims))[0])
    assert coder.active(np.zeros(coder.n_dims))[0][-1] < coder.n_features


def test_coders_are_deterministic_across_instances():
    s = np.random.default_rng(1).random(8)
    for make in (lambda: HashedTileCoder(8), lambda: PairsTileCoder(8)):
        np.testing.assert_array_equal(make().active(s)[0], make().active(s)[0])


def test_joint_indices_of_8_joints_are_told_apart():
    """The 8^8 joint-index states: neighbours (one joint one position apart) differ."""
    coder = make_coder('hashed', (8,) * 8)
    rng = np.random.default_rng(2)
    same = 0
    for _ in range(300):
        i = rng.integers(0, 8, 8)
        j = i.copy()
        k = rng.integers(8)
        j[k] = (j[k] + 1) % 8
        same += np.array_equal(coder.active(state_point(i, 8))[0],
                               coder.active(state_point(j, 8))[0])
    assert same == 0


def test_pairs_at_two_joints_is_figure_6():
    pairs, tiles = PairsTileCoder(2), TileCoder()
    assert pairs.n_features == tiles.n_features == 140 and pairs.n_active == 7
    for s in np.random.default_rng(3).random((500, 2)):
        for a, b in zip(pairs.active(s), tiles.active(s)):
            np.testing.assert_array_equal(a, b)


def test_pairs_blocks_are_per_pair_tile_codings():
    pairs = PairsTileCoder(4, grids=(1, 2, 3))
    tiles = TileCoder((1, 2, 3))
    s = np.random.default_rng(4).random(4)
    idx, val = pairs.active(s)
    for p, (i, j) in enumerate(pairs.pairs):
        block = idx[p * 3:(p + 1) * 3] - p * tiles.n_features
        np.testing.assert_array_equal(block, tiles.active(s[[i, j]])[0])
    np.testing.assert_allclose(val, np.tile(tiles.values / 6, 6))


def test_hashed_small_tilings_are_exact_and_offsets_differ():
    coder = HashedTileCoder(2, resolutions=(2,), n_tilings=4, table_size=64)
    # (2 + 1)^2 = 9 tiles fit a block of 16: indexed exactly, c_0 + 3 c_1.
    coords = coder.tile_coords([0.3, 0.6])
    idx, _ = coder.active([0.3, 0.6])
    np.testing.assert_array_equal(idx, np.arange(4) * 16 + coords[:, 0] + 3 * coords[:, 1])
    # Offsets k (2d + 1) / 4: tiling 1 shifts dimension 0 by 1/4 and dimension 1 by 3/4.
    np.testing.assert_array_equal(coords, [[0, 1], [0, 1], [1, 1], [1, 1]])
    assert len({tuple(c) for c in coder.tile_coords([0.1, 0.2]).tolist()}) > 1


def test_make_coder_names_and_auto():
    assert STATE_CODINGS == ('auto', 'tiles', 'hashed', 'pairs')
    assert make_coder('tiles', (8, 8)).n_features == 140
    assert make_coder('auto', 2).n_features == 140
    assert resolve_coding('auto', 3) in STATE_CODINGS[1:]
    assert isinstance(make_coder('hashed', 5), HashedTileCoder)
    assert make_coder('pairs', [8, 8, 8]).n_dims == 3


@pytest.mark.parametrize('call, match', [
    (lambda: make_coder('spiral', 3), 'state_coding'),
    (lambda: make_coder('tiles', 8), 'state_coding'),
    (lambda: HashedTileCoder(3, table_size=4), 'table_size'),
    (lambda: HashedTileCoder(3, resolutions=()), 'resolutions'),
    (lambda: PairsTileCoder(1), 'n_dims'),
    (lambda: HashedTileCoder(2, low=(0.0, 1.0), high=(1.0, 1.0)), 'low'),
    (lambda: HashedTileCoder(2).active([0.5]), 'state'),
    (lambda: PairsTileCoder(3).active([0.5, np.nan, 0.1]), 'state'),
])
def test_bad_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()


@pytest.mark.parametrize('name', ['hashed', 'pairs'])
def test_nd_coders_of_the_factory_have_unit_norm_and_the_paper_tiles_keep_fig6(name):
    coder = make_coder(name, (8,) * 8)
    for s in (np.zeros(8), np.full(8, 0.5), np.linspace(0.0, 1.0, 8)):
        _, val = coder.active(s)
        assert np.dot(val, val) == pytest.approx(1.0)
    _, val = make_coder('auto', 2).active(np.array([0.3, 0.6]))
    assert val.sum() == pytest.approx(1.0) and np.dot(val, val) == pytest.approx(4676 / 140 ** 2)


def test_factory_pairs_coding_is_one_hot_per_pair_plus_a_constant():
    coder = make_coder('pairs', (8,) * 3)
    idx_a, _ = coder.active(state_point((0, 1, 2), 8))
    idx_b, _ = coder.active(state_point((0, 1, 3), 8))
    # Pairs (0, 1) share their cell (and the constant); pairs (0, 2), (1, 2) differ.
    assert coder.n_active == 3 * 2 and len(set(idx_a) & set(idx_b)) == 4
