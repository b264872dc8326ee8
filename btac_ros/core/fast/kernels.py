"""Numba kernels for the puddle-world experiment: env, tiles, exact deferred traces, learners.

Each ``run_*`` function runs one independent learning run (fresh zero parameters,
``n_trials`` episodes) entirely in compiled code and writes the cost of every
episode (sum of -reward, positive) into ``costs``. They reproduce the readable
reference learners of ``btac_ros.core`` (``actor_critic``, ``tree_policy``,
``softmax_policy``, ``q_learning``, ``sarsa``) and ``PuddleWorldEnv`` step for
step; ``test/test_fast_kernels.py`` checks that.

Random numbers
--------------
With empty ``u_agent``/``u_env``/``z_env`` arrays the kernels draw from a
splitmix64 generator whose 64-bit state starts at the run's ``seed``, so a run
depends only on its seed (not on the thread or process it runs on); move noise
then comes from Marsaglia's polar method. With non-empty arrays ("replay") they
consume those streams instead, in the reference's order: ``u_agent`` for every uniform the
learner draws, ``u_env`` for start states (pairs x, y), ``z_env`` for
standard-normal move noise (pairs x, y). The equivalence tests feed the same
streams to the reference classes.

Exact deferred eligibility traces
---------------------------------
Fig. 3 (and sec. 3.3, steps 4-7) with an accumulating trace and constant decay
``c = gamma * lambda`` is, for a parameter vector w and eligibility phi_t,

    delta_t = r_t + gamma V_{w_t}(s_{t+1}) - V_{w_t}(s_t)     (step 2; uses w_t)
    e_t     = c e_{t-1} + phi_t,   e_{-1} = 0                  (steps 3-4 and 5)
    w_{t+1} = w_t + alpha delta_t e_t                          (steps 3-4)

Updating e and w densely costs O(size of w) per step. Unrolling,

    w_{t+1} = w_0 + sum_{k<=t} alpha delta_k sum_{j<=k} c^(k-j) phi_j
            = w_0 + sum_{j<=t} phi_j c^-j (S_t - S_{j-1}),
    S_t     = sum_{k<=t} alpha delta_k c^k                     (one scalar)

so with  E_t = sum_{j<=t} phi_j c^-j  and  H_t = sum_{j<=t} phi_j c^-j S_{j-1}
(both sparse sums, touched only where phi_j != 0):

    w_{t+1} = w_0 + S_t E_t - H_t        and the trace itself is e_t = c^t E_t.

Order inside step t (``trace_add`` then ``trace_advance``):

1. read w_t at the entries needed for delta_t and for the actor's choice at
   s_t: w_t = w_0 + S_{t-1} E_{t-1} - H_{t-1} (``trace_read``), O(active);
2. E += phi_t c^-t;  H += phi_t c^-t S_{t-1}  (``trace_add``, still S_{t-1});
3. S_t = S_{t-1} + alpha delta_t c^t;  c^-t <- c^-(t+1)  (``trace_advance``:
   the decay of step 5 is only this change of scale).

A nonzero starting trace e_{-1} is carried by starting E at c e_{-1}; the same
algebra gives w_{t+1} = w_0 + S_t E_t - H_t. That is how ``trace_fold``
renormalises: w_0 <- w_0 + S E - H, E <- c^t E (the decayed trace), H <- 0,
S <- 0, t <- 0. It runs at episode start (with E <- 0: traces reset) and
whenever c^-t exceeds ``FOLD_SCALE`` (every ~66 steps at c = 0.9), which bounds
the cancellation in S E - H to a factor ~1e3 of rounding and keeps c^-t finite.
A fold visits only the "live" entries (E != 0); at a fold, entries whose
decayed trace |c^t E| is below ``prune`` (default 1e-20, 0 keeps all) are
dropped. Such an entry would have changed its weight by less than
alpha * |delta| * 1e-20 / (1 - c) over the rest of the episode (4e-18 for
alpha = 0.1, |delta| = 400, c = 0.9); dropping them keeps a fold's work
proportional to the entries touched in the last few hundred steps, hence
O(log m) per step for the tree. This is the only approximation (``prune = 0``
turns it off; a test checks that the costs do not change); everything else is
exact up to floating-point rounding.

The state of one deferred trace is a tuple of arrays: the parameters w_0
float64[P], E float64[P], H float64[P], live int64[P + 1] (live[p] = 1 when E[p]
may be nonzero; live[P] counts them), live_idx int64[P + 1] (the live entries)
and acc float64[2] = (S, c^-t). The tree actor, whose P = (m - 1) n entries are
touched sparsely, keeps w_0, E, H and live of entry p together in one row of a
"packed" array (``packed_*``: one cache line per entry instead of four); the
arithmetic is the same.
"""
import math

