"""Numba kernels for the puddle-world experiment (sec. 4): env, random numbers, tiles, learners.

Each ``run_*`` function runs one independent learning run (fresh zero parameters,
``costs.size`` episodes) entirely in compiled code and writes the cost of every
episode (sum of -reward, positive) into ``costs``: ``run_btac`` (actor-critic with
the binary-tree actor, sec. 3.3), ``run_flat_ac`` (with the Boltzmann actor, sec. 3.5),
``run_q_learning`` and ``run_sarsa`` (sec. 3.5). They reproduce the readable reference
learners of ``btac_ros.core`` (``actor_critic``, ``tree_policy``, ``softmax_policy``,
``q_learning``, ``sarsa``) and ``PuddleWorldEnv`` step for step;
``test/test_puddle_kernels.py`` checks that. The learners are made of small helpers
named after the reference's functions and the steps of sec. 3.3; numba inlines them.
The actor-critic's traces are deferred (``btac_ros.puddle.traces``).

The env's own functions (``move``, ``is_goal``, ``action_direction``,
``segment_distance``) and the tree's ``sigmoid`` are compiled here, not copied.
``puddle_depth`` is the kernels' own: the same sum as the env's, with a bounding-box
test first (outside a capsule's box the depth is exactly 0).

Random numbers
--------------
A run's ``Draws`` come from a splitmix64 generator whose 64-bit state starts at the
run's seed, so a run depends only on its seed (not on the thread or process it runs
on); move noise then comes from Marsaglia's polar method. With non-empty
``u_agent``/``u_env``/``z_env`` streams ("replay") the kernels consume those instead,
in the reference's order: ``u_agent`` for every uniform the learner draws, ``u_env``
for start states (pairs x, y), ``z_env`` for standard-normal move noise (pairs x, y).
The equivalence tests feed the same streams to the reference classes.

Speed
-----
numba counts references to arrays: taking an array out of a tuple (``Draws``,
``Tiles``) costs an atomic increment and decrement, which it removes only when both
end up in the same compiled function. The learners therefore take ``Draws`` and
``Tiles`` apart once, before the episode loop, and hand the arrays to the helpers
called per step (``move_noise`` is not inlined). For the same reason the tree walk of
sec. 3.3 step (3) is written out in ``run_btac`` on the helper ``node_prob`` (as one helper
of its own it nearly doubled the cost of a step at m = 4), and so are a few small pieces
the A/B runs of ``benchmarks/bench_puddle.py`` found slower as calls.
"""
import math
from typing import NamedTuple

import numpy as np
from numba import njit

from btac_ros.core import tree_policy
from btac_ros.puddle import env, traces
from btac_ros.puddle.env import NOISE_SD, PENALTY, PUDDLE_RADIUS, PUDDLES
from btac_ros.puddle.jit_cache import key_cache_on_sources
from btac_ros.puddle.traces import (
    accumulate_rows, FOLD_SCALE, JIT, mark_live, new_column_trace, new_packed_trace,
    new_scale, new_trace, packed_add, packed_fold, packed_read, row_values, trace_add,
    trace_advance, trace_fold, trace_fold_columns, trace_read)

_EMPTY = np.empty(0)


class Tiles(NamedTuple):
    """The tile coder as arrays (``TileCoder.grids``, ``offsets``, ``values``)."""

    grids: np.ndarray
    offsets: np.ndarray
    values: np.ndarray


class Draws(NamedTuple):
    """Where a run's random numbers come from: the generator, or replayed streams.

    ``rng`` uint64[1] is the splitmix64 state; ``pos`` int64[3] the read positions in
    ``u_agent``, ``u_env`` and ``z_env`` (empty streams: draw from ``rng``).
    """

    rng: np.ndarray
    u_agent: np.ndarray
    u_env: np.ndarray
    z_env: np.ndarray
    pos: np.ndarray


class ActorCriticRates(NamedTuple):
    """gamma, alpha_v, alpha_pi, lambda_v, lambda_pi of the actor-critic (sec. 4)."""

    gamma: float
    alpha_v: float
    alpha_pi: float
    lambda_v: float
    lambda_pi: float


