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

Layout (the loops are compiled, ``sparse_kernels``):

* a hash table (open addressing), key ``j * n_features + i`` -> slot s >= 1, slots in
  creation order;
* ``theta[s]`` and ``e_pi[s]``: float64, grown by doubling; slot 0 is a constant 0.0 that
  stands for every absent entry, so ``theta[slots].dot(x)`` is theta_j . x with absent
  entries 0;
* the live traces: the window of recent slots ``[w0, n_slots)`` and the revived slots, older
  ones whose trace is non-zero (a short index array, each slot once). Every other slot has
  e_pi = 0.

Per step (``ActorCritic``), the paper's rules on the stored entries only:

(6) ``accumulate``: e_pi_ji <- (y_j - f_j) x_i + e_pi_ji on the path entries;
    ``update``: theta <- theta + alpha_pi delta e_pi on the live traces, then
(7) e_pi <- gamma lambda_pi e_pi on them (the same pass).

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
import numpy as np

from btac_ros.core.validation import check_positive_int, check_rate

PRUNE_TOL = 1e-12
PRUNE_EVERY = 16  # steps between two prunings of the live traces
_INITIAL = 1024
MAX_LOAD = 0.8  # the hash table grows when more of its places than this are taken ...
GROWN_LOAD = 0.6  # ... to this load; the entries' arrays grow by the same factor (4/3)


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
        # numba only where a tree needs this store (Robot C's joint trees), not in every node.
        from btac_ros.core import sparse_kernels
        self._k = sparse_kernels
        self.n_features = check_positive_int(n_features, 'n_features')
        self.prune_tol = check_rate(prune_tol, 'prune_tol', 0.0, 1.0)
        self._clear(_INITIAL)
        self._peak = 0.0                      # largest |coef_j| * max |x_i| so far
        self._decays = 0

    def _clear(self, size):
        """Start empty with room for ``size`` slots (slot 0 included)."""
        self._new_table(int(size / GROWN_LOAD) + 1)
        self.theta = np.zeros(size)
        self.e_pi = np.zeros(size)
        self._in_revived = np.zeros(size, dtype=bool)
        self._revived = np.zeros(_INITIAL, dtype=np.int64)
        self.n_revived = 0
        self.n_slots = 1                      # slot 0: the constant 0.0 of absent entries
        self.w0 = 1                           # first slot of the live window

    def _new_table(self, size):
        self._keys = np.full(size, self._k.EMPTY, dtype=np.int64)
        self._table_slots = np.zeros(size, dtype=np.int32)

    def _reserve(self, m):
        """Make room for ``m`` more entries: slots, table places and revived slots.

        Each grows by a third (or to what is needed): less slack than doubling, for the
        millions of entries of a long run (Robot C's joint tree: ~860 new ones per step).
        """
        need = self.n_slots + m
        if need >= 1 << 31:
            raise MemoryError(f'the sparse node store holds at most 2^31 entries, not {need}')
        if need > self.theta.size:
            size = max(self.theta.size * 4 // 3, need)
            for name in ('theta', 'e_pi', '_in_revived'):
                old = getattr(self, name)
                grown = np.zeros(size, dtype=old.dtype)
                grown[:old.size] = old
                setattr(self, name, grown)
        if need > MAX_LOAD * self._keys.size:
            used = self._keys != self._k.EMPTY
            old_keys, old_slots = self._keys[used], self._table_slots[used]
            self._new_table(int(need / GROWN_LOAD) + 1)
            self._k.insert_all(self._keys, self._table_slots, old_keys, old_slots)
        if self.n_revived + m > self._revived.size:
            grown = np.zeros(max(self._revived.size * 4 // 3, self.n_revived + m),
                             dtype=np.int64)
            grown[:self.n_revived] = self._revived[:self.n_revived]
            self._revived = grown

    # Reading theta.
    def slot(self, node, i):
        """Return the slot of entry (node, i); 0 when it is absent."""
        out = np.zeros(1, dtype=np.int64)
        self._k.lookup(self._keys, self._table_slots, node * self.n_features,
                       np.array([i], dtype=np.int64), out)
        return int(out[0])

    def preference_fn(self, idx, val):
        """Return z(j) = theta_j . x (the argument of eq. 8) for the nodes of one walk.

        Valid until the next ``accumulate`` (which may move the arrays).
        """
        keys, table_slots, theta, nf = self._keys, self._table_slots, self.theta, \
            self.n_features
        lookup = self._k.lookup
        idx = np.asarray(idx, dtype=np.int64)
        slots = np.empty(idx.size, dtype=np.int64)

        def z_of(j):
            # A node without entries has theta_j . x = 0: f_j = sigmoid(0) = 0.5 exactly.
            found = lookup(keys, table_slots, j * nf, idx, slots)
            return theta.take(slots).dot(val) if found else 0.0
        return z_of

    def preference(self, node, idx_list, val):
        """Return theta_j . x (the argument of eq. 8) for node j and sparse x = (idx, val)."""
        return float(self.preference_fn(idx_list, val)(node))

    @property
    def n_entries(self):
        """Return the number of stored (node, feature) entries."""
        return self.n_slots - 1

    @property
    def n_live(self):
        """Return the number of slots the trace updates touch (window and revived)."""
        return self.n_slots - self.w0 + self.n_revived

    # The trace rules (sec. 3.3 steps (6) and (7)).
    def accumulate(self, rows, coef, idx, val):
        """Sec. 3.3 step (6) with eq. (9): e_pi_ji <- coef_j x_i + e_pi_ji, creating entries.

        ``rows`` are the path's node ids, coef_j = y_j - f_j; (idx, val) is x(t). The rows
        are distinct and idx strictly increasing, so every entry is touched once. Absent
        entries get new slots at the end, row-major over (rows, idx).
        """
        rows = np.asarray(rows, dtype=np.int64)
        idx = np.asarray(idx, dtype=np.int64)
        coef = np.asarray(coef, dtype=np.float64)
        val = np.asarray(val, dtype=np.float64)
        self._reserve(rows.size * idx.size)
        self.n_slots, self.n_revived = self._k.accumulate(
            self._keys, self._table_slots, self.n_features, rows, coef, idx, val, self.e_pi,
            self.n_slots, self.w0, self._revived, self.n_revived, self._in_revived)
        if self.prune_tol > 0.0 and coef.size:
            self._peak = max(self._peak, float(np.abs(coef).max() * np.abs(val).max()))

    def update(self, alpha, delta, gamma, lam):
        """Sec. 3.3 steps (6) and (7) on the live traces (one pass); every PRUNE_EVERY, prune.

        (6) theta <- theta + alpha * delta * e_pi; (7) e_pi <- gamma * lambda * e_pi.
        """
        self._k.update(self.theta, self.e_pi, self.w0, self.n_slots, self._revived,
                       self.n_revived, alpha * delta, gamma * lam)
        self._decays += 1
        if self._decays % PRUNE_EVERY == 0:
            self.prune()

    def prune(self):
        """Zero the traces at or below the threshold; cut the window (departure, module doc)."""
        threshold = self.prune_tol * self._peak
        e = self.e_pi
        r = self._revived[:self.n_revived]
        dead = np.abs(e[r]) <= threshold
        gone = r[dead]
        e[gone] = 0.0
        self._in_revived[gone] = False
        r = r[~dead]
        w0, n = self.w0, self.n_slots
        cut = w0 + (n - w0) // 2
        front = e[w0:cut]
        live = w0 + np.flatnonzero(np.abs(front) > threshold)
        if cut > w0 and 2 * live.size <= cut - w0:
            keep = e[live]
            front[:] = 0.0
            e[live] = keep
            self._in_revived[live] = True
            r = np.concatenate((r, live))
            self.w0 = cut
        if r.size > self._revived.size:
            self._revived = np.zeros(2 * r.size, dtype=np.int64)
        self._revived[:r.size] = r
        self.n_revived = r.size

    def reset_trace(self):
        """Zero every trace (start of an episode)."""
        self.e_pi[self.w0:self.n_slots] = 0.0
        r = self._revived[:self.n_revived]
        self.e_pi[r] = 0.0
        self._in_revived[r] = False
        self.n_revived = 0
        self.w0 = self.n_slots

    # Inspection and state.
    def trace(self, node, i):
        """Return e_pi_ji (0 for an absent entry)."""
        return float(self.e_pi[self.slot(node, i)])

    def entries(self):
        """Return (nodes int64, features int64, theta float64) of the stored entries, by key."""
        used = self._keys != self._k.EMPTY
        keys, slots = self._keys[used], self._table_slots[used]
        order = np.argsort(keys)
        keys, slots = keys[order], slots[order]
        return keys // self.n_features, keys % self.n_features, self.theta[slots]

    def load(self, nodes, features, values):
        """Replace every entry by the given ones (theta only; traces are zeroed)."""
        nodes, features, values = _entries(nodes, features, values)
        if nodes.size and (nodes.min() < 0 or features.min() < 0
                           or features.max() >= self.n_features):
            raise ValueError(f'theta_nodes must be >= 0 and theta_features in '
                             f'[0, {self.n_features})')
        if not np.all(np.isfinite(values)):
            raise ValueError('theta has non-finite values')
        keys = nodes * self.n_features + features
        if np.unique(keys).size != keys.size:
            raise ValueError('theta_nodes/theta_features list an entry twice')
        self._clear(max(_INITIAL, keys.size + 1))
        self._k.insert_all(self._keys, self._table_slots, keys,
                           np.arange(1, keys.size + 1, dtype=np.int32))
        self.n_slots = self.w0 = keys.size + 1
        self.theta[1:self.n_slots] = values

    def nbytes(self):
        """Return the bytes held: the arrays of the entries, the table and the traces."""
        return sum(a.nbytes for a in (self.theta, self.e_pi, self._in_revived, self._revived,
                                      self._keys, self._table_slots))


class DenseNodeStore:
    """theta_ji and e_pi_ji of a small tree as (n_rows x n_features) float64 arrays.

    Node id j is row j - ``first`` (the tree's smallest id: 1, or N for the factored trees
    whose ids are k * N + d), for ids ``first`` .. ``first + n_rows - 1``. The interface and
    arithmetic are those of ``SparseNodeStore(prune_tol=0)`` (exact, no pruning), so both give
    the same bits: ``accumulate`` adds coef_j x_i to the path entries by fancy indexing (eq. 9,
    step (6)); ``update`` (steps (6), (7)) is dense array operations on the rows whose
    traces may be non-zero (the range of rows accumulated since the last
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
    def preference_fn(self, idx, val):
        """Return z(j) = theta_j . x (the argument of eq. 8) for the nodes of one walk."""
        theta_rows, first = self.theta_rows, self.first

        def z_of(j):
            return theta_rows[j - first].take(idx).dot(val)
        return z_of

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

    def update(self, alpha, delta, gamma, lam):
        """Sec. 3.3 steps (6) and (7) on the live rows.

        (6) theta <- theta + alpha * delta * e_pi; (7) e_pi <- gamma * lambda * e_pi.
        """
        lo, hi = self._lo, self._hi
        if lo < hi:
            scratch = self._scratch[lo:hi]
            np.multiply(self.e_pi[lo:hi], alpha * delta, out=scratch)
            self.theta[lo:hi] += scratch
            self.e_pi[lo:hi] *= gamma * lam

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