import numpy as np
from numba import njit

from btac_ros.core.envs import puddle_world
from btac_ros.core.envs.puddle_world import (
    GOAL_SUM, NOISE_SD, PENALTY, PUDDLE_RADIUS, PUDDLES, STEP)
from btac_ros.core.fast.jit_cache import key_cache_on_sources

JIT = {'cache': True, 'nogil': True, 'error_model': 'numpy'}
"""numba options of every kernel: cached (keyed on this file and ``puddle_world``'s, see
the end of the module), GIL released, IEEE division (no zero checks)."""
FOLD_SCALE = 1e3
"""Renormalise the deferred traces when c^-t exceeds this."""
DEFAULT_PRUNE = 1e-20
"""Traces below this magnitude are dropped at a fold (0 keeps every entry)."""

# Puddle axes as plain floats: numba freezes these globals into the compiled code.
_P0X0, _P0Y0, _P0X1, _P0Y1 = PUDDLES[0]
_P1X0, _P1Y0, _P1X1, _P1Y1 = PUDDLES[1]


# ---------------------------------------------------------------- environment

# The env's own pure function, compiled: the distance from a point to a puddle's axis.
segment_distance = njit(**JIT)(puddle_world.segment_distance)


def _bounds(x0, y0, x1, y1):
    r = PUDDLE_RADIUS
    return min(x0, x1) - r, max(x0, x1) + r, min(y0, y1) - r, max(y0, y1) + r


# Bounding boxes of the capsules: outside them the depth is exactly 0.
_B0 = _bounds(*PUDDLES[0])
_B1 = _bounds(*PUDDLES[1])


@njit(**JIT)
def _capsule_depth(x, y, x0, y0, x1, y1, box):
    """max(0, PUDDLE_RADIUS - distance to the segment); 0 at once outside the bounding box."""
    if x < box[0] or x > box[1] or y < box[2] or y > box[3]:
        return 0.0
    return max(0.0, PUDDLE_RADIUS - segment_distance(x, y, x0, y0, x1, y1))


@njit(**JIT)
def puddle_depth(x, y):
    """Sum over the two puddles of max(0, PUDDLE_RADIUS - distance to its axis)."""
    return (_capsule_depth(x, y, _P0X0, _P0Y0, _P0X1, _P0Y1, _B0)
            + _capsule_depth(x, y, _P1X0, _P1Y0, _P1X1, _P1Y1, _B1))


@njit(**JIT)
def env_step(x, y, dx, dy, noise_x, noise_y):
    """One move of ``PuddleWorldEnv``: return (x', y', reward, terminated).

    (x', y') = clip((x + dx + noise_x, y + dy + noise_y), 0, 1);
    reward = -1 - PENALTY * puddle_depth(x', y'); terminated = x' + y' >= GOAL_SUM.
    """
    nx = min(1.0, max(0.0, x + dx + noise_x))
    ny = min(1.0, max(0.0, y + dy + noise_y))
    reward = -1.0 - PENALTY * puddle_depth(nx, ny)
    return nx, ny, reward, nx + ny >= GOAL_SUM


@njit(**JIT)
def directions(m):
    """Return (dx[m], dy[m]): action k moves STEP at angle 2*pi*k/m."""
    dx = np.empty(m)
    dy = np.empty(m)
    for k in range(m):
        angle = 2.0 * math.pi * k / m
        dx[k] = STEP * math.cos(angle)
        dy[k] = STEP * math.sin(angle)
    return dx, dy


_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)