def tiles_of(coder):
    """Return the ``Tiles`` of a ``TileCoder``."""
    return Tiles(np.array(coder.grids, dtype=np.int64), np.array(coder.offsets, dtype=np.int64),
                 np.array(coder.values, dtype=np.float64))


def new_draws(seed, u_agent=_EMPTY, u_env=_EMPTY, z_env=_EMPTY):
    """Return the ``Draws`` of one run: generator state ``seed`` (np.uint64), or the streams."""
    return Draws(np.array([seed], np.uint64), u_agent, u_env, z_env, np.zeros(3, np.int64))


# ---------------------------------------------------------------- environment

# The env's own pure functions and the tree's sigmoid (eq. 8), compiled.
segment_distance = njit(**JIT)(env.segment_distance)
move = njit(**JIT)(env.move)
is_goal = njit(**JIT)(env.is_goal)
action_direction = njit(**JIT)(env.action_direction)
sigmoid = njit(**JIT)(tree_policy.sigmoid)

# Puddle axes as plain floats: numba freezes these globals into the compiled code.
_P0X0, _P0Y0, _P0X1, _P0Y1 = PUDDLES[0]
_P1X0, _P1Y0, _P1X1, _P1Y1 = PUDDLES[1]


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

    (x', y') = move(...) (clipped to [0, 1]^2); reward = -1 - PENALTY * puddle_depth(x', y');
    terminated = is_goal(x', y').
    """
    nx, ny = move(x, y, dx, dy, noise_x, noise_y)
    reward = -1.0 - PENALTY * puddle_depth(nx, ny)
    return nx, ny, reward, is_goal(nx, ny)


@njit(**JIT)
def directions(m):
    """Return (dx[m], dy[m]) with (dx[k], dy[k]) = action_direction(k, m)."""
    dx = np.empty(m)
    dy = np.empty(m)
    for k in range(m):
        dx[k], dy[k] = action_direction(k, m)
    return dx, dy


# ------------------------------------------------------------ random numbers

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
def agent_uniform(rng, u_agent, pos, replay):
    """Return the learner's next uniform: replayed from ``u_agent`` or drawn from ``rng``."""
    return stream_next(u_agent, pos, 0) if replay else next_uniform(rng)


@njit(**JIT)
def move_noise(rng, z_env, pos, replay):
    """Return the move noise (x, y), N(0, NOISE_SD^2) each: replayed from ``z_env`` or drawn."""
    if replay:
        z_x = stream_next(z_env, pos, 2)
        z_y = stream_next(z_env, pos, 2)
    else:
        z_x, z_y = next_normal_pair(rng)
    return NOISE_SD * z_x, NOISE_SD * z_y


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
        if not is_goal(x, y):
            return x, y


# ------------------------------------------------------------------ features

@njit(**JIT)
def tile_active(x, y, grids, offsets, values, idx, val):
    """Sparse tile features of (x, y) in [0, 1]^2, as ``TileCoder.active`` (``Tiles`` arrays).

    Grid g (k tiles per side): i = min(int(u * k), k - 1) per coordinate,
    idx[g] = offsets[g] + i_x + k * i_y, val[g] = values[g] = k^2 / n_features.
    """
    for g in range(grids.size):
        k = grids[g]
        ix = min(int(x * k), k - 1)
        iy = min(int(y * k), k - 1)
        idx[g] = offsets[g] + ix + k * iy
        val[g] = values[g]


# -------------------------------------------------- critic (eq. 3, 7; Fig. 3)

@njit(**JIT)
def critic_value(critic, sc, idx, val):
    """V(s) = sum_i w_i x_i over the active features, eq. (7) (``LinearCritic.value_sparse``)."""
    v = 0.0
    for i in range(idx.size):
        v += trace_read(critic, sc, np.uint64(idx[i])) * val[i]
    return v


@njit(**JIT)
def td_error(r, v, v_next, gamma):
    """Return delta = r + gamma V(s_{t+1}) - V(s_t), eq. (3), sec. 3.3 step (4) (``td_error``)."""
    return r + gamma * v_next - v


@njit(**JIT)
def critic_update(critic, sc, idx, val, alpha_v, delta, inv_c):
    """Sec. 3.3 steps (5) and (7) (``LinearCritic.update``); return the new scale.

    e_v <- x(t) + e_v;  w <- w + alpha_v delta e_v;  e_v <- gamma lambda_v e_v (deferred).
    """
    for i in range(idx.size):
        trace_add(critic, sc, np.uint64(idx[i]), val[i])
    return trace_advance(sc, alpha_v * delta, inv_c)


