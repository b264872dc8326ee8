"""State coders for N joints: the joint-index state point and bounded sparse tilings.

The paper codes its 2-D states with Fig. 6's tile coding (grids 1x1 .. 7x7, 140 features;
``TileCoder``, the default for N = 2). For N joints that coding has sum_k k^N features (7^8 =
5.8 million cells in the finest grid at N = 8), so for N > 2 two bounded coders are offered,
both departures from the paper:

* ``HashedTileCoder`` ('hashed'): tilings in the style of Sutton's tiles3, over all N
  dimensions at a few resolutions, each with several offset copies; the N-d tile coordinates
  are hashed into a fixed-size table (collisions: two far-apart tiles may share a feature);
* ``PairsTileCoder`` ('pairs'): Fig. 6's grids over every pair of joints (i, j), i < j; for
  N = 2 it is exactly ``TileCoder``.

Feature scale (``norm``). Fig. 6's values sum to 1, so in 2-D the squared norm of x is
sum_k (k^2 / 140)^2 = 0.24, and a learning rate alpha moves V(s) by 0.24 alpha delta. The
N-d coders spread that sum over many more active features (28 pairs at N = 8), which would
shrink every step by the same factor (to 0.0085 alpha for 'pairs' over Fig. 6's grids), and
the learners then do not learn Robot C in 5000 steps. So ``make_coder`` builds them with
``norm='unit'``: values scaled to ||x||^2 = 1, whatever N (a departure from the paper, whose
coding is 2-D only; ``norm='sum'`` keeps Fig. 6's convention). docs/robots.md has the measured
comparison on Robot C.

Every coder keeps ``TileCoder``'s contract: ``n_dims``, ``n_features``, ``n_active`` and
``active(s) -> (idx, val)`` with ``idx`` int64, strictly increasing, in [0, n_features), of
length ``n_active``, and ``val`` float64 (positive, the same for every state); ``features(s)``
is the dense vector. States are points of the box [low, high] (default [0, 1]^N), clipped to it.

``state_point`` maps joint indices to that box: u_d = (i_d + 0.5) / P_d (see docs/robots.md
for why +0.5: with 8 positions it keeps the 64 states of two
joints linearly independent under Fig. 6's coding, where i / 7 would merge 6 and 7).
"""
from itertools import combinations

import numpy as np

from btac_ros.core.tile_coding import dense_features, TileCoder
from btac_ros.core.validation import check_positive_int

STATE_CODINGS = ('auto', 'tiles', 'hashed', 'pairs')
"""'tiles': Fig. 6 over all N dims (the paper, N = 2); 'hashed', 'pairs': bounded, N > 2;
'auto': 'tiles' up to 2 joints, else AUTO_CODING."""
AUTO_CODING = 'pairs'
"""'auto' for N > 2 (docs/robots.md compares the coders on Robot C)."""
NORMS = ('sum', 'unit')
"""'sum': values sum to 1 (Fig. 6); 'unit': squared norm 1 (the N-d default)."""


def _scaled_values(values, norm):
    """Return read-only ``values`` rescaled by ``norm`` ('sum' keeps them as they are)."""
    if norm not in NORMS:
        raise ValueError(f'norm must be one of {", ".join(NORMS)}, got {norm!r}')
    values = np.asarray(values, dtype=np.float64)
    if norm == 'unit':
        values = values / np.sqrt(np.dot(values, values))
    values.flags.writeable = False
    return values
MAX_TILE_FEATURES = 1 << 20  # a full 'tiles' coding larger than this is refused
_PRIME = (1 << 61) - 1
_GOLDEN = 0x9E3779B97F4A7C15


def state_point(index, positions):
    """Return u_d = (i_d + 0.5) / P_d, the tile-box point of joint indices i_d in 0..P_d-1.

    ``index``: joint indices (ints, or a continuous position index); ``positions``: P, one
    int for every joint or one per joint. Returns float64[N].
    """
    # Not in the paper (it only says Fig. 6's tile coding is used): see the module docstring.
    return (np.asarray(index, dtype=np.float64) + 0.5) / np.asarray(positions, dtype=np.float64)


def _box(n_dims, low, high):
    """Return (low, high) float64[n_dims] of the state box, default [0, 1]^n_dims."""
    low = np.zeros(n_dims) if low is None else np.array(low, dtype=np.float64).reshape(-1)
    high = np.ones(n_dims) if high is None else np.array(high, dtype=np.float64).reshape(-1)
    if low.shape != (n_dims,) or high.shape != (n_dims,):
        raise ValueError(f'low and high must have {n_dims} entries, got {low.size} and '
                         f'{high.size}')
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(low < high)):
        raise ValueError(f'need finite low < high in every dimension, got low={low}, '
                         f'high={high}')
    return low, high