@njit(**JIT)
def next_uniform(rng):
    """Return a uniform float in [0, 1) from the splitmix64 generator whose state is rng[0].

    A tiny generator kept inline: numba's ``np.random`` costs ~40 ns a draw here
    (thread-local state lookup), several times the rest of a tree step.
    """
    z = rng[0] + _GOLDEN
    rng[0] = z
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    z = z ^ (z >> _S31)
    return (z >> _S11) * (1.0 / 9007199254740992.0)


@njit(**JIT)
def next_normal_pair(rng):
    """Return two independent standard normals (Marsaglia's polar method)."""
    while True:
        u = 2.0 * next_uniform(rng) - 1.0
        v = 2.0 * next_uniform(rng) - 1.0
        s = u * u + v * v
        if 0.0 < s < 1.0:
            f = math.sqrt(-2.0 * math.log(s) / s)
            return u * f, v * f


@njit(**JIT)
def stream_next(stream, pos, slot):
    """Return stream[pos[slot]] and advance pos[slot] (replay of given random numbers)."""
    i = pos[slot]
    pos[slot] = i + 1
    return stream[i]


@njit(**JIT)
def noisy_step(x, y, dx, dy, rng, z_env, pos, replay):
    """One env move with its Gaussian noise, replayed from ``z_env`` or drawn from ``rng``."""
    if replay:
        z_x = stream_next(z_env, pos, 2)
        z_y = stream_next(z_env, pos, 2)
    else:
        z_x, z_y = next_normal_pair(rng)
    return env_step(x, y, dx, dy, NOISE_SD * z_x, NOISE_SD * z_y)


@njit(**JIT)
def env_reset(rng, u_env, pos):
    """Uniform start over the non-goal states by rejection sampling (x then y)."""
    while True:
        if u_env.size > 0:
            x = stream_next(u_env, pos, 1)
            y = stream_next(u_env, pos, 1)
        else:
            x = next_uniform(rng)
            y = next_uniform(rng)
        if x + y < GOAL_SUM:
            return x, y


# ------------------------------------------------------------------ features

@njit(**JIT)
def tile_active(x, y, grids, offsets, values, idx, val):
    """Sparse tile features of (x, y) in [0, 1]^2, as ``TileCoder.active``.

    Grid g (k tiles per side): i = min(int(u * k), k - 1) per coordinate,
    idx[g] = offsets[g] + i_x + k * i_y, val[g] = values[g] = k^2 / n_features.
    """
    for g in range(grids.size):
        k = grids[g]
        ix = min(int(x * k), k - 1)
        iy = min(int(y * k), k - 1)
        idx[g] = offsets[g] + ix + k * iy
        val[g] = values[g]


# ------------------------------------------------------- deferred traces

# Indices into parameter arrays are cast to np.uint64 in the hot loops: numba then
# skips its negative-index wrap-around, which otherwise blocks vectorisation
# (a 4x difference on the m-row loops).


@njit(**JIT)
def trace_read(w0, E, H, acc, p):
    """Return parameter p as it is now: w_t = w_0 + S_{t-1} E_{t-1} - H_{t-1}."""
    return w0[p] + acc[0] * E[p] - H[p]


@njit(**JIT)
def mark_live(live, live_idx, p):
    """List entry p as live (branch-free, so numba inlines it): live[p] = 1, live[-1] counts."""
    n_live = live[-1]
    live_idx[n_live] = p
    live[-1] = n_live + 1 - live[p]
    live[p] = 1


@njit(**JIT)
def trace_accumulate(E, H, acc, p, phi):
    """Accumulate eligibility phi_t at entry p: E += phi c^-t, H += phi c^-t S_{t-1}."""
    g = phi * acc[1]
    E[p] += g
    H[p] += g * acc[0]


@njit(**JIT)
def trace_add(E, H, live, live_idx, acc, p, phi):
    """``trace_accumulate`` and ``mark_live`` for entry p."""
    trace_accumulate(E, H, acc, p, phi)
    mark_live(live, live_idx, p)


@njit(**JIT)
def trace_advance(acc, alpha_delta, inv_c):
    """S_t = S_{t-1} + alpha delta_t c^t, then t <- t + 1 (the decay of Fig. 3, step 5)."""
    acc[0] += alpha_delta / acc[1]
    acc[1] *= inv_c