# ------------------------------------------------ tree actor (eq. 8-9, sec. 3.3)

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
def node_prob(actor, sc, j, n, idx, val):
    """f_j = sigmoid(sum_i theta_ji x_i(t)), eq. (8), sec. 3.3 step (3b)."""
    z = 0.0
    for i in range(idx.size):
        z += packed_read(actor, sc, np.uint64(j * n + idx[i])) * val[i]
    return sigmoid(z)


@njit(**JIT)
def tree_actor_update(actor, sc, path, coef, n_path, n, idx, val, alpha_pi, delta, inv_c):
    """Sec. 3.3 steps (6) and (7) with eq. (9) (``accumulate_actor_trace``); return the scale.

    e_pi_ji <- (y_j - f_j) x_i(t) + e_pi_ji on the path; theta <- theta + alpha_pi delta
    e_pi; e_pi <- gamma lambda_pi e_pi (deferred).
    """
    for q in range(n_path):
        base = path[q] * n
        for i in range(idx.size):
            packed_add(actor, sc, np.uint64(base + idx[i]), coef[q] * val[i])
    return trace_advance(sc, alpha_pi * delta, inv_c)


# ---------------------------------------------- flat (Boltzmann) actor (sec. 3.5)

@njit(**JIT)
def softmax_sample(pi, u):
    """Return the number of k with cumsum(pi)_k <= u, capped at m - 1 (``sample_sparse``)."""
    a = pi.size - 1
    cdf = 0.0
    for k in range(pi.size):
        cdf += pi[k]
        if u < cdf:
            a = k
            break
    return a


@njit(**JIT)
def flat_actor_update(actor, sc, pi, a, coef, idx, val, alpha_pi, delta, inv_c):
    """Sec. 3.3 steps (6) and (7) with the eligibility of sec. 3.5; return the new scale.

    coef_j = 1[j = a] - Pr(a_j|s) (``SoftmaxPolicy.eligibility_from_probs``);
    e_pi_ji <- coef_j x_i(t) + e_pi_ji for every row j; theta <- theta + alpha_pi delta
    e_pi; e_pi <- gamma lambda_pi e_pi (deferred; the live lists hold features).
    """
    for i in range(idx.size):
        mark_live(actor.live, actor.live_idx, idx[i])
    for k in range(pi.size):
        coef[k] = (1.0 if k == a else 0.0) - pi[k]
    accumulate_rows(actor, sc, idx, val, coef)
    return trace_advance(sc, alpha_pi * delta, inv_c)


# ----------------------------------------------------------------- learners