def _scaled(s, low, high):
    """Return t_d = (clip(s_d) - low_d) / (high_d - low_d) (float64[N]); checks the state."""
    s = np.asarray(s, dtype=np.float64)
    if s.shape != low.shape:
        raise ValueError(f'state must have shape {low.shape}, got {s.shape}')
    if not np.all(np.isfinite(s)):
        raise ValueError(f'state has non-finite values: {s}')
    return (np.minimum(np.maximum(s, low), high) - low) / (high - low)


class HashedTileCoder:
    """tiles3-style hashed N-d tilings: ``n_tilings`` offset tilings per resolution.

    Tiling (r, k), r in ``resolutions`` (tiles per unit of every dimension), k = 0..n_tilings-1:
    tile coordinate c_d = floor(t_d * r + o_kd), o_kd = ((k * (2d + 1)) mod n_tilings) /
    n_tilings (tiles3's asymmetric displacements 1, 3, 5, ...), so c_d in 0..r. Each tiling has
    its own block of ``table_size // (len(resolutions) * n_tilings)`` features, in tiling
    order: a tiling with (r + 1)^N tiles that fit its block is indexed exactly (mixed radix);
    a larger one by a multiplicative hash of (c_1..c_N) with constants per tiling, modulo the
    block size. Departures:
    tiles3 hashes every tiling into one shared table; here each tiling has a block, so the
    active indices are distinct and increasing; collisions stay possible inside a block. The
    active tile of every tiling has value 1 / n_active (values sum to 1, as in Fig. 6's coding;
    Fig. 6's k^2 weighting is not carried over, it would be r^N here), rescaled by ``norm``.
    """

    def __init__(self, n_dims, resolutions=(2, 4), n_tilings=4, table_size=4096, low=None,
                 high=None, norm='sum'):
        self.n_dims = check_positive_int(n_dims, 'n_dims')
        resolutions = tuple(resolutions) if np.iterable(resolutions) else (resolutions,)
        if not resolutions:
            raise ValueError('resolutions must list at least one resolution')
        self.resolutions = tuple(check_positive_int(r, 'resolutions entry') for r in resolutions)
        self.n_tilings = check_positive_int(n_tilings, 'n_tilings')
        self.low, self.high = _box(self.n_dims, low, high)
        self.n_active = len(self.resolutions) * self.n_tilings
        self.block = check_positive_int(table_size, 'table_size') // self.n_active
        if self.block < 1:
            raise ValueError(f'table_size must be >= the number of tilings ({self.n_active}), '
                             f'got {table_size}')
        self.n_features = self.block * self.n_active
        # Per tiling: (r, offsets o_kd) and its block start.
        self._tilings = [(float(r), [((k * (2 * d + 1)) % self.n_tilings) / self.n_tilings
                                     for d in range(self.n_dims)])
                         for r in self.resolutions for k in range(self.n_tilings)]
        self._bases = [g * self.block for g in range(self.n_active)]
        # Exact tilings: mixed radix weights (r + 1)^d. Hashed ones: the tile coordinates are
        # hashed as (sum_d c_d a_gd mod p) mod block, p = 2^61 - 1 prime, a_gd fixed odd
        # constants (multiplicative hashing, golden-ratio sequence), one set per tiling g.
        self._hashed = [(int(r) + 1) ** self.n_dims > self.block for r, _ in self._tilings]
        self._weights = [[(_GOLDEN * (g * self.n_dims + d + 1)) % _PRIME | 1
                          for d in range(self.n_dims)] if hashed else
                         [(int(r) + 1) ** d for d in range(self.n_dims)]
                         for g, ((r, _), hashed) in enumerate(zip(self._tilings, self._hashed))]
        self.values = _scaled_values(np.full(self.n_active, 1.0 / self.n_active), norm)

    def tile_coords(self, s):
        """Return int64[n_active, N]: the tile coordinates c_d of ``s`` in every tiling."""
        t = _scaled(s, self.low, self.high).tolist()
        return np.array([[int(td * r + o) for td, o in zip(t, offs)]
                         for r, offs in self._tilings], dtype=np.int64)

    def active(self, s):
        """Return the sparse features (idx int64[n_active] increasing, val float64[n_active])."""
        t = _scaled(s, self.low, self.high).tolist()
        idx = []
        block = self.block
        for (r, offs), base, weights, hashed in zip(self._tilings, self._bases, self._weights,
                                                    self._hashed):
            # floor(t_d * r + o_kd) (int() is floor: every term is >= 0), weighted and summed.
            code = sum(int(td * r + o) * w for td, o, w in zip(t, offs, weights))
            idx.append(base + (code % _PRIME % block if hashed else code))
        return np.array(idx, dtype=np.int64), self.values

    def features(self, s):
        """Return the dense feature vector float64[n_features]."""
        return dense_features(self.n_features, *self.active(s))


