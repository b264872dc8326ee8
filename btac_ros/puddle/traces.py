"""Exact deferred eligibility traces for the numba kernels (Fig. 3 steps 3-5, sec. 3.3 steps 5-7).

Fig. 3 with an accumulating trace and constant decay ``c = gamma * lambda`` is, for a
parameter vector w and eligibility phi_t,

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

Order inside step t:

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

State of one trace:

* ``Trace(w0, E, H, live, live_idx)``: the arrays; w0, E, H float64[P]; live
  int64[P + 1] (live[p] = 1 when E[p] may be nonzero, live[P] counts them) and
  live_idx int64[P + 1] (the live entries). A column trace (``trace_fold_columns``)
  lists features (blocks of m entries) in live and live_idx instead of entries.
* ``Scale(S, c_neg_t)``: the two scalars S_{t-1} and c^-t, an immutable pair that
  ``trace_advance`` and the folds return anew.
* ``PackedTrace(T, live_idx, n_live)``: the tree actor's layout, whose P = (m - 1) n
  entries are touched sparsely: w_0, E, H and live of entry p in one row
  T[p] = (w_0, E, H, live) (one cache line per entry instead of four); same arithmetic.
"""
from typing import NamedTuple

import numpy as np
from numba import njit

from btac_ros.puddle.jit_cache import key_cache_on_sources

JIT = {'cache': True, 'nogil': True, 'error_model': 'numpy'}
"""numba options of every kernel: cached (keyed on the sources, see ``jit_cache``), GIL
released, IEEE division (no zero checks)."""
FOLD_SCALE = 1e3
"""Renormalise the deferred traces when c^-t exceeds this."""
DEFAULT_PRUNE = 1e-20
"""Traces below this magnitude are dropped at a fold (0 keeps every entry)."""

# Indices into parameter arrays are cast to np.uint64 in the hot loops: numba then
# skips its negative-index wrap-around, which otherwise blocks vectorisation
# (a 4x difference on the m-row loops).


class Trace(NamedTuple):
    """The arrays of one deferred trace over P parameters (see the module docstring)."""

    w0: np.ndarray
    E: np.ndarray
    H: np.ndarray
    live: np.ndarray
    live_idx: np.ndarray


class Scale(NamedTuple):
    """The scalars of one deferred trace: S = S_{t-1} and c_neg_t = c^-t."""

    S: float
    c_neg_t: float


class PackedTrace(NamedTuple):
    """The tree actor's trace: rows T[p] = (w_0, E, H, live), live_idx, n_live int64[1]."""

    T: np.ndarray
    live_idx: np.ndarray
    n_live: np.ndarray


@njit(**JIT)
def new_trace(w0):
    """Return a ``Trace`` over parameters ``w0`` (kept, not copied) with E = H = 0."""
    size = w0.size
    return Trace(w0, np.zeros(size), np.zeros(size), np.zeros(size + 1, np.int64),
                 np.empty(size + 1, np.int64))


@njit(**JIT)
def new_column_trace(w0, n_columns):
    """Return a ``Trace`` over a feature-major n x m ``w0`` whose live lists are features."""
    size = w0.size
    return Trace(w0, np.zeros(size), np.zeros(size), np.zeros(n_columns + 1, np.int64),
                 np.empty(n_columns + 1, np.int64))


@njit(**JIT)
def new_scale():
    """Return the scale at t = 0: S = 0, c^-t = 1."""
    return Scale(0.0, 1.0)


@njit(**JIT)
def trace_read(tr, sc, p):
    """Return parameter p as it is now: w_t = w_0 + S_{t-1} E_{t-1} - H_{t-1}."""
    return tr.w0[p] + sc.S * tr.E[p] - tr.H[p]


@njit(**JIT)
def mark_live(live, live_idx, p):
    """List entry p as live (branch-free, so numba inlines it): live[p] = 1, live[-1] counts."""
    n_live = live[-1]
    live_idx[n_live] = p
    live[-1] = n_live + 1 - live[p]
    live[p] = 1


@njit(**JIT)
def trace_accumulate(tr, sc, p, phi):
    """Accumulate eligibility phi_t at entry p: E += phi c^-t, H += phi c^-t S_{t-1}."""
    g = phi * sc.c_neg_t
    tr.E[p] += g
    tr.H[p] += g * sc.S