@njit(**JIT)
def run_btac(children, rates, max_steps, prune, tiles, d, w, theta, costs):
    """One run of the actor-critic with the binary-tree actor (sec. 3.3, Fig. 3, eq. 8-9).

    ``children`` is ``TreeStructure.children`` of one tree over m actions (m - 1 nodes):
    at node j, branch y_j = 1 when u < f_j; children[j, y_j] >= 0 is the next node,
    < 0 the action -1 - children[j, y_j]. Like ``BinaryTreePolicy.sample_sparse``, a
    decision takes as many uniforms as the tree is deep, whatever the path. ``theta``
    is (m - 1) x n flattened, ``w`` the n critic weights (both updated in place).
    Critic TD(lambda_v) on V = w . x (eq. 7); V(terminal) = 0; a truncated episode
    (``max_steps``) bootstraps on V(s'). Returns the number of steps.
    """
    rng, u_agent, u_env, z_env, pos = d
    replay = u_agent.size > 0
    grids, offsets, values = tiles
    m = children.shape[0] + 1
    n = w.size
    dx, dy = directions(m)
    idx, val = np.empty(grids.size, np.int64), np.empty(grids.size)
    idx2, val2 = np.empty(grids.size, np.int64), np.empty(grids.size)
    # (1) Initialize: the critic's w and the actor's theta with their traces (the actor
    # in packed rows: theta is copied in, and back at the end).
    critic, sc_v = new_trace(w), new_scale()
    actor, sc_pi = new_packed_trace(theta), new_scale()
    inv_cv = 1.0 / (rates.gamma * rates.lambda_v)
    inv_cp = 1.0 / (rates.gamma * rates.lambda_pi)
    depth = tree_depth(children)
    path = np.empty(depth, np.int64)
    coef = np.empty(depth)
    total = 0
    for trial in range(costs.size):
        sc_v = trace_fold(critic, sc_v, False, prune)      # traces reset at an episode's start
        sc_pi = packed_fold(actor, sc_pi, False, prune)
        x, y = env_reset(rng, u_env, pos)
        tile_active(x, y, grids, offsets, values, idx, val)  # (2) x(t)
        cost = 0.0
        t = 0
        while True:
            # (3) (a)-(d): walk from the root; (e): path[q] = j, coef[q] = y_j - f_j (eq. 9).
            # The uniforms are ``agent_uniform`` written out: called, it adds ~15 % to a step.
            n_path = 0
            j = 0
            while True:
                f_j = node_prob(actor, sc_pi, j, n, idx, val)
                u = stream_next(u_agent, pos, 0) if replay else next_uniform(rng)
                y_j = 1.0 if u < f_j else 0.0
                path[n_path] = j
                coef[n_path] = y_j - f_j
                n_path += 1
                child = children[j, 1] if y_j == 1.0 else children[j, 0]
                if child < 0:
                    a = -1 - child
                    break
                j = child
            for _ in range(n_path, depth):  # the uniforms a shorter path leaves unused
                u = stream_next(u_agent, pos, 0) if replay else next_uniform(rng)
            x2, y2, r, terminated = env_step(x, y, dx[a], dy[a],
                                             *move_noise(rng, z_env, pos, replay))
            t += 1
            cost -= r
            truncated = (not terminated) and t >= max_steps
            tile_active(x2, y2, grids, offsets, values, idx2, val2)
            # (4) TD error with w_t on both states.
            v_next = 0.0 if terminated else critic_value(critic, sc_v, idx2, val2)
            delta = td_error(r, critic_value(critic, sc_v, idx, val), v_next, rates.gamma)
            sc_v = critic_update(critic, sc_v, idx, val, rates.alpha_v, delta, inv_cv)  # (5)
            sc_pi = tree_actor_update(actor, sc_pi, path, coef, n_path, n, idx, val,
                                      rates.alpha_pi, delta, inv_cp)                   # (6)
            if terminated or truncated:
                break
            if sc_v.c_neg_t > FOLD_SCALE:
                sc_v = trace_fold(critic, sc_v, True, prune)
            if sc_pi.c_neg_t > FOLD_SCALE:
                sc_pi = packed_fold(actor, sc_pi, True, prune)
            x, y = x2, y2                                  # (8) t <- t + 1
            idx, idx2 = idx2, idx
            val, val2 = val2, val
        costs[trial] = cost
        total += t
    trace_fold(critic, sc_v, False, prune)
    packed_fold(actor, sc_pi, False, prune)
    theta[:] = actor.T[:, 0]
    return total