@njit(**JIT)
def trace_fold(w0, E, H, live, live_idx, acc, keep, prune):
    """Renormalise: w_0 += S E - H; E <- c^t E (or 0 unless ``keep``); H, S <- 0; t <- 0.

    Visits the live entries only; with ``keep``, drops those with |c^t E| <= prune.
    """
    s = acc[0]
    c_t = 1.0 / acc[1]
    kept = 0
    for q in range(live[-1]):
        p = live_idx[q]
        w0[p] += s * E[p] - H[p]
        H[p] = 0.0
        e = E[p] * c_t
        if keep and abs(e) > prune:
            E[p] = e
            live_idx[kept] = p
            kept += 1
        else:
            E[p] = 0.0
            live[p] = 0
    live[-1] = kept
    acc[0] = 0.0
    acc[1] = 1.0


@njit(**JIT)
def trace_fold_columns(w0, E, H, col_live, col_idx, m, acc, keep, prune):
    """``trace_fold`` for a feature-major n x m matrix whose live entries are whole features.

    The flat softmax actor touches every row at the active features, so it
    lists the features (blocks of m entries) instead of the entries. A feature
    is dropped when its decayed trace is <= prune in every row.
    """
    s = acc[0]
    c_t = 1.0 / acc[1]
    kept = 0
    for q in range(col_live[-1]):
        i = col_idx[q]
        largest = 0.0
        for p in range(i * m, (i + 1) * m):
            w0[p] += s * E[p] - H[p]
            H[p] = 0.0
            E[p] = E[p] * c_t if keep else 0.0
            largest = max(largest, abs(E[p]))
        if keep and largest > prune:
            col_idx[kept] = i
            kept += 1
        else:
            E[i * m:(i + 1) * m] = 0.0
            col_live[i] = 0
    col_live[-1] = kept
    acc[0] = 0.0
    acc[1] = 1.0


@njit(**JIT)
def row_values(out, w0, E, H, acc, idx, val):
    """Return in out[k] = sum_i x_i w_t[i, k] for every row k of a feature-major w (n x m).

    w_t = w_0 + S E - H read as in ``trace_read``; feature-major storage makes the
    inner loop over k contiguous (the flat actor, Q-learning and SARSA read all m
    rows at the 7 active features every step).
    """
    m = np.uint64(out.size)
    s = acc[0]
    out[:] = 0.0
    for i in range(idx.size):
        base = np.uint64(idx[i]) * m
        v = val[i]
        for k in range(m):
            p = base + k
            out[k] += (w0[p] + s * E[p] - H[p]) * v


@njit(**JIT)
def accumulate_rows(E, H, acc, idx, val, coef):
    """``trace_accumulate`` of phi[i, k] = coef[k] x_i for every row k (feature-major)."""
    m = np.uint64(coef.size)
    s = acc[0]
    scale = acc[1]
    for i in range(idx.size):
        base = np.uint64(idx[i]) * m
        v = val[i]
        for k in range(m):
            g = coef[k] * v * scale
            E[base + k] += g
            H[base + k] += g * s


# ------------------------------------------- packed traces (the tree actor)
#
# The tree actor has (m - 1) x n parameters (1023 x 140 at m = 1024, several MB with
# its traces) but touches only ~7 log2(m) of them a step, scattered. With w_0, E, H
# and the live flag of entry p in one row T[p] = (w_0, E, H, live), reading or
# updating an entry, and a fold visiting it, load one cache line instead of four
# (one per array). Same arithmetic as ``trace_read``, ``trace_add``, ``trace_fold``.


@njit(**JIT)
def new_packed_trace(w0):
    """Return (T float64[P, 4] with T[:, 0] = w0, live_idx int64[P + 1], n_live int64[1])."""
    T = np.zeros((w0.size, 4))
    T[:, 0] = w0
    return T, np.empty(w0.size + 1, np.int64), np.zeros(1, np.int64)


@njit(**JIT)
def packed_read(T, acc, p):
    """``trace_read`` of row p: w_t = w_0 + S_{t-1} E_{t-1} - H_{t-1}."""
    return T[p, 0] + acc[0] * T[p, 1] - T[p, 2]


