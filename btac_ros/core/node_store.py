"""Sparse store of the actor's theta_ji and traces e_pi_ji (paper sec. 3.3 steps (1), (6), (7)).

A binary tree over P^N joint actions has P^N - 1 nodes (sec. 3.2: "the number of nodes is
proportional to the number of actions minus 1"), 16.7 million at N = 8, P = 8: a dense theta
of (nodes x features) cannot exist there. But theta_ji only moves away from 0 where the trace
e_pi_ji did, and e_pi_ji is only ever incremented on the sampled path (eq. 9:
e_pi_ji = (y_j - f_j) x_i if node j is on the path, 0 otherwise). So the store holds only the
(node j, feature i) entries that were on a path; every other theta_ji is 0. Memory grows with
the steps taken, at most depth x n_active entries per step, not with the number of actions.

Layout:

* ``slot_of``: dict, key ``j * n_features + i`` (a Python int of any size) -> slot s >= 1;
* ``theta[s]``: float64, grown by doubling; slot 0 is a constant 0.0 that stands for every
  absent entry, so ``theta[slots].dot(x)`` is theta_j . x with absent entries 0;
* the live traces: ``live_slots[:n_live]``, ``live_e[:n_live]`` and per slot its position in
  that list (-1 when the trace is 0 / pruned).

Per step (``ActorCritic``), the paper's rules on the stored entries only:

(6) ``accumulate``: e_pi_ji <- (y_j - f_j) x_i + e_pi_ji on the path entries;
    ``apply``: theta_ji <- theta_ji + alpha_pi delta e_pi_ji on the live entries;
(7) ``decay``: e_pi_ji <- gamma lambda_pi e_pi_ji on the live entries.

The arithmetic of each entry is that of the dense arrays (``accumulate_actor_trace``,
``apply_update``, ``decay_trace``) in the same order, so with ``prune_tol = 0`` the store equals
a dense theta / e_pi bit for bit (tested against ``BinaryTreePolicy``). The cost of a step is
O(depth x n_active + n_live).

Departure from the paper (pruning): a live trace decays as (gamma lambda)^t but never reaches 0
before underflow (about 3500 steps at gamma lambda = 0.81), so ``n_live`` would grow with every
entry touched. Every ``PRUNE_EVERY`` steps the entries with |e_pi| <= prune_tol * (largest
|increment| so far) are dropped (their trace set to 0; theta is kept). With the default 1e-12
an entry lives about ln(1e-12) / ln(gamma lambda) steps after its last increment (131 at 0.81).
This changes theta in the last bits only, but it does change it: ``prune_tol = 0`` drops only
traces that are exactly 0 (they contribute nothing) and is exact.
"""
import sys

import numpy as np

from btac_ros.core.validation import check_positive_int, check_rate

PRUNE_TOL = 1e-12
PRUNE_EVERY = 16  # steps between two prunings of the live traces
_INITIAL = 1024


def _grown(array, size, fill):
    """Return ``array`` with capacity >= ``size`` (doubling), new entries ``fill``."""
    if size <= array.size:
        return array
    capacity = max(2 * array.size, size)
    out = np.full(capacity, fill, dtype=array.dtype)
    out[:array.size] = array
    return out


