"""Binary-tree policies over N-dimensional action grids, built implicitly (sec. 3.2-3.3, 5, 6).

A joint action is a = (a_1, ..., a_N), a_d in 0..P_d-1 (per-joint positions may differ), with
the flat index row-major as in ``tree_policy`` (``ravel_multi_index``). A full tree has
prod(P) - 1 nodes, so no table per node or per action is built: a node is the box of joint
values still possible, lo_d <= a_d < lo_d + size_d, reached from the root, and its children are
computed on the fly. Its id is the heap key of its path: root 1, the branch-1 child of key k is
2k, the branch-0 child 2k + 1.

Node stores (``store``): a tree whose node ids fit ``n_rows`` rows with n_rows x n_features <=
``DENSE_STORE_MAX_ENTRIES`` keeps theta and e_pi in 2-D arrays (``DenseNodeStore``; e.g. the
factored trees: ids k * N + d, k < 2^max depth, so n_rows = (2^max depth - 1) N, 56 at N = 8,
P = 8); a larger one keeps only the parameters of nodes ever on a path (``SparseNodeStore``).
The dense store is exact: it equals ``SparseNodeStore(prune_tol=0)`` bit for bit.

Layouts (``layout``):

* ``'alternating'``: the node at depth t splits joint t mod N, or the next one (cyclically) with
  more than one value left: sec. 5's tree for two joints ("the decisions for joint 1 and 2 are
  assigned alternately to the layers"), generalised to N joints;
* ``'sequential'``: every decision of joint 1, then of joint 2, ...;
* ``'factored'``: N independent ordered trees, one per joint with P_d >= 2 (sec. 6: "arrange
  independent binary trees for each action dimension"); pi(a|s) = prod_d pi_d(a_d|s). The node
  id of heap key k in joint d's tree is k * N + d.

Every split sends the lower ceil(n / 2) of the n values left to branch 1, as
``tree_policy.grid_tree`` / ``factored_tree`` do, so on a small grid this is the same tree as
``BinaryTreePolicy.grid(shape, n, order=layout)`` / ``.factored(shape, n)`` (node for node,
tested bit for bit). The rules are the paper's: node j takes branch 1 with
f_j = sigmoid(theta_j . x) (eq. 8); pi(a|s) is the product of f_j or 1 - f_j along a's path
(eq. 4); the eligibility is e_pi_ji = (y_j - f_j) x_i on the path and 0 elsewhere (eq. 9).

Random draws, as ``BinaryTreePolicy`` (the contract that keeps results reproducible): per tree
(one, or one per joint with P_d >= 2 for 'factored', in joint order) ``rng.random(depth of that
tree)`` with depth = sum_d ceil(log2 P_d) (one tree) or ceil(log2 P_d), one uniform per node on
the path, root first; a leaf above the deepest level leaves the rest unused.
"""
import math

import numpy as np

from btac_ros.core.node_store import DenseNodeStore, PRUNE_TOL, SparseNodeStore
from btac_ros.core.tree_policy import sigmoid
from btac_ros.core.validation import as_rng, check_action, check_features, check_positive_int, \
    check_rate, check_shape

LAYOUTS = ('alternating', 'sequential', 'factored')
MAX_ENUMERATED_ACTIONS = 1 << 20  # ``probs`` lists every action only up to this many
STORES = ('auto', 'dense', 'sparse')
DENSE_STORE_MAX_ENTRIES = 1 << 19
"""'auto' picks the dense store up to this many rows x features (4 MB per array). Its trace
steps are dense passes over the live rows (every row once the traces have spread): about ten
times cheaper per entry than the sparse store's indexed updates of its live traces, but they
grow with the tree, the sparse store's with the live traces only. The factored trees at N = 8
cost about the same step in both stores with the 'hashed' coder (56 x 4096 entries) and far
less in the dense one with the 'pairs' coder (56 x 1820 entries); at N = 12 with 'pairs' (84 x
4290 entries, the example hexapod of docs/your_robot.md) the dense store saves about a ninth
of a ``btac robot`` step (benchmarks/bench_robot_file.py)."""


def _depth(n):
    """Return ceil(log2 n): the depth of a balanced halving tree over n values."""
    return (n - 1).bit_length()


def node_rows(layout, shape):
    """Return (first, n_rows): the node ids of the tree are first .. first + n_rows - 1.

    Internal heap keys are 1 .. 2^depth - 1; the factored ids k * N + d run from N to
    (2^max depth - 1) N + N - 1.
    """
    if layout == 'factored':
        n = len(shape)
        return n, ((1 << max(_depth(p) for p in shape)) - 1) * n
    return 1, (1 << sum(_depth(p) for p in shape)) - 1


def uses_dense_store(layout, shape, n_features):
    """Return True when store='auto' picks the ``DenseNodeStore`` (class docstring)."""
    return node_rows(layout, shape)[1] * n_features <= DENSE_STORE_MAX_ENTRIES


