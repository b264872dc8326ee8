"""Tile coding from broad to narrow grids (paper Fig. 6, sec. 4).

Index layout (the fast kernels reimplement exactly this and test against it):

* ``s`` has ``D`` dimensions; it is first clipped to the box
  ``[low, high]`` (coordinates outside the box count as the nearest face).
* For a grid of ``k`` tiles per dimension, the tile coordinate along
  dimension d is ``i_d = min(int((s_d - low_d) / (high_d - low_d) * k), k - 1)``
  (computed in float64, in this operation order).
* Grids are laid out one after the other, in the order given (default
  1x1 first, then 2x2, ..., 7x7): grid g starts at
  ``offset_g = sum_{h < g} k_h ** D``.
* Inside a grid, dimension 0 varies fastest:
  ``index = offset_g + sum_d i_d * k ** d``; in 2-D that is
  ``offset_g + i_x + k * i_y`` (row-major with rows along y).
* The active tile of grid g has value ``k_g ** D / sum_h k_h ** D`` (the number of
  tiles in that grid over the number of features), so the active values sum
  to 1. In 2-D with grids 1..7 that is ``k^2 / 140``, as in the paper.

With the defaults there are 140 features and 7 active ones.
"""
import math

import numpy as np

from btac_ros.core.validation import check_positive_int


def dense_features(n_features, idx, val):
    """Return the dense vector float64[n_features] of sparse features (idx, val)."""
    x = np.zeros(n_features)
    x[idx] = val
    return x


class TileCoder:
    """Features of a point in a box: one active tile per grid, values k^D / n_features."""

    def __init__(self, grids=(1, 2, 3, 4, 5, 6, 7), low=(0.0, 0.0), high=(1.0, 1.0)):
        grids = tuple(grids) if np.iterable(grids) else (grids,)
        if not grids:
            raise ValueError('grids must list at least one grid size')
        self.grids = tuple(check_positive_int(k, 'grids entry') for k in grids)
        low = np.array(low, dtype=np.float64).reshape(-1)
        high = np.array(high, dtype=np.float64).reshape(-1)
        if low.shape != high.shape or low.size == 0:
            raise ValueError(f'low and high must have the same non-zero length, got '
                             f'{low.size} and {high.size}')
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(low < high)):
            raise ValueError(f'need finite low < high in every dimension, got low={low}, '
                             f'high={high}')
        self.low = low
        self.high = high
        self.n_dims = low.size
        d = self.n_dims
        self._k = np.array(self.grids, dtype=np.int64)
        tiles = self._k ** d
        self.n_features = int(tiles.sum())
        self.n_active = len(self.grids)
        self.offsets = np.concatenate(([0], np.cumsum(tiles)[:-1])).astype(np.int64)
        self.values = tiles / float(self.n_features)
        self.values.flags.writeable = False
        self._offsets = self.offsets.tolist()
        self._low = self.low.tolist()
        self._high = self.high.tolist()

    def _check_state(self, s):
        s = np.asarray(s, dtype=np.float64)
        if s.shape != (self.n_dims,):
            raise ValueError(f'state must have shape ({self.n_dims},), got {s.shape}')
        u = s.tolist()
        if not all(map(math.isfinite, u)):
            raise ValueError(f'state has non-finite values: {s}')
        return u

    def _scaled(self, s):
        """Return t_d = (clip(s_d) - low_d) / (high_d - low_d) as Python floats."""
        return [(min(max(v, lo), hi) - lo) / (hi - lo)
                for v, lo, hi in zip(self._check_state(s), self._low, self._high)]

    def tile_coords(self, s):
        """Return int64[n_active, D]: the tile coordinate i_d of ``s`` in every grid."""
        t = self._scaled(s)
        return np.array([[min(int(td * k), k - 1) for td in t] for k in self.grids],
                        dtype=np.int64).reshape(self.n_active, self.n_dims)

    def active(self, s):
        """Return the sparse features ``(idx int64[n_active], val float64[n_active])``.

        ``idx`` is strictly increasing (one entry per grid, in grid order); ``val``
        is a shared read-only array.
        """
        t = self._scaled(s)
        idx = []
        for k, offset in zip(self.grids, self._offsets):
            index = offset
            stride = 1
            for td in t:
                index += min(int(td * k), k - 1) * stride
                stride *= k
            idx.append(index)
        return np.array(idx, dtype=np.int64), self.values

    def features(self, s):
        """Return the dense feature vector float64[n_features]."""
        return dense_features(self.n_features, *self.active(s))