@njit(**JIT)
def trace_add(tr, sc, p, phi):
    """``trace_accumulate`` and ``mark_live`` for entry p."""
    trace_accumulate(tr, sc, p, phi)
    mark_live(tr.live, tr.live_idx, p)


@njit(**JIT)
def trace_advance(sc, alpha_delta, inv_c):
    """Return the scale of t + 1: S_t = S_{t-1} + alpha delta_t c^t (the decay of step 5)."""
    return Scale(sc.S + alpha_delta / sc.c_neg_t, sc.c_neg_t * inv_c)


@njit(**JIT)
def trace_fold(tr, sc, keep, prune):
    """Renormalise: w_0 += S E - H; E <- c^t E (or 0 unless ``keep``); H, S <- 0; t <- 0.

    Visits the live entries only; with ``keep``, drops those with |c^t E| <= prune.
    Returns the new scale.
    """
    w0, E, H, live, live_idx = tr
    s = sc.S
    c_t = 1.0 / sc.c_neg_t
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
    return new_scale()


@njit(**JIT)
def trace_fold_columns(tr, sc, m, keep, prune):
    """``trace_fold`` for a feature-major n x m matrix whose live entries are whole features.

    The flat softmax actor touches every row at the active features, so it
    lists the features (blocks of m entries) instead of the entries. A feature
    is dropped when its decayed trace is <= prune in every row.
    """
    w0, E, H, col_live, col_idx = tr
    s = sc.S
    c_t = 1.0 / sc.c_neg_t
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
    return new_scale()


@njit(**JIT)
def row_values(out, tr, sc, idx, val):
    """Return in out[k] = sum_i x_i w_t[i, k] for every row k of a feature-major w (n x m).

    w_t = w_0 + S E - H read as in ``trace_read``; feature-major storage makes the
    inner loop over k contiguous (the flat actor and SARSA read all m rows at the
    7 active features every step).
    """
    w0, E, H = tr.w0, tr.E, tr.H
    m = np.uint64(out.size)
    s = sc.S
    out[:] = 0.0
    for i in range(idx.size):
        base = np.uint64(idx[i]) * m
        v = val[i]
        for k in range(m):
            p = base + k
            out[k] += (w0[p] + s * E[p] - H[p]) * v


@njit(**JIT)
def accumulate_rows(tr, sc, idx, val, coef):
    """``trace_accumulate`` of phi[i, k] = coef[k] x_i for every row k (feature-major)."""
    E, H = tr.E, tr.H
    m = np.uint64(coef.size)
    s = sc.S
    scale = sc.c_neg_t
    for i in range(idx.size):
        base = np.uint64(idx[i]) * m
        v = val[i]
        for k in range(m):
            g = coef[k] * v * scale
            E[base + k] += g
            H[base + k] += g * s


@njit(**JIT)
def new_packed_trace(w0):
    """Return a ``PackedTrace`` with T[:, 0] = w0 (copied) and E = H = 0, nothing live."""
    T = np.zeros((w0.size, 4))
    T[:, 0] = w0
    return PackedTrace(T, np.empty(w0.size + 1, np.int64), np.zeros(1, np.int64))


@njit(**JIT)
def packed_read(pt, sc, p):
    """``trace_read`` of row p: w_t = w_0 + S_{t-1} E_{t-1} - H_{t-1}."""
    return pt.T[p, 0] + sc.S * pt.T[p, 1] - pt.T[p, 2]


@njit(**JIT)
def packed_add(pt, sc, p, phi):
    """``trace_add`` of row p: E += phi c^-t, H += phi c^-t S_{t-1}; list p as live."""
    g = phi * sc.c_neg_t
    pt.T[p, 1] += g
    pt.T[p, 2] += g * sc.S
    k = pt.n_live[0]
    pt.live_idx[k] = p
    pt.n_live[0] = k + 1 - np.int64(pt.T[p, 3])
    pt.T[p, 3] = 1.0


@njit(**JIT)
def packed_fold(pt, sc, keep, prune):
    """``trace_fold`` of the live rows: w_0 += S E - H; E <- c^t E (or 0); H, S <- 0; t <- 0."""
    T, live_idx, n_live = pt
    s = sc.S
    c_t = 1.0 / sc.c_neg_t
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
    return new_scale()


SOURCE_STAMP = key_cache_on_sources(globals())
"""SHA-256 of this file: the numba cache stamp of every function above."""