@njit(**JIT)
def packed_add(T, live_idx, n_live, acc, p, phi):
    """``trace_add`` of row p: E += phi c^-t, H += phi c^-t S_{t-1}; list p as live."""
    g = phi * acc[1]
    T[p, 1] += g
    T[p, 2] += g * acc[0]
    k = n_live[0]
    live_idx[k] = p
    n_live[0] = k + 1 - np.int64(T[p, 3])
    T[p, 3] = 1.0


@njit(**JIT)
def packed_fold(T, live_idx, n_live, acc, keep, prune):
    """``trace_fold`` of the live rows: w_0 += S E - H; E <- c^t E (or 0); H, S <- 0; t <- 0."""
    s = acc[0]
    c_t = 1.0 / acc[1]
    kept = 0
    for q in range(n_live[0]):
        p = np.uint64(live_idx[q])
        T[p, 0] += s * T[p, 1] - T[p, 2]
        T[p, 2] = 0.0
        e = T[p, 1] * c_t
        if keep and abs(e) > prune:
            T[p, 1] = e
            live_idx[kept] = p
            kept += 1
        else:
            T[p, 1] = 0.0
            T[p, 3] = 0.0
    n_live[0] = kept
    acc[0] = 0.0
    acc[1] = 1.0


@njit(**JIT)
def new_trace(size):
    """Return empty trace state (E, H, live, live_idx, acc) for ``size`` parameters."""
    return (np.zeros(size), np.zeros(size), np.zeros(size + 1, np.int64),
            np.empty(size + 1, np.int64), np.array([0.0, 1.0]))


@njit(**JIT)
def tree_depth(children):
    """Return the number of nodes on the longest root-to-leaf path from node 0."""
    depth = np.zeros(children.shape[0], np.int64)
    depth[0] = 1
    deepest = 1
    # Children are numbered after their parents (breadth-first), so one pass works.
    for j in range(children.shape[0]):
        for y in range(2):
            c = children[j, y]
            if c >= 0:
                depth[c] = depth[j] + 1
                deepest = max(deepest, depth[c])
    return deepest


@njit(**JIT)
def sigmoid(z):
    """Return f = 1 / (1 + exp(-z)) without overflow (eq. 8; as ``tree_policy.sigmoid``)."""
    if z >= 0.0:
        return 1.0 / (1.0 + math.exp(-z))
    e = math.exp(z)
    return e / (1.0 + e)


@njit(**JIT)
def _critic_value(w, Ev, Hv, accv, idx, val):
    """V(s) = sum_i w_i x_i over the active features (eq. 7)."""
    v = 0.0
    for i in range(idx.size):
        v += trace_read(w, Ev, Hv, accv, np.uint64(idx[i])) * val[i]
    return v


# ----------------------------------------------------------------- learners