class PairsTileCoder:
    """Fig. 6's tile coding over every pair of joints (i, j), i < j, blocks in pair order.

    Pair p = (i, j) has the block of ``TileCoder(grids)`` over (s_i, s_j) at offset p * block
    (block = sum_k k^2, 140 by default); the values are ``TileCoder``'s (k^2 / block) divided by
    the number of pairs, so they sum to 1, then rescaled by ``norm``. For N = 2 and
    ``norm='sum'`` this is exactly ``TileCoder(grids)``. The 1x1 grid gives the same constant
    feature in every pair (kept: it is Fig. 6's).
    """

    def __init__(self, n_dims, grids=(1, 2, 3, 4, 5, 6, 7), low=None, high=None, norm='sum'):
        self.n_dims = check_positive_int(n_dims, 'n_dims')
        if self.n_dims < 2:
            raise ValueError(f'pairs coding needs n_dims >= 2, got {n_dims}')
        self.low, self.high = _box(self.n_dims, low, high)
        self.pairs = tuple(combinations(range(self.n_dims), 2))
        self._tiles = TileCoder(grids)
        self.grids = self._tiles.grids
        self.block = self._tiles.n_features
        self.n_features = self.block * len(self.pairs)
        self.n_active = self._tiles.n_active * len(self.pairs)
        self._k = np.array(self.grids, dtype=np.int64)
        i, j = np.array(self.pairs).T
        self._i, self._j = i, j
        # idx[p, g] = p * block + offset_g + c_gi + k_g * c_gj (TileCoder's layout, per pair).
        self._base = (np.arange(len(self.pairs))[:, None] * self.block
                      + self._tiles.offsets[None, :])
        self.values = _scaled_values(
            np.tile(self._tiles.values / len(self.pairs), len(self.pairs)), norm)

    def active(self, s):
        """Return the sparse features (idx int64[n_active] increasing, val float64[n_active])."""
        t = _scaled(s, self.low, self.high)
        k = self._k
        # TileCoder's tile coordinate: min(int(t_d * k), k - 1), in float64.
        c = np.minimum((t[None, :] * k[:, None].astype(np.float64)).astype(np.int64),
                       k[:, None] - 1)
        idx = self._base + (c[:, self._i] + k[:, None] * c[:, self._j]).T
        return idx.ravel(), self.values

    def features(self, s):
        """Return the dense feature vector float64[n_features]."""
        return dense_features(self.n_features, *self.active(s))


def resolve_coding(name, n_dims):
    """Return the coding ``name`` with 'auto' resolved: 'tiles' for N <= 2, else AUTO_CODING."""
    if name == 'auto':
        return 'tiles' if n_dims <= 2 else AUTO_CODING
    return name


def make_coder(name, joints, **options):
    """Return the state coder ``name`` (one of STATE_CODINGS) over the joints.

    ``joints``: the number of joints N, or the per-joint positions (P_1, ..., P_N) (every
    coder works on ``state_point``'s unit box).
    'tiles': ``TileCoder(grids=options.get('grids', 1..7))`` over [0, 1]^N (the paper's Fig. 6
    for N = 2; refused above MAX_TILE_FEATURES features); 'hashed':
    ``HashedTileCoder(N, norm='unit', **options)``; 'pairs': ``PairsTileCoder(N,
    grids=(1, P), norm='unit', **options)``, P the largest number of positions (default 8):
    for every pair of joints a one-hot of their two positions, plus a constant feature;
    'auto': ``resolve_coding``. ``options`` override these defaults.
    """
    n_dims = check_positive_int(joints if isinstance(joints, (int, np.integer))
                                else len(joints), 'number of joints')
    name = resolve_coding(name, n_dims)
    if name == 'tiles':
        grids = tuple(options.pop('grids', (1, 2, 3, 4, 5, 6, 7)))
        if options:
            raise ValueError(f"state coding 'tiles' takes only grids, got {sorted(options)}")
        n = sum(check_positive_int(k, 'grids entry') ** n_dims for k in grids)
        if n > MAX_TILE_FEATURES:
            raise ValueError(f"state_coding 'tiles' over {n_dims} joints needs {n} features "
                             f"(more than {MAX_TILE_FEATURES}); use 'hashed' or 'pairs'")
        return TileCoder(grids, low=(0.0,) * n_dims, high=(1.0,) * n_dims)
    options.setdefault('norm', 'unit')
    if name == 'hashed':
        return HashedTileCoder(n_dims, **options)
    if name == 'pairs':
        positions = 8 if isinstance(joints, (int, np.integer)) else max(joints)
        options.setdefault('grids', (1, positions))
        return PairsTileCoder(n_dims, **options)
    raise ValueError(f'state_coding must be one of {", ".join(STATE_CODINGS)}, got {name!r}')