@njit(**JIT)
def run_flat_ac(m, rates, max_steps, prune, tiles, d, w, theta, costs):
    """One run of the actor-critic with the flat Boltzmann actor (sec. 3.5, eq. 10).

    ``theta`` is m x n stored feature-major (theta[i, k] at i * m + k), updated in place,
    as ``w``. a = number of k with cumsum(pi)_k <= u (capped at m - 1; as
    ``SoftmaxPolicy.sample``), eligibility (1[j = a] - pi_j) x for every row j. The
    critic and the episode are as in ``run_btac``. Returns the number of steps.
    """
    rng, u_agent, u_env, z_env, pos = d
    replay = u_agent.size > 0
    grids, offsets, values = tiles
    n = w.size
    dx, dy = directions(m)
    idx, val = np.empty(grids.size, np.int64), np.empty(grids.size)
    idx2, val2 = np.empty(grids.size, np.int64), np.empty(grids.size)
    critic, sc_v = new_trace(w), new_scale()
    actor, sc_pi = new_column_trace(theta, n), new_scale()
    inv_cv = 1.0 / (rates.gamma * rates.lambda_v)
    inv_cp = 1.0 / (rates.gamma * rates.lambda_pi)
    pi = np.empty(m)
    coef = np.empty(m)
    total = 0
    for trial in range(costs.size):
        sc_v = trace_fold(critic, sc_v, False, prune)
        sc_pi = trace_fold_columns(actor, sc_pi, m, False, prune)
        x, y = env_reset(rng, u_env, pos)
        tile_active(x, y, grids, offsets, values, idx, val)
        cost = 0.0
        t = 0
        while True:
            # Pr(a_k|s) = exp(theta_k . x) / sum_j exp(theta_j . x), eq. (10), after subtracting
            # the largest preference (``SoftmaxPolicy.probs_sparse``; written out: as a call
            # it adds ~8 % to a step).
            row_values(pi, actor, sc_pi, idx, val)
            top = pi.max()
            total_p = 0.0
            for k in range(m):
                pi[k] = math.exp(pi[k] - top)
                total_p += pi[k]
            for k in range(m):
                pi[k] /= total_p
            u = stream_next(u_agent, pos, 0) if replay else next_uniform(rng)  # agent_uniform
            a = softmax_sample(pi, u)
            x2, y2, r, terminated = env_step(x, y, dx[a], dy[a],
                                             *move_noise(rng, z_env, pos, replay))
            t += 1
            cost -= r
            truncated = (not terminated) and t >= max_steps
            tile_active(x2, y2, grids, offsets, values, idx2, val2)
            v_next = 0.0 if terminated else critic_value(critic, sc_v, idx2, val2)
            delta = td_error(r, critic_value(critic, sc_v, idx, val), v_next, rates.gamma)
            sc_v = critic_update(critic, sc_v, idx, val, rates.alpha_v, delta, inv_cv)
            sc_pi = flat_actor_update(actor, sc_pi, pi, a, coef, idx, val, rates.alpha_pi,
                                      delta, inv_cp)
            if terminated or truncated:
                break
            if sc_v.c_neg_t > FOLD_SCALE:
                sc_v = trace_fold(critic, sc_v, True, prune)
            if sc_pi.c_neg_t > FOLD_SCALE:
                sc_pi = trace_fold_columns(actor, sc_pi, m, True, prune)
            x, y = x2, y2
            idx, idx2 = idx2, idx
            val, val2 = val2, val
        costs[trial] = cost
        total += t
    trace_fold(critic, sc_v, False, prune)
    trace_fold_columns(actor, sc_pi, m, False, prune)
    return total


@njit(**JIT)
def epsilon_greedy(q, epsilon, rng, u_agent, pos, replay):
    """Epsilon-greedy on q (as ``q_learning.epsilon_greedy``), one uniform per decision.

    u < epsilon: a uniform action int(u' * m) (a second uniform u'); otherwise
    argmax q, ties broken by int(u' * number of ties) only when there are ties.
    """
    m = q.size
    if agent_uniform(rng, u_agent, pos, replay) < epsilon:
        return int(agent_uniform(rng, u_agent, pos, replay) * m)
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
    pick = int(agent_uniform(rng, u_agent, pos, replay) * n_best)
    for k in range(m):
        if q[k] == best:
            if pick == 0:
                return k
            pick -= 1
    return m - 1


@njit(**JIT)
def q_values(out, w, idx, val):
    """Return in out[a] = Q(s, a) = sum_i x_i w[a, i] (``q_learning.q_values``; feature-major)."""
    m = np.uint64(out.size)
    out[:] = 0.0
    for i in range(idx.size):
        base = np.uint64(idx[i]) * m
        v = val[i]
        for k in range(m):
            out[k] += w[base + k] * v