class NdTreePolicy:
    """Stochastic binary-tree policy over an action grid of ``shape``, theta in a node store.

    Same interface as ``BinaryTreePolicy`` (``sample_sparse``, ``probs``, ``log_prob``,
    ``eligibility``), except that theta lives in ``store`` and the path rows are node ids
    (heap keys, module docstring). ``store``: 'dense' (``DenseNodeStore``), 'sparse'
    (``SparseNodeStore``) or 'auto': dense when ``n_rows`` x n_features <=
    DENSE_STORE_MAX_ENTRIES. ``prune_tol`` is the sparse store's trace pruning (0 = exact);
    the dense store is always exact.
    """

    def __init__(self, shape, n_features, layout='alternating', prune_tol=PRUNE_TOL,
                 store='auto'):
        self.shape = check_shape(shape)
        self.n_features = check_positive_int(n_features, 'n_features')
        if layout not in LAYOUTS:
            raise ValueError(f'layout must be one of {", ".join(LAYOUTS)}, got {layout!r}')
        self.layout = layout
        self.n_dims = len(self.shape)
        self.n_actions = math.prod(self.shape)
        self.strides = tuple(math.prod(self.shape[d + 1:]) for d in range(self.n_dims))
        prune_tol = check_rate(prune_tol, 'prune_tol', 0.0, 1.0)
        if store not in STORES:
            raise ValueError(f'store must be one of {", ".join(STORES)}, got {store!r}')
        if layout == 'factored':
            # (joint d, P_d, stride_d, depth_d) of every joint with a decision to make.
            self.trees = tuple((d, n, self.strides[d], _depth(n))
                               for d, n in enumerate(self.shape) if n > 1)
            self.n_nodes = sum(n - 1 for n in self.shape)
            self.depth = sum(t[3] for t in self.trees)
        else:
            self.trees = ()
            self.n_nodes = self.n_actions - 1
            self.depth = sum(_depth(n) for n in self.shape)
        self._n_split = sum(1 for n in self.shape if n > 1)
        top = (2 << max(t[3] for t in self.trees)) * self.n_dims if self.trees \
            else 2 << self.depth
        if top * self.n_features >= 1 << 62:
            raise ValueError(f'a tree over {self.shape} with {self.n_features} features has '
                             f'node ids beyond the 2^62 keys of the store')
        first, self.n_rows = node_rows(layout, self.shape)
        if store == 'auto':
            store = 'dense' if uses_dense_store(layout, self.shape, self.n_features) \
                else 'sparse'
        self.dense = store == 'dense'
        self.store = DenseNodeStore(self.n_features, self.n_rows, first) if self.dense \
            else SparseNodeStore(self.n_features, prune_tol)

    # The implicit trees.
    def _joint(self, t, size):
        """Return the joint split at depth t (alternating or sequential; module docstring)."""
        n = self.n_dims
        d = t % n if self.layout == 'alternating' else 0
        while size[d] == 1:
            d = (d + 1) % n
        return d

    def path(self, action):
        """Return [(node id, y_j)] from the root(s) to ``action``'s leaf (eq. 4's path)."""
        coords = self.unravel(action)
        out = []
        if self.layout == 'factored':
            n = self.n_dims
            for d, size, _, _ in self.trees:
                lo, key = 0, 1
                while size > 1:
                    n1 = (size + 1) // 2
                    y = 1 if coords[d] < lo + n1 else 0
                    out.append((key * n + d, y))
                    lo, size = (lo, n1) if y else (lo + n1, size - n1)
                    key = 2 * key + 1 - y
            return out
        lo = [0] * self.n_dims
        size = list(self.shape)
        key, t, left = 1, 0, self._n_split
        while left:
            d = self._joint(t, size)
            n1 = (size[d] + 1) // 2
            y = 1 if coords[d] < lo[d] + n1 else 0
            out.append((key, y))
            if y:
                size[d] = n1
            else:
                lo[d] += n1
                size[d] -= n1
            left -= size[d] == 1
            key = 2 * key + 1 - y
            t += 1
        return out

    def unravel(self, action):
        """Return the grid coordinates of flat ``action`` (row-major over ``shape``)."""
        a = check_action(action, self.n_actions)
        return tuple(a // s % n for s, n in zip(self.strides, self.shape))

    # Sampling (sec. 3.3 step 3) and eligibility (eq. 9).
    def sample_sparse(self, idx, val, rng):
        """Walk from the root, computing f_j only on the path (sec. 3.3 step 3 (a)-(e)).

        Returns (action, rows, coef): rows = the visited node ids j, coef = y_j - f_j (eq. 9).
        f_j = sigmoid(theta_j . x) with theta_j . x computed as ``BinaryTreePolicy`` does
        (gathered values, then ``dot``), so both give the same bits.
        """
        z_of = self.store.preference_fn(idx, val)
        rows = []
        coef = []
        # One draw for every tree: the same numbers as one rng.random(depth_d) per tree.
        draws = rng.random(self.depth).tolist()
        if self.layout == 'factored':
            n = self.n_dims
            action = 0
            start = 0
            for d, size, stride, depth in self.trees:
                lo, key = 0, 1
                for u in draws[start:start + depth]:
                    j = key * n + d
                    f_j = sigmoid(z_of(j))
                    y_j = 1 if u < f_j else 0
                    rows.append(j)
                    coef.append(y_j - f_j)
                    n1 = (size + 1) // 2
                    lo, size = (lo, n1) if y_j else (lo + n1, size - n1)
                    if size == 1:
                        break
                    key = 2 * key + 1 - y_j
                action += lo * stride
                start += depth
        else:
            lo = [0] * self.n_dims
            size = list(self.shape)
            key, t, left = 1, 0, self._n_split
            alternating = self.layout == 'alternating'
            n = self.n_dims
            for u in draws:
                d = t % n if alternating else 0
                while size[d] == 1:
                    d = (d + 1) % n
                f_j = sigmoid(z_of(key))
                y_j = 1 if u < f_j else 0
                rows.append(key)
                coef.append(y_j - f_j)
                n1 = (size[d] + 1) // 2
                if y_j:
                    size[d] = n1
                else:
                    lo[d] += n1
                    size[d] -= n1
                if size[d] == 1:
                    left -= 1
                    if not left:
                        break
                key = 2 * key + 1 - y_j
                t += 1
            action = sum(c * s for c, s in zip(lo, self.strides))
        return action, np.array(rows, dtype=np.int64), np.array(coef)

    def sample(self, x, rng=None):
        """Return (action, rows, coef): a sampled action and its eligibility (eq. 9)."""
        idx, val = check_features(x, self.n_features)
        return self.sample_sparse(idx, val, as_rng(rng))

    def node_prob(self, node, x):
        """Return f_j = sigmoid(theta_j . x) of node id ``node`` (eq. 8)."""
        idx, val = check_features(x, self.n_features)
        return sigmoid(self.store.preference(node, idx.tolist(), val))

    def eligibility_sparse(self, idx, val, action):
        """Return (rows, coef) of ``action``: rows = path node ids, coef_j = y_j - f_j (eq. 9)."""
        idx_list = idx.tolist()
        path = self.path(action)
        rows = np.array([j for j, _ in path], dtype=np.int64)
        f = np.array([sigmoid(self.store.preference(j, idx_list, val)) for j, _ in path])
        return rows, np.array([y for _, y in path], dtype=np.float64) - f

    def eligibility(self, x, action):
        """Return (rows, coef) of d ln pi(action|s) / d theta_j = coef_j x on rows (eq. 9)."""
        idx, val = check_features(x, self.n_features)
        return self.eligibility_sparse(idx, val, action)

    def log_prob(self, x, action):
        """Return ln pi(action|s): sum over the path of ln f_j or ln(1 - f_j) (eq. 4)."""
        idx, val = check_features(x, self.n_features)
        idx_list = idx.tolist()
        total = 0.0
        for j, y in self.path(action):
            z = self.store.preference(j, idx_list, val)
            # ln f = -ln(1 + e^-z), ln(1 - f) = -ln(1 + e^z).
            total -= float(np.logaddexp(0.0, -z if y else z))
        return total

    # Exact probabilities of every action (small grids only).
    def probs_sparse(self, idx, val):
        """Return pi(a|s) for every flat action a, by a walk over the whole tree (eq. 4)."""
        if self.n_actions > MAX_ENUMERATED_ACTIONS:
            raise ValueError(f'probs lists every action; {self.n_actions} actions is more than '
                             f'{MAX_ENUMERATED_ACTIONS}')
        idx_list = idx.tolist()
        pref = self.store.preference
        if self.layout == 'factored':
            pi = np.ones(1)
            n = self.n_dims
            for d, size in enumerate(self.shape):
                p = np.ones(size)
                if size > 1:
                    stack = [(1, 0, size, 1.0)]
                    while stack:
                        key, lo, k, mass = stack.pop()
                        if k == 1:
                            p[lo] = mass
                            continue
                        f = sigmoid(pref(key * n + d, idx_list, val))
                        n1 = (k + 1) // 2
                        stack.append((2 * key, lo, n1, mass * f))
                        stack.append((2 * key + 1, lo + n1, k - n1, mass * (1.0 - f)))
                pi = np.multiply.outer(pi, p).ravel()
            return pi
        pi = np.zeros(self.n_actions)
        stack = [(1, (0,) * self.n_dims, self.shape, 0, 1.0)]
        while stack:
            key, lo, size, t, mass = stack.pop()
            if all(k == 1 for k in size):
                pi[sum(c * s for c, s in zip(lo, self.strides))] = mass
                continue
            d = self._joint(t, size)
            f = sigmoid(pref(key, idx_list, val))
            n1 = (size[d] + 1) // 2
            s1 = size[:d] + (n1,) + size[d + 1:]
            s0 = size[:d] + (size[d] - n1,) + size[d + 1:]
            l0 = lo[:d] + (lo[d] + n1,) + lo[d + 1:]
            stack.append((2 * key, lo, s1, t + 1, mass * f))
            stack.append((2 * key + 1, l0, s0, t + 1, mass * (1.0 - f)))
        return pi

    def probs(self, x):
        """Return pi(a|s) for every action a (float64[n_actions], sums to 1)."""
        return self.probs_sparse(*check_features(x, self.n_features))
