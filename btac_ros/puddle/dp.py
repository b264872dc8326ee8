"""The optimal floor of the puddle world: value iteration on a grid (sec. 4).

For m actions, V*(s) = min_a E[c(s') + V*(s')], s' = clip(s + d_a + xi, 0, 1),
xi ~ N(0, NOISE_SD^2 I), c(s') = 1 + PENALTY * puddle_depth(s') (the cost of
the step, -reward) and V* = 0 in the goal x + y >= GOAL_SUM. The floor is the
expected cost from the uniform start over the non-goal states, the quantity a
learner's curve approaches. Method:

* V lives on an n x n grid over [0, 1]^2 (default n = 201, spacing 0.005), with
  V = 0 at goal nodes, extended beyond the square by clamping to the edge
  (so F(p) = F(clip(p)), which is how the env clips positions).
* The noise expectation is a discrete Gaussian convolution, separable, of
  F = c + V on the grid (sd NOISE_SD, taps to 4 sd, weights normalised); then
  Q(s, a) is the smoothed F interpolated bilinearly at the noiseless s + d_a.
* Jacobi value iteration V <- min_a Q(., a) from V = 0 until the largest change
  is below ``tol``.
* The floor is the mean of min_a Q(s, a) over the cell centres with x + y < GOAL_SUM.

``rollout`` checks it: the greedy policy argmin_a Q(s, a) runs in the real
dynamics (the kernels' env step, tested against ``PuddleWorldEnv``) and its
Monte-Carlo mean cost is compared with the DP value.
"""
import csv
import math
import os
from pathlib import Path

import numpy as np
from numba import njit

from btac_ros.puddle import env, kernels
from btac_ros.puddle.env import GOAL_SUM, NOISE_SD, PENALTY
from btac_ros.puddle.jit_cache import key_cache_on_sources
from btac_ros.puddle.kernels import directions, env_reset, env_step, move_noise, puddle_depth

DEFAULT_GRID = 201
"""Grid points per side of V (spacing 0.005)."""
MIN_GRID = 11
"""Fewest grid points per side accepted."""


@njit(cache=True, nogil=True)
def _gauss_taps(h):
    half = max(1, int(math.ceil(4.0 * NOISE_SD / h)))
    taps = np.empty(2 * half + 1)
    for t in range(-half, half + 1):
        taps[t + half] = math.exp(-0.5 * (t * h / NOISE_SD) ** 2)
    return taps / taps.sum()


@njit(cache=True, nogil=True)
def _smooth(field, taps):
    """Separable convolution with ``taps``, indices clamped at the array edges."""
    n0, n1 = field.shape
    half = taps.size // 2
    tmp = np.empty_like(field)
    out = np.empty_like(field)
    for i in range(n0):
        for j in range(n1):
            acc = 0.0
            for t in range(taps.size):
                jj = min(n1 - 1, max(0, j + t - half))
                acc += taps[t] * field[i, jj]
            tmp[i, j] = acc
    for i in range(n0):
        for j in range(n1):
            acc = 0.0
            for t in range(taps.size):
                ii = min(n0 - 1, max(0, i + t - half))
                acc += taps[t] * tmp[ii, j]
            out[i, j] = acc
    return out


@njit(cache=True, nogil=True)
def _bilinear(field, pad, h, x, y):
    """Interpolate field (extended grid: node (i, j) at ((i - pad) h, (j - pad) h)) at (x, y)."""
    gx = x / h + pad
    gy = y / h + pad
    i = min(field.shape[0] - 2, max(0, int(math.floor(gx))))
    j = min(field.shape[1] - 2, max(0, int(math.floor(gy))))
    fx = gx - i
    fy = gy - j
    return ((1.0 - fx) * ((1.0 - fy) * field[i, j] + fy * field[i, j + 1])
            + fx * ((1.0 - fy) * field[i + 1, j] + fy * field[i + 1, j + 1]))


@njit(cache=True, nogil=True)
def _extended_cost(n, pad, h):
    size = n + 2 * pad
    c = np.empty((size, size))
    for i in range(size):
        x = min(1.0, max(0.0, (i - pad) * h))
        for j in range(size):
            y = min(1.0, max(0.0, (j - pad) * h))
            c[i, j] = 1.0 + PENALTY * puddle_depth(x, y)
    return c


@njit(cache=True, nogil=True)
def _extend(v, pad):
    n = v.shape[0]
    size = n + 2 * pad
    out = np.empty((size, size))
    for i in range(size):
        ii = min(n - 1, max(0, i - pad))
        for j in range(size):
            jj = min(n - 1, max(0, j - pad))
            out[i, j] = v[ii, jj]
    return out


