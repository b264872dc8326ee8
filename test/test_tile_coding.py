"""Tile coding (Fig. 6): layout, values, clipping and bad input."""
import numpy as np
import pytest

from btac_ros.core.tile_coding import TileCoder


def test_default_is_the_papers_140_features():
    tc = TileCoder()
    assert tc.n_features == 140 == sum(k * k for k in range(1, 8))
    assert tc.n_active == 7
    assert tc.offsets.tolist() == [0, 1, 5, 14, 30, 55, 91]


def test_known_indices_and_values():
    tc = TileCoder()
    idx, val = tc.active([0.99, 0.5])
    # i_x = k - 1 in every grid (0.99 * k rounds down to k - 1); i_y = int(0.5 * k):
    # k = 1..7 -> 0, 1, 1, 2, 2, 3, 3. index = offset + i_x + k * i_y:
    # 0, 1+1+2, 5+2+3, 14+3+8, 30+4+10, 55+5+18, 91+6+21.
    assert idx.tolist() == [0, 4, 10, 25, 44, 78, 118]
    np.testing.assert_allclose(val, [k * k / 140 for k in range(1, 8)])
    assert val.sum() == pytest.approx(1.0)


def test_dense_matches_sparse_and_sums_to_one():
    tc = TileCoder()
    rng = np.random.default_rng(0)
    for s in rng.random((50, 2)):
        idx, val = tc.active(s)
        x = tc.features(s)
        assert np.count_nonzero(x) == 7
        np.testing.assert_array_equal(np.flatnonzero(x), idx)
        np.testing.assert_array_equal(x[idx], val)
        assert x.sum() == pytest.approx(1.0)
        assert np.all(np.diff(idx) > 0)


def test_one_active_tile_per_grid_and_every_tile_reachable():
    tc = TileCoder()
    seen = set()
    for s in np.random.default_rng(1).random((4000, 2)):
        idx, _ = tc.active(s)
        assert all(tc.offsets[g] <= i < tc.offsets[g] + k * k
                   for g, (i, k) in enumerate(zip(idx, tc.grids)))
        seen.update(idx.tolist())
    assert seen == set(range(140))


def test_upper_edge_and_clipping_outside_the_box():
    tc = TileCoder()
    # s = high lands in the last tile, not one past it.
    assert tc.active([1.0, 1.0])[0].tolist() == [o + k * k - 1 for o, k in
                                                 zip(tc.offsets, tc.grids)]
    np.testing.assert_array_equal(tc.active([2.0, -1.0])[0], tc.active([1.0, 0.0])[0])
    np.testing.assert_array_equal(tc.active([-0.5, 0.3])[0], tc.active([0.0, 0.3])[0])


def test_three_dimensions_and_custom_box():
    tc = TileCoder(grids=(1, 2), low=(0.0, -1.0, 10.0), high=(1.0, 1.0, 20.0))
    assert tc.n_features == 1 + 8
    idx, val = tc.active([0.7, -0.5, 19.0])
    # 2-grid coords: (1, 0, 1) -> 1 + (1 + 0 * 2 + 1 * 4) = 6.
    assert idx.tolist() == [0, 6]
    np.testing.assert_allclose(val, [1 / 9, 8 / 9])
    np.testing.assert_array_equal(tc.tile_coords([0.7, -0.5, 19.0]), [[0, 0, 0], [1, 0, 1]])


@pytest.mark.parametrize('state', [[0.5], [0.1, 0.2, 0.3], [np.nan, 0.5], [0.5, np.inf]])
def test_bad_state_raises(state):
    with pytest.raises(ValueError, match='state'):
        TileCoder().active(state)


@pytest.mark.parametrize('kwargs', [
    {'grids': ()}, {'grids': (0, 2)}, {'grids': (1.5,)},
    {'low': (0.0, 1.0), 'high': (1.0, 1.0)}, {'low': (0.0,), 'high': (1.0, 1.0)},
    {'low': (0.0, np.nan)}])
def test_bad_construction_raises(kwargs):
    with pytest.raises(ValueError):
        TileCoder(**kwargs)
