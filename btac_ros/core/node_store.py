"""Stores of the actor's theta_ji and traces e_pi_ji (paper sec. 3.3 steps (1), (6), (7)).

``SparseNodeStore`` (below) is for trees too large for arrays; ``DenseNodeStore`` (end of the
module) holds small trees (e.g. the factored trees, sum(P_d - 1) nodes) as 2-D arrays with the
same interface and, to the last bit, the results of ``SparseNodeStore(prune_tol=0)``.

A binary tree over P^N joint actions has P^N - 1 nodes (sec. 3.2: "the number of nodes is
proportional to the number of actions minus 1"), 16.7 million at N = 8, P = 8: a dense theta
of (nodes x features) cannot exist there. But theta_ji only moves away from 0 where the trace
e_pi_ji did, and e_pi_ji is only ever incremented on the sampled path (eq. 9:
e_pi_ji = (y_j - f_j) x_i if node j is on the path, 0 otherwise). So the store holds only the
(node j, feature i) entries that were on a path; every other theta_ji is 0. Memory grows with
the steps taken, at most depth x n_active entries per step, not with the number of actions.

Layout:

* ``slot_of``: dict, key ``j * n_features + i`` -> slot s >= 1, slots in creation order;
* ``theta[s]`` and ``e_pi[s]``: float64, grown by doubling; slot 0 is a constant 0.0 that
  stands for every absent entry, so ``theta[slots].dot(x)`` is theta_j . x with absent
  entries 0;
* the live traces: the window of recent slots ``[w0, n_slots)`` (contiguous: updated as
  slices) and ``revived``, the older slots whose trace is non-zero (a short index array).
  Every other slot has e_pi = 0.

Per step (``ActorCritic``), the paper's rules on the stored entries only:

(6) ``accumulate``: e_pi_ji <- (y_j - f_j) x_i + e_pi_ji on the path entries;
    ``apply``: theta <- theta + alpha_pi delta e_pi on the live traces;
(7) ``decay``: e_pi <- gamma lambda_pi e_pi on the live traces.

The arithmetic of each entry is that of the dense arrays (``accumulate_actor_trace``,
``apply_update``, ``decay_trace``) in the same order, so with ``prune_tol = 0`` the store equals
a dense theta / e_pi bit for bit (tested against ``BinaryTreePolicy``). A step costs
O(depth x n_active + live traces).

Departure from the paper (pruning): a trace decays as (gamma lambda)^t but only reaches 0 at
underflow (about 3500 steps at gamma lambda = 0.81), so the live traces would be every entry
touched in that time. Every ``PRUNE_EVERY`` steps traces with |e_pi| <= prune_tol * (largest
|coef_j| x max_i |x_i| so far) are set to 0: those of ``revived``, and those of the older half
of the window, which is then cut off (its live traces join ``revived``; skipped while more
than half of them are live). With the default 1e-12 an entry stays live about
ln(1e-12) / ln(gamma lambda) steps after its last increment (131 at 0.81). This changes theta
in the last bits only, but it does change it: ``prune_tol = 0`` drops only traces that are
exactly 0 (they contribute nothing) and is exact.
"""
import sys

import numpy as np

from btac_ros.core.validation import check_positive_int, check_rate

PRUNE_TOL = 1e-12
PRUNE_EVERY = 16  # steps between two prunings of the live traces
_INITIAL = 1024


def _entries(nodes, features, values):
    """Return a checkpoint's (node ids, feature ids, theta) as int64, int64, float64 1-D arrays.

    Raises ValueError naming the keys when they are not integer ids or not of equal length.
    """
    nodes, features = np.asarray(nodes), np.asarray(features)
    if not (np.issubdtype(nodes.dtype, np.integer) or nodes.size == 0) \
            or not (np.issubdtype(features.dtype, np.integer) or features.size == 0):
        raise ValueError('theta_nodes and theta_features must be integer arrays')
    nodes, features = nodes.astype(np.int64), features.astype(np.int64)
    values = np.asarray(values, dtype=np.float64)
    if not nodes.shape == features.shape == values.shape or nodes.ndim != 1:
        raise ValueError('theta_nodes, theta_features and theta must be 1-D of equal length')
    return nodes, features, values