@njit(cache=True, nogil=True)
def _value_iteration(m, n, tol, max_iter):
    h = 1.0 / (n - 1)
    taps = _gauss_taps(h)
    pad = taps.size // 2 + int(math.ceil(0.06 / h)) + 2
    dx, dy = directions(m)
    smooth_cost = _smooth(_extended_cost(n, pad, h), taps)
    v = np.zeros((n, n))
    change = np.inf
    it = 0
    while change > tol and it < max_iter:
        q_field = smooth_cost + _smooth(_extend(v, pad), taps)
        change = 0.0
        v_new = np.zeros((n, n))
        for i in range(n):
            x = i * h
            for j in range(n):
                y = j * h
                if x + y >= GOAL_SUM:
                    continue
                best = np.inf
                for a in range(m):
                    best = min(best, _bilinear(q_field, pad, h, x + dx[a], y + dy[a]))
                v_new[i, j] = best
                change = max(change, abs(best - v[i, j]))
        v = v_new
        it += 1
    q_field = smooth_cost + _smooth(_extend(v, pad), taps)
    # Floor: mean over the non-goal cell centres of min_a Q.
    total = 0.0
    count = 0
    for i in range(n - 1):
        x = (i + 0.5) * h
        for j in range(n - 1):
            y = (j + 0.5) * h
            if x + y >= GOAL_SUM:
                continue
            best = np.inf
            for a in range(m):
                best = min(best, _bilinear(q_field, pad, h, x + dx[a], y + dy[a]))
            total += best
            count += 1
    return total / count, q_field, pad, it, change


@njit(cache=True, nogil=True)
def _rollout(q_field, pad, h, m, n_episodes, seed, max_steps):
    dx, dy = directions(m)
    rng = np.array([seed], np.uint64)
    empty = np.empty(0)
    pos = np.zeros(3, np.int64)
    costs = np.empty(n_episodes)
    for e in range(n_episodes):
        x, y = env_reset(rng, empty, pos)
        cost = 0.0
        for _ in range(max_steps):
            best = np.inf
            a_best = 0
            for a in range(m):
                q = _bilinear(q_field, pad, h, x + dx[a], y + dy[a])
                if q < best:
                    best = q
                    a_best = a
            x, y, r, terminated = env_step(x, y, dx[a_best], dy[a_best],
                                           *move_noise(rng, empty, pos, False))
            cost -= r
            if terminated:
                break
        costs[e] = cost
    return costs


class PuddleSolution:
    """Value-iteration result for one m: ``floor`` (expected optimal cost), Q field, stats."""

    def __init__(self, m, n=DEFAULT_GRID, tol=1e-6, max_iter=2000):
        if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 2:
            raise ValueError(f'number of actions must be an integer >= 2, got {m!r}')
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < MIN_GRID:
            raise ValueError(f'grid size n must be an integer >= {MIN_GRID}, got {n!r}')
        self.m = int(m)
        self.n = int(n)
        self.h = 1.0 / (self.n - 1)
        self.floor, self.q_field, self.pad, self.iterations, self.residual = \
            _value_iteration(self.m, self.n, float(tol), int(max_iter))

    def q_values(self, x, y):
        """Return Q(s, a) for every a at (x, y): expected cost of a, then optimal."""
        dx, dy = directions(self.m)
        return np.array([_bilinear(self.q_field, self.pad, self.h, x + dx[a], y + dy[a])
                         for a in range(self.m)])

    def rollout(self, n_episodes=2000, seed=0, max_steps=10_000):
        """Return the costs of ``n_episodes`` greedy episodes from uniform starts."""
        seed = int(np.random.SeedSequence(seed).generate_state(1, np.uint64)[0])
        return _rollout(self.q_field, self.pad, self.h, self.m, int(n_episodes),
                        np.uint64(seed), int(max_steps))


# The functions above call the kernels and freeze the env's constants: numba's
# cache of them, and the CSV cache of the floors, are keyed on all three files.
SOURCE_STAMP = key_cache_on_sources(globals(), kernels, env)
"""SHA-256 of this file, ``kernels.py`` and ``env.py``."""


def default_cache_dir():
    """Return $BTAC_CACHE_DIR, else $XDG_CACHE_HOME/btac_ros, else ~/.cache/btac_ros."""
    if os.environ.get('BTAC_CACHE_DIR'):
        return Path(os.environ['BTAC_CACHE_DIR'])
    base = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
    return Path(base) / 'btac_ros'


def optimal_costs(actions, n=DEFAULT_GRID, cache_dir=None):
    """Return {m: floor} for every m in ``actions``, cached in a small CSV per grid size.

    The CSV name carries ``SOURCE_STAMP``, so an edit of the DP, the kernels or the env
    starts a new file (no file without a stamp). ``cache_dir=False`` disables the cache.
    A cache file that cannot be read or written is ignored (the values are then computed).
    """
    path = None
    cached = {}
    if cache_dir is not False and SOURCE_STAMP is not None:
        path = Path(cache_dir or default_cache_dir()) / \
            f'puddle_optimum_n{int(n)}_{SOURCE_STAMP.hex()[:16]}.csv'
        try:
            with open(path, newline='') as f:
                cached = {int(row['actions']): float(row['optimal_cost'])
                          for row in csv.DictReader(f)}
        except (OSError, KeyError, ValueError):
            cached = {}
    missing = [int(m) for m in actions if int(m) not in cached]
    for m in missing:
        cached[m] = PuddleSolution(m, n).floor
    if path is not None and missing:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f'.tmp{os.getpid()}')
            with open(tmp, 'w', newline='') as f:
                writer = csv.writer(f, lineterminator='\n')
                writer.writerow(('actions', 'optimal_cost'))
                for m in sorted(cached):
                    writer.writerow((m, f'{cached[m]:.6f}'))
            os.replace(tmp, path)
        except OSError:
            pass
    return {int(m): cached[int(m)] for m in actions}