@njit(**JIT)
def run_q_learning(m, gamma, alpha, epsilon, max_steps, tiles, d, w, costs):
    """One run of epsilon-greedy Q-learning (sec. 3.5) with Q(s, a) = w_a . x.

    delta = r + gamma max_a Q(s', a) - Q(s, a_t) (max term 0 if terminal);
    w_{a_t i} += alpha delta x_i. No traces, so no deferral: ``w`` (m x n,
    stored feature-major: w[a, i] at i * m + a) is updated in place. After the
    update only entry a_t of Q(s', .) changes, so only it is recomputed for the
    next choice.
    """
    rng, u_agent, u_env, z_env, pos = d
    replay = u_agent.size > 0
    grids, offsets, values = tiles
    dx, dy = directions(m)
    n_act = grids.size
    idx, val = np.empty(n_act, np.int64), np.empty(n_act)
    idx2, val2 = np.empty(n_act, np.int64), np.empty(n_act)
    q = np.empty(m)
    total = 0
    for trial in range(costs.size):
        x, y = env_reset(rng, u_env, pos)
        tile_active(x, y, grids, offsets, values, idx, val)
        q_values(q, w, idx, val)
        cost = 0.0
        t = 0
        while True:
            a = epsilon_greedy(q, epsilon, rng, u_agent, pos, replay)
            q_sa = q[a]
            x2, y2, r, terminated = env_step(x, y, dx[a], dy[a],
                                             *move_noise(rng, z_env, pos, replay))
            t += 1
            cost -= r
            truncated = (not terminated) and t >= max_steps
            tile_active(x2, y2, grids, offsets, values, idx2, val2)
            q_values(q, w, idx2, val2)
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
def run_sarsa(m, gamma, alpha, epsilon, lambda_, max_steps, prune, tiles, d, w, costs):
    """One run of epsilon-greedy SARSA(lambda) (sec. 3.5) with deferred traces.

    a_{t+1} is chosen from Q_{w_t}(s_{t+1}, .) before the update (none if s_{t+1}
    is terminal); delta = r + gamma Q_{w_t}(s_{t+1}, a_{t+1}) - Q_{w_t}(s_t, a_t);
    e_{a_t} += x_t; w += alpha delta e; e *= gamma lambda, the trace deferred as
    in ``traces`` (phi_t = x_t on row a_t). ``w`` is m x n stored feature-major
    (w[a, i] at i * m + a).
    """
    rng, u_agent, u_env, z_env, pos = d
    replay = u_agent.size > 0
    grids, offsets, values = tiles
    dx, dy = directions(m)
    n_act = grids.size
    idx, val = np.empty(n_act, np.int64), np.empty(n_act)
    idx2, val2 = np.empty(n_act, np.int64), np.empty(n_act)
    q = np.empty(m)
    tr, sc = new_trace(w), new_scale()
    inv_c = 1.0 / (gamma * lambda_)
    total = 0
    for trial in range(costs.size):
        sc = trace_fold(tr, sc, False, prune)
        x, y = env_reset(rng, u_env, pos)
        tile_active(x, y, grids, offsets, values, idx, val)
        row_values(q, tr, sc, idx, val)
        a = epsilon_greedy(q, epsilon, rng, u_agent, pos, replay)
        cost = 0.0
        t = 0
        while True:
            q_sa = 0.0
            for i in range(n_act):
                q_sa += trace_read(tr, sc, np.uint64(idx[i] * m + a)) * val[i]
            x2, y2, r, terminated = env_step(x, y, dx[a], dy[a],
                                             *move_noise(rng, z_env, pos, replay))
            t += 1
            cost -= r
            truncated = (not terminated) and t >= max_steps
            tile_active(x2, y2, grids, offsets, values, idx2, val2)
            q_next = 0.0
            a2 = 0
            if not terminated:
                row_values(q, tr, sc, idx2, val2)
                a2 = epsilon_greedy(q, epsilon, rng, u_agent, pos, replay)
                q_next = q[a2]
            delta = r + gamma * q_next - q_sa
            for i in range(n_act):
                trace_add(tr, sc, np.uint64(idx[i] * m + a), val[i])
            sc = trace_advance(sc, alpha * delta, inv_c)
            if terminated or truncated:
                break
            if sc.c_neg_t > FOLD_SCALE:
                sc = trace_fold(tr, sc, True, prune)
            x, y = x2, y2
            a = a2
            idx, idx2 = idx2, idx
            val, val2 = val2, val
        costs[trial] = cost
        total += t
    trace_fold(tr, sc, False, prune)
    return total


# The kernels inline the traces, the env's functions and constants and the tree's
# sigmoid: a change in any of those files must recompile them too.
SOURCE_STAMP = key_cache_on_sources(globals(), env, traces, tree_policy)
"""SHA-256 of this file, ``env.py``, ``traces.py`` and ``core/tree_policy.py``: the numba
cache stamp of every kernel."""