class SparseNodeStore:
    """theta_ji and e_pi_ji for the (node, feature) entries ever on a path; see the module doc.

    Node ids j are non-negative ints with j * n_features < 2^62 (the trees' heap keys);
    features i are 0..n_features-1.
    """

    def __init__(self, n_features, prune_tol=PRUNE_TOL):
        self.n_features = check_positive_int(n_features, 'n_features')
        self.prune_tol = check_rate(prune_tol, 'prune_tol', 0.0, 1.0)
        self.slot_of = {}
        self.theta = np.zeros(_INITIAL)
        self.e_pi = np.zeros(_INITIAL)
        self.n_slots = 1                      # slot 0: the constant 0.0 of absent entries
        self.w0 = 1                           # first slot of the live window
        self.revived = np.zeros(0, dtype=np.int64)
        self._peak = 0.0                      # largest |coef_j| * max |x_i| so far
        self._decays = 0
        self._hint = (None, None)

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
        return len(self.slot_of)

    @property
    def n_live(self):
        """Return the number of slots the trace updates touch (window and revived)."""
        return self.n_slots - self.w0 + self.revived.size

    # The trace rules (sec. 3.3 steps (6) and (7)).
    def _create(self, slots, rows, idx):
        """Give the absent entries (slot 0) new slots at the end, in path order."""
        nf = self.n_features
        row_list, idx_list = rows.tolist(), idx.tolist()
        na = len(idx_list)
        absent = [j for j, s in enumerate(slots) if not s]
        n = self.n_slots
        new = range(n, n + len(absent))
        self.slot_of.update(zip([row_list[j // na] * nf + idx_list[j % na] for j in absent],
                                new))
        for j, s in zip(absent, new):
            slots[j] = s
        n += len(absent)
        if n > self.theta.size:
            size = max(2 * self.theta.size, n)
            for name in ('theta', 'e_pi'):
                old = getattr(self, name)
                grown = np.zeros(size)
                grown[:old.size] = old
                setattr(self, name, grown)
        self.n_slots = n

    def hint(self, rows, slots):
        """Remember the slots (row-major over rows x idx) a walk looked up for ``rows``."""
        self._hint = (rows, slots)

    def accumulate(self, rows, coef, idx, val):
        """Sec. 3.3 step (6) with eq. (9): e_pi_ji <- coef_j x_i + e_pi_ji, creating entries.

        ``rows`` are the path's node ids, coef_j = y_j - f_j; (idx, val) is x(t). The rows
        are distinct and idx strictly increasing, so every entry is touched once.
        """
        nf = self.n_features
        hinted, slots = self._hint
        self._hint = (None, None)
        if hinted is not rows:
            idx_list = idx.tolist()
            get = self.slot_of.get
            slots = [get(r * nf + i, 0) for r in rows.tolist() for i in idx_list]
        if 0 in slots:
            # A hint is only taken between a walk and its accumulate, when no entry is
            # created (``load`` drops it): its 0 slots are absent entries.
            self._create(slots, rows, idx)
        s = np.array(slots, dtype=np.int64)
        old = s[s < self.w0]
        if old.size:
            old = old[self.e_pi[old] == 0.0]     # not live yet: they join the revived
            if old.size:
                self.revived = np.concatenate((self.revived, old))
        self.e_pi[s] += (coef[:, None] * val[None, :]).ravel()
        if self.prune_tol > 0.0 and coef.size:
            self._peak = max(self._peak, float(np.abs(coef).max() * np.abs(val).max()))

    def apply(self, alpha, delta):
        """Fig. 3 step (4) / sec. 3.3 step (6): theta <- theta + alpha * delta * e_pi (live)."""
        w0, n = self.w0, self.n_slots
        step = alpha * delta
        self.theta[w0:n] += self.e_pi[w0:n] * step
        if self.revived.size:
            r = self.revived
            self.theta[r] += self.e_pi.take(r) * step

    def decay(self, gamma, lam):
        """Sec. 3.3 step (7): e_pi <- gamma * lambda * e_pi; every PRUNE_EVERY calls, prune."""
        c = gamma * lam
        self.e_pi[self.w0:self.n_slots] *= c
        if self.revived.size:
            r = self.revived
            self.e_pi[r] = self.e_pi.take(r) * c
        self._decays += 1
        if self._decays % PRUNE_EVERY == 0:
            self.prune()

    def prune(self):
        """Zero the traces at or below the threshold; cut the window (departure, module doc)."""
        threshold = self.prune_tol * self._peak
        e = self.e_pi
        # ``revived`` may list a slot twice (its trace was exactly 0 once); the fancy-indexed
        # updates then still apply once, and the copies go when the trace dies.
        r = self.revived
        dead = np.abs(e[r]) <= threshold
        e[r[dead]] = 0.0
        r = r[~dead]
        w0, n = self.w0, self.n_slots
        cut = w0 + (n - w0) // 2
        front = e[w0:cut]
        live = w0 + np.flatnonzero(np.abs(front) > threshold)
        if cut > w0 and 2 * live.size <= cut - w0:
            keep = e[live]
            front[:] = 0.0
            e[live] = keep
            r = np.concatenate((r, live))
            self.w0 = cut
        self.revived = r

    def reset_trace(self):
        """Zero every trace (start of an episode)."""
        self.e_pi[self.w0:self.n_slots] = 0.0
        self.e_pi[self.revived] = 0.0
        self.revived = np.zeros(0, dtype=np.int64)
        self.w0 = self.n_slots

    # Inspection and state.
    def trace(self, node, i):
        """Return e_pi_ji (0 for an absent entry)."""
        return float(self.e_pi[self.slot_of.get(node * self.n_features + i, 0)])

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
        nodes, features, values = _entries(nodes, features, values)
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
        self.n_slots = self.w0 = len(keys) + 1
        size = max(_INITIAL, self.n_slots)
        self.theta = np.zeros(size)
        self.theta[1:self.n_slots] = values
        self.e_pi = np.zeros(size)
        self.revived = np.zeros(0, dtype=np.int64)
        self._hint = (None, None)

    def nbytes(self):
        """Return the bytes held: the arrays, the dict and its int keys and values."""
        arrays = self.theta.nbytes + self.e_pi.nbytes + self.revived.nbytes
        table = sys.getsizeof(self.slot_of)
        objects = sum(map(sys.getsizeof, self.slot_of)) \
            + sum(map(sys.getsizeof, self.slot_of.values()))
        return arrays + table + objects


class DenseNodeStore:
    """theta_ji and e_pi_ji of a small tree as (n_rows x n_features) float64 arrays.

    Node id j is row j - ``first`` (the tree's smallest id: 1, or N for the factored trees
    whose ids are k * N + d), for ids ``first`` .. ``first + n_rows - 1``. The interface and
    arithmetic are those of ``SparseNodeStore(prune_tol=0)`` (exact, no pruning), so both give
    the same bits: ``accumulate`` adds coef_j x_i to the path entries by fancy indexing (eq. 9,
    step (6)); ``apply`` and ``decay`` (steps (6), (7)) are dense array operations on the rows
    whose traces may be non-zero (the range of rows accumulated since the last
    ``reset_trace``), as the dense ``BinaryTreePolicy`` learner does on its whole e_pi. The
    entries ever on a path are marked (``touched``): ``entries`` lists them as the sparse store
    lists its stored entries, so the two give the same state dicts.
    """

    def __init__(self, n_features, n_rows, first=1):
        self.n_features = check_positive_int(n_features, 'n_features')
        self.n_rows = check_positive_int(n_rows, 'n_rows')
        self.first = int(first)
        shape = (self.n_rows, self.n_features)
        self.theta = np.zeros(shape)
        self.e_pi = np.zeros(shape)
        self.touched = np.zeros(shape, dtype=bool)
        self._scratch = np.empty(shape)
        # One view per row: the sampling walk reads theta_j without making a view per node.
        self.theta_rows = list(self.theta)
        self._lo, self._hi = self.n_rows, 0   # rows [lo, hi) may have non-zero traces

    def _row(self, node):
        row = node - self.first
        if not 0 <= row < self.n_rows:
            raise ValueError(f'node id {node} is not in [{self.first}, '
                             f'{self.first + self.n_rows})')
        return row

    # Reading theta.
    def preference(self, node, idx_list, val):
        """Return theta_j . x (the argument of eq. 8) for node j and sparse x = (idx, val)."""
        return float(self.theta_rows[self._row(node)].take(idx_list).dot(val))

    @property
    def n_entries(self):
        """Return the number of (node, feature) entries ever on a path."""
        return int(np.count_nonzero(self.touched))

    @property
    def n_live(self):
        """Return the number of entries the trace updates touch (the live rows)."""
        return max(self._hi - self._lo, 0) * self.n_features

    # The trace rules (sec. 3.3 steps (6) and (7)).
    def accumulate(self, rows, coef, idx, val):
        """Sec. 3.3 step (6) with eq. (9): e_pi_ji <- coef_j x_i + e_pi_ji on the path.

        ``rows`` are the path's node ids, coef_j = y_j - f_j; (idx, val) is x(t). The rows
        are distinct and idx strictly increasing, so every entry is touched once.
        """
        if not rows.size:
            return
        r = rows - self.first
        lo, hi = int(r.min()), int(r.max()) + 1
        if lo < 0 or hi > self.n_rows:
            raise ValueError(f'node ids must be in [{self.first}, {self.first + self.n_rows})')
        at = (r[:, None], idx[None, :])
        self.e_pi[at] += coef[:, None] * val[None, :]
        self.touched[at] = True
        self._lo, self._hi = min(self._lo, lo), max(self._hi, hi)

    def apply(self, alpha, delta):
        """Fig. 3 step (4) / sec. 3.3 step (6): theta <- theta + alpha * delta * e_pi (live)."""
        lo, hi = self._lo, self._hi
        if lo < hi:
            scratch = self._scratch[lo:hi]
            np.multiply(self.e_pi[lo:hi], alpha * delta, out=scratch)
            self.theta[lo:hi] += scratch

    def decay(self, gamma, lam):
        """Sec. 3.3 step (7): e_pi <- gamma * lambda * e_pi on the live rows."""
        if self._lo < self._hi:
            self.e_pi[self._lo:self._hi] *= gamma * lam

    def reset_trace(self):
        """Zero every trace (start of an episode)."""
        if self._lo < self._hi:
            self.e_pi[self._lo:self._hi] = 0.0
        self._lo, self._hi = self.n_rows, 0

    # Inspection and state.
    def trace(self, node, i):
        """Return e_pi_ji."""
        return float(self.e_pi[self._row(node), i])

    def entries(self):
        """Return (nodes int64, features int64, theta float64) of the entries ever on a path.

        Sorted by node, then feature (the sparse store's key order).
        """
        rows, features = np.nonzero(self.touched)
        return (rows.astype(np.int64) + self.first, features.astype(np.int64),
                self.theta[rows, features])

    def load(self, nodes, features, values):
        """Replace every entry by the given ones (theta only; traces are zeroed)."""
        nodes, features, values = _entries(nodes, features, values)
        rows = nodes - self.first
        if nodes.size and (rows.min() < 0 or rows.max() >= self.n_rows or features.min() < 0
                           or features.max() >= self.n_features):
            raise ValueError(f'theta_nodes must be in [{self.first}, {self.first + self.n_rows})'
                             f' and theta_features in [0, {self.n_features})')
        if not np.all(np.isfinite(values)):
            raise ValueError('theta has non-finite values')
        touched = np.zeros_like(self.touched)
        touched[rows, features] = True
        if np.count_nonzero(touched) != nodes.size:
            raise ValueError('theta_nodes/theta_features list an entry twice')
        # In place: ``theta_rows`` are views of theta.
        self.theta.fill(0.0)
        self.theta[rows, features] = values
        self.touched[:] = touched
        self.e_pi.fill(0.0)
        self._lo, self._hi = self.n_rows, 0

    def nbytes(self):
        """Return the bytes held: theta, e_pi, the update's scratch and the touched mask."""
        return self.theta.nbytes + self.e_pi.nbytes + self._scratch.nbytes \
            + self.touched.nbytes