@njit(**JIT)
def run_actor_critic(tree, m, children, seed, n_trials, gamma, alpha_v, alpha_pi,
                     lambda_v, lambda_pi, max_steps, prune, grids, offsets, values,
                     w, theta, costs, u_agent, u_env, z_env):
    """One run of the actor-critic of Fig. 3 with a tree (eq. 8-9) or flat (eq. 10) actor.

    ``tree``: ``theta`` is (m - 1) x n flattened and the policy walks
    ``children`` from node 0 (``TreeStructure.children``: children[j, y] >= 0 is
    a node, < 0 the action -1 - children[j, y]): at node j,
    f_j = sigmoid(theta_j . x), branch y_j = 1 when u < f_j, eligibility
    (y_j - f_j) x on the path only (eq. 9). Like ``BinaryTreePolicy.sample``,
    a decision takes as many uniforms as the tree is deep, whatever the path.
    Otherwise ``theta`` is m x n stored feature-major (theta[i, k] at i * m + k),
    pi = softmax(theta . x) (eq. 10),
    a = number of k with cumsum(pi)_k <= u (capped at m - 1; as
    ``SoftmaxPolicy.sample``), eligibility (1[j = a] - pi_j) x for every row j.
    Critic TD(lambda_v) on V = w . x (eq. 7); V(terminal) = 0; a truncated
    episode (``max_steps``) bootstraps on V(s'). Returns the number of steps.
    """
    rng = np.array([seed], np.uint64)
    replay = u_agent.size > 0
    pos = np.zeros(3, np.int64)
    n = w.size
    dx, dy = directions(m)
    n_act = grids.size
    idx = np.empty(n_act, np.int64)
    val = np.empty(n_act)
    idx2 = np.empty(n_act, np.int64)
    val2 = np.empty(n_act)
    Ev, Hv, livev, lidxv, accv = new_trace(w.size)
    # Actor: the tree's packed rows (theta is copied in, and back at the end), or the
    # flat actor's feature-major E and H, whose live entries are listed by column
    # (feature).
    T, lidxp, n_livep = new_packed_trace(theta if tree else theta[:0])
    Ep, Hp, _, _, accp = new_trace(0 if tree else theta.size)
    col_live = np.zeros(n + 1, np.int64)
    col_idx = np.empty(n + 1, np.int64)
    inv_cv = 1.0 / (gamma * lambda_v)
    inv_cp = 1.0 / (gamma * lambda_pi)
    depth = tree_depth(children) if tree else 1
    path = np.empty(depth, np.int64)
    coef = np.empty(depth)
    pi = np.empty(m)
    coef_flat = np.empty(m)
    total = 0
    for trial in range(n_trials):
        trace_fold(w, Ev, Hv, livev, lidxv, accv, False, prune)
        if tree:
            packed_fold(T, lidxp, n_livep, accp, False, prune)
        else:
            trace_fold_columns(theta, Ep, Hp, col_live, col_idx, m, accp, False, prune)
        x, y = env_reset(rng, u_env, pos)
        tile_active(x, y, grids, offsets, values, idx, val)
        cost = 0.0
        t = 0
        while True:
            # Fig. 3 (1) / sec. 3.3 (3): choose a_t with theta_t; remember e_pi(t).
            n_path = 0
            if tree:
                j = 0
                while True:
                    z = 0.0
                    for i in range(n_act):
                        z += packed_read(T, accp, np.uint64(j * n + idx[i])) * val[i]
                    f = sigmoid(z)
                    u = stream_next(u_agent, pos, 0) if replay else next_uniform(rng)
                    y_j = 1.0 if u < f else 0.0
                    path[n_path] = j
                    coef[n_path] = y_j - f
                    n_path += 1
                    nxt = children[j, 1] if y_j == 1.0 else children[j, 0]
                    if nxt < 0:
                        a = -1 - nxt
                        break
                    j = nxt
                for _ in range(n_path, depth):  # the uniforms a shorter path leaves unused
                    if replay:
                        stream_next(u_agent, pos, 0)
                    else:
                        next_uniform(rng)
            else:
                row_values(pi, theta, Ep, Hp, accp, idx, val)
                zmax = pi.max()
                total_p = 0.0
                for k in range(m):
                    pi[k] = math.exp(pi[k] - zmax)
                    total_p += pi[k]
                for k in range(m):
                    pi[k] /= total_p
                u = stream_next(u_agent, pos, 0) if replay else next_uniform(rng)
                a = m - 1
                cdf = 0.0
                for k in range(m):
                    cdf += pi[k]
                    if u < cdf:
                        a = k
                        break
            # Environment step.
            x2, y2, r, terminated = noisy_step(x, y, dx[a], dy[a], rng, z_env, pos, replay)
            t += 1
            cost -= r
            truncated = (not terminated) and t >= max_steps
            tile_active(x2, y2, grids, offsets, values, idx2, val2)
            # Fig. 3 (2): TD error with w_t on both states.
            v_next = 0.0 if terminated else _critic_value(w, Ev, Hv, accv, idx2, val2)
            delta = r + gamma * v_next - _critic_value(w, Ev, Hv, accv, idx, val)
            # Fig. 3 (3) and (5): critic, e_v(t) = x(t).
            for i in range(n_act):
                trace_add(Ev, Hv, livev, lidxv, accv, np.uint64(idx[i]), val[i])
            trace_advance(accv, alpha_v * delta, inv_cv)
            # Fig. 3 (4) and (5): actor.
            if tree:
                for q in range(n_path):
                    base = path[q] * n
                    for i in range(n_act):
                        packed_add(T, lidxp, n_livep, accp, np.uint64(base + idx[i]),
                                   coef[q] * val[i])
            else:
                for i in range(n_act):
                    mark_live(col_live, col_idx, idx[i])
                for k in range(m):
                    coef_flat[k] = (1.0 if k == a else 0.0) - pi[k]
                accumulate_rows(Ep, Hp, accp, idx, val, coef_flat)
            trace_advance(accp, alpha_pi * delta, inv_cp)
            if terminated or truncated:
                break
            if accv[1] > FOLD_SCALE:
                trace_fold(w, Ev, Hv, livev, lidxv, accv, True, prune)
            if accp[1] > FOLD_SCALE:
                if tree:
                    packed_fold(T, lidxp, n_livep, accp, True, prune)
                else:
                    trace_fold_columns(theta, Ep, Hp, col_live, col_idx, m, accp, True, prune)
            x, y = x2, y2
            idx, idx2 = idx2, idx
            val, val2 = val2, val
        costs[trial] = cost
        total += t
    trace_fold(w, Ev, Hv, livev, lidxv, accv, False, prune)
    if tree:
        packed_fold(T, lidxp, n_livep, accp, False, prune)
        theta[:] = T[:, 0]
    else:
        trace_fold_columns(theta, Ep, Hp, col_live, col_idx, m, accp, False, prune)
    return total