class SparseNodeStore:
    """theta_ji and e_pi_ji for the (node, feature) entries ever on a path; see the module doc.

    Node ids j are non-negative ints (the trees' heap keys); features i are 0..n_features-1.
    """

    def __init__(self, n_features, prune_tol=PRUNE_TOL):
        self.n_features = check_positive_int(n_features, 'n_features')
        self.prune_tol = check_rate(prune_tol, 'prune_tol', 0.0, 1.0)
        self.slot_of = {}
        self.theta = np.zeros(_INITIAL)
        self.n_slots = 1                      # slot 0: the constant 0.0 of absent entries
        self._live_pos = np.full(_INITIAL, -1, dtype=np.int32)
        self._live_slots = np.zeros(_INITIAL, dtype=np.int64)
        self._live_e = np.zeros(_INITIAL)
        self.n_live = 0
        self._peak = 0.0                      # largest |increment| accumulated so far
        self._decays = 0

    # Reading theta.
    def slots(self, node, idx_list):
        """Return the slots of entries (node, i) for i in ``idx_list``; 0 where absent."""
        base = node * self.n_features
        get = self.slot_of.get
        return [get(base + i, 0) for i in idx_list]

    def preference(self, node, idx_list, val):
        """Return theta_j . x (the argument of eq. 8) for node j and sparse x = (idx, val)."""
        return float(self.theta[self.slots(node, idx_list)].dot(val))

    @property
    def n_entries(self):
        """Return the number of stored (node, feature) entries."""
        return self.n_slots - 1

    # The trace rules (sec. 3.3 steps (6) and (7)).
    def _create(self, keys, slots):
        """Give a new slot to every key whose slot is 0 (absent); return the slots."""
        n = self.n_slots
        slot_of = self.slot_of
        for j, s in enumerate(slots):
            if s == 0:
                slot_of[keys[j]] = slots[j] = n
                n += 1
        self.theta = _grown(self.theta, n, 0.0)
        self._live_pos = _grown(self._live_pos, n, -1)
        self.n_slots = n
        return slots

    def accumulate(self, rows, coef, idx, val):
        """Sec. 3.3 step (6) with eq. (9): e_pi_ji <- coef_j x_i + e_pi_ji, creating entries.

        ``rows`` are the path's node ids, coef_j = y_j - f_j; (idx, val) is x(t). The rows
        are distinct and idx strictly increasing, so every entry is touched once.
        """
        nf = self.n_features
        idx_list = idx.tolist()
        keys = [r * nf + i for r in rows.tolist() for i in idx_list]
        get = self.slot_of.get
        slots = [get(k, 0) for k in keys]
        if 0 in slots:
            slots = self._create(keys, slots)
        s = np.array(slots, dtype=np.int64)
        g = (coef[:, None] * val[None, :]).ravel()
        pos = self._live_pos[s].astype(np.int64)
        new = pos < 0
        if new.any():
            fresh = s[new]
            n, k = self.n_live, fresh.size
            self._live_slots = _grown(self._live_slots, n + k, 0)
            self._live_e = _grown(self._live_e, n + k, 0.0)
            self._live_slots[n:n + k] = fresh
            self._live_e[n:n + k] = 0.0
            pos[new] = np.arange(n, n + k)
            self._live_pos[fresh] = pos[new]
            self.n_live = n + k
        self._live_e[pos] += g
        if self.prune_tol > 0.0 and g.size:
            self._peak = max(self._peak, float(np.abs(g).max()))

    def apply(self, alpha, delta):
        """Fig. 3 step (4) / sec. 3.3 step (6): theta <- theta + alpha * delta * e_pi (live)."""
        n = self.n_live
        if n:
            self.theta[self._live_slots[:n]] += self._live_e[:n] * (alpha * delta)

    def decay(self, gamma, lam):
        """Sec. 3.3 step (7): e_pi <- gamma * lambda * e_pi; every PRUNE_EVERY calls, prune."""
        self._live_e[:self.n_live] *= gamma * lam
        self._decays += 1
        if self._decays % PRUNE_EVERY == 0:
            self.prune()

    def prune(self):
        """Drop live traces with |e_pi| <= prune_tol * peak increment (departure, module doc)."""
        n = self.n_live
        e = self._live_e[:n]
        keep = np.abs(e) > self.prune_tol * self._peak
        if keep.all():
            return
        live = self._live_slots[:n]
        self._live_pos[live[~keep]] = -1
        kept = live[keep]
        m = kept.size
        self._live_e[:m] = e[keep]
        self._live_slots[:m] = kept
        self._live_pos[kept] = np.arange(m, dtype=np.int32)
        self.n_live = m

    def reset_trace(self):
        """Zero every trace (start of an episode)."""
        self._live_pos[self._live_slots[:self.n_live]] = -1
        self.n_live = 0

    # Inspection and state.
    def trace(self, node, i):
        """Return e_pi_ji (0 for an absent or dead entry)."""
        s = self.slot_of.get(node * self.n_features + i, 0)
        p = int(self._live_pos[s]) if s else -1
        return float(self._live_e[p]) if p >= 0 else 0.0

    def entries(self):
        """Return (nodes int64, features int64, theta float64) of the stored entries, by key."""
        keys = sorted(self.slot_of)
        nf = self.n_features
        slots = np.array([self.slot_of[k] for k in keys], dtype=np.int64)
        nodes = np.array([k // nf for k in keys], dtype=np.int64)
        features = np.array([k % nf for k in keys], dtype=np.int64)
        return nodes, features, self.theta[slots].copy()

    def load(self, nodes, features, values):
        """Replace every entry by the given ones (theta only; traces are zeroed)."""
        nodes, features = np.asarray(nodes), np.asarray(features)
        if not (np.issubdtype(nodes.dtype, np.integer) or nodes.size == 0) \
                or not (np.issubdtype(features.dtype, np.integer) or features.size == 0):
            raise ValueError('theta_nodes and theta_features must be integer arrays')
        nodes, features = nodes.astype(np.int64), features.astype(np.int64)
        values = np.asarray(values, dtype=np.float64)
        if not nodes.shape == features.shape == values.shape or nodes.ndim != 1:
            raise ValueError('theta_nodes, theta_features and theta must be 1-D of equal length')
        if nodes.size and (nodes.min() < 0 or features.min() < 0
                           or features.max() >= self.n_features):
            raise ValueError(f'theta_nodes must be >= 0 and theta_features in '
                             f'[0, {self.n_features})')
        if not np.all(np.isfinite(values)):
            raise ValueError('theta has non-finite values')
        keys = [j * self.n_features + i for j, i in zip(nodes.tolist(), features.tolist())]
        if len(set(keys)) != len(keys):
            raise ValueError('theta_nodes/theta_features list an entry twice')
        self.slot_of = {k: s for s, k in enumerate(keys, start=1)}
        self.n_slots = len(keys) + 1
        self.theta = np.zeros(max(_INITIAL, self.n_slots))
        self.theta[1:self.n_slots] = values
        self._live_pos = np.full(self.theta.size, -1, dtype=np.int32)
        self.n_live = 0

    def nbytes(self):
        """Return the bytes held: the arrays, the dict and its int keys and values."""
        arrays = sum(a.nbytes for a in (self.theta, self._live_pos, self._live_slots,
                                        self._live_e))
        table = sys.getsizeof(self.slot_of)
        objects = sum(map(sys.getsizeof, self.slot_of)) \
            + sum(map(sys.getsizeof, self.slot_of.values()))
        return arrays + table + objects