@njit(**JIT)
def epsilon_greedy(q, epsilon, rng, u_agent, pos, replay):
    """Epsilon-greedy on q (as ``q_learning.epsilon_greedy``), one uniform per decision.

    u < epsilon: a uniform action int(u' * m) (a second uniform u'); otherwise
    argmax q, ties broken by int(u' * number of ties) only when there are ties.
    """
    m = q.size
    u = stream_next(u_agent, pos, 0) if replay else next_uniform(rng)
    if u < epsilon:
        u = stream_next(u_agent, pos, 0) if replay else next_uniform(rng)
        return int(u * m)
    best = q[0]
    first = 0
    n_best = 1
    for k in range(1, m):
        if q[k] > best:
            best = q[k]
            first = k
            n_best = 1
        elif q[k] == best:
            n_best += 1
    if n_best == 1:
        return first
    u = stream_next(u_agent, pos, 0) if replay else next_uniform(rng)
    pick = int(u * n_best)
    for k in range(m):
        if q[k] == best:
            if pick == 0:
                return k
            pick -= 1
    return m - 1


@njit(**JIT)
def run_q_learning(m, seed, n_trials, gamma, alpha, epsilon, max_steps, grids, offsets,
                   values, w, costs, u_agent, u_env, z_env):
    """One run of epsilon-greedy Q-learning (sec. 3.5) with Q(s, a) = w_a . x.

    delta = r + gamma max_a Q(s', a) - Q(s, a_t) (max term 0 if terminal);
    w_{a_t i} += alpha delta x_i. No traces, so no deferral: ``w`` (m x n,
    stored feature-major: w[a, i] at i * m + a) is updated in place. After the
    update only entry a_t of Q(s', .) changes, so only it is recomputed for the
    next choice.
    """
    rng = np.array([seed], np.uint64)
    replay = u_agent.size > 0
    pos = np.zeros(3, np.int64)
    dx, dy = directions(m)
    n_act = grids.size
    idx = np.empty(n_act, np.int64)
    val = np.empty(n_act)
    idx2 = np.empty(n_act, np.int64)
    val2 = np.empty(n_act)
    q = np.empty(m)
    no_trace = np.zeros(w.size)
    acc0 = np.array([0.0, 1.0])
    total = 0
    for trial in range(n_trials):
        x, y = env_reset(rng, u_env, pos)
        tile_active(x, y, grids, offsets, values, idx, val)
        row_values(q, w, no_trace, no_trace, acc0, idx, val)
        cost = 0.0
        t = 0
        while True:
            a = epsilon_greedy(q, epsilon, rng, u_agent, pos, replay)
            q_sa = q[a]
            x2, y2, r, terminated = noisy_step(x, y, dx[a], dy[a], rng, z_env, pos, replay)
            t += 1
            cost -= r
            truncated = (not terminated) and t >= max_steps
            tile_active(x2, y2, grids, offsets, values, idx2, val2)
            row_values(q, w, no_trace, no_trace, acc0, idx2, val2)
            q_next = 0.0 if terminated else q.max()
            delta = r + gamma * q_next - q_sa
            for i in range(n_act):
                w[np.uint64(idx[i] * m + a)] += alpha * delta * val[i]
            if terminated or truncated:
                break
            z = 0.0
            for i in range(n_act):
                z += w[np.uint64(idx2[i] * m + a)] * val2[i]
            q[a] = z
            x, y = x2, y2
            idx, idx2 = idx2, idx
            val, val2 = val2, val
        costs[trial] = cost
        total += t
    return total


@njit(**JIT)
def run_sarsa(m, seed, n_trials, gamma, alpha, epsilon, lambda_, max_steps, prune, grids,
              offsets, values, w, costs, u_agent, u_env, z_env):
    """One run of epsilon-greedy SARSA(lambda) (sec. 3.5) with deferred traces.

    a_{t+1} is chosen from Q_{w_t}(s_{t+1}, .) before the update (none if s_{t+1}
    is terminal); delta = r + gamma Q_{w_t}(s_{t+1}, a_{t+1}) - Q_{w_t}(s_t, a_t);
    e_{a_t} += x_t; w += alpha delta e; e *= gamma lambda, the trace deferred as
    in the module docstring (phi_t = x_t on row a_t). ``w`` is m x n stored
    feature-major (w[a, i] at i * m + a).
    """
    rng = np.array([seed], np.uint64)
    replay = u_agent.size > 0
    pos = np.zeros(3, np.int64)
    dx, dy = directions(m)
    n_act = grids.size
    idx = np.empty(n_act, np.int64)
    val = np.empty(n_act)
    idx2 = np.empty(n_act, np.int64)
    val2 = np.empty(n_act)
    q = np.empty(m)
    E, H, live, live_idx, acc = new_trace(w.size)
    inv_c = 1.0 / (gamma * lambda_)
    total = 0
    for trial in range(n_trials):
        trace_fold(w, E, H, live, live_idx, acc, False, prune)
        x, y = env_reset(rng, u_env, pos)
        tile_active(x, y, grids, offsets, values, idx, val)
        row_values(q, w, E, H, acc, idx, val)
        a = epsilon_greedy(q, epsilon, rng, u_agent, pos, replay)
        cost = 0.0
        t = 0
        while True:
            q_sa = 0.0
            for i in range(n_act):
                q_sa += trace_read(w, E, H, acc, np.uint64(idx[i] * m + a)) * val[i]
            x2, y2, r, terminated = noisy_step(x, y, dx[a], dy[a], rng, z_env, pos, replay)
            t += 1
            cost -= r
            truncated = (not terminated) and t >= max_steps
            tile_active(x2, y2, grids, offsets, values, idx2, val2)
            q_next = 0.0
            a2 = 0
            if not terminated:
                row_values(q, w, E, H, acc, idx2, val2)
                a2 = epsilon_greedy(q, epsilon, rng, u_agent, pos, replay)
                q_next = q[a2]
            delta = r + gamma * q_next - q_sa
            for i in range(n_act):
                trace_add(E, H, live, live_idx, acc, np.uint64(idx[i] * m + a), val[i])
            trace_advance(acc, alpha * delta, inv_c)
            if terminated or truncated:
                break
            if acc[1] > FOLD_SCALE:
                trace_fold(w, E, H, live, live_idx, acc, True, prune)
            x, y = x2, y2
            a = a2
            idx, idx2 = idx2, idx
            val, val2 = val2, val
        costs[trial] = cost
        total += t
    trace_fold(w, E, H, live, live_idx, acc, False, prune)
    return total


# The kernels freeze puddle_world's constants: a change there must recompile them too.
SOURCE_STAMP = key_cache_on_sources(globals(), puddle_world)
"""SHA-256 of this file and ``puddle_world.py``: the numba cache stamp of every kernel."""
