"""Binary-tree action selector (paper sec. 3.2-3.3, eqs. 4-9, Figs. 4, 5, 9).

A stochastic binary decision tree over ``m`` actions has ``m - 1`` nodes. Node j
takes branch 1 with probability ``f_j = sigmoid(theta_j . x)`` (eq. 8) and
branch 0 with ``1 - f_j``; the leaf reached is the action. So ``pi(a|s)`` is the
product of ``f_j`` or ``1 - f_j`` over the path to ``a`` (eq. 4), and the
eligibility ``d ln pi / d theta_ji`` is ``(y_j - f_j) x_i`` on that path and 0
elsewhere (eq. 9), ``y_j`` the outcome (branch) taken at node j.

Representation shared by every layout (``TreeStructure``):

* ``children[j, y]``: the child reached from node j on outcome y: a node index
  >= 0, or ``-(leaf + 1)`` for a leaf;
* ``roots``: one root per tree (one tree, or one per action dimension for the
  factored policy); action ``a = sum_t leaf_t * strides[t]``.
* Nodes are numbered breadth-first from the root, the branch-1 child before
  the branch-0 child, so for four ordered actions node 0 is the paper's f_1,
  node 1 is f_2 and node 2 is f_3, and pi matches eq. (4):
  ``pi = (f1 f2, f1 (1 - f2), (1 - f1) f3, (1 - f1)(1 - f3))``.

Every split sends the first ``ceil(n / 2)`` of a group (lower labels, lower
coordinates) to branch 1 and the rest to branch 0; this is how Fig. 5's
trees for 6 and 7 actions are balanced here (the figure is not legible in
the text). Flat action indices of an action grid of shape ``(n_1, ..., n_D)``
are row-major (numpy's ``ravel_multi_index``): ``a = i_1 * n_2 + i_2`` for
``(n_1, n_2)``. With ``theta = 0`` every ``f_j = 1/2``, so pi is uniform only
when every leaf has the same depth (m a power of two).

Layouts: ``ordered_tree`` (neighbouring actions share subtrees),
``random_tree`` (a random permutation of the labels, Fig. 9),
``labelled_tree`` (given leaf labels), ``grid_tree`` (action grids;
``'alternating'`` splits dimension 0, then 1, ... layer by layer as in sec. 5,
``'sequential'`` splits dimension 0 fully before dimension 1), ``factored_tree``
(one independent tree per dimension, sec. 6; pi is the product) and
``points_tree`` (actions as points: recursive halving along the widest
dimension).
"""
from collections import deque
from dataclasses import dataclass
import math

import numpy as np

from btac_ros.core.validation import as_rng, check_action, check_features, \
    check_n_actions, check_positive_int, check_shape


@dataclass(frozen=True)
class TreeStructure:
    """A forest of binary trees; see the module docstring for the encoding."""

    children: np.ndarray
    roots: tuple
    strides: tuple
    shape: tuple


def sigmoid(z):
    """Return f = 1 / (1 + exp(-z)) for a float z without overflow (eq. 8)."""
    if z >= 0.0:
        return 1.0 / (1.0 + math.exp(-z))
    e = math.exp(z)
    return e / (1.0 + e)


def sigmoid_array(z):
    """Return f = 1 / (1 + exp(-z)) elementwise without overflow (eq. 8)."""
    return np.exp(-np.logaddexp(0.0, -z))


def _bfs_tree(leaves, split):
    """Build one tree over ``leaves`` breadth-first; return its children rows.

    ``split(group, depth) -> (branch1_group, branch0_group)``, both non-empty.
    """
    rows = []
    queue = deque([(list(leaves), None, 0, 0)])
    while queue:
        group, parent, branch, depth = queue.popleft()
        if len(group) == 1:
            code = -(int(group[0]) + 1)
        else:
            code = len(rows)
            rows.append([0, 0])
            g1, g0 = split(group, depth)
            if not g1 or not g0:
                raise ValueError('a split must give two non-empty groups')
            queue.append((g1, code, 1, depth + 1))
            queue.append((g0, code, 0, depth + 1))
        if parent is not None:
            rows[parent][branch] = code
    return rows


def _halve(group, depth):
    n1 = (len(group) + 1) // 2
    return group[:n1], group[n1:]


def _single(rows, shape):
    children = np.array(rows, dtype=np.int64).reshape(-1, 2)
    return TreeStructure(children, (0,), (1,), shape)


def labelled_tree(labels):
    """Return a balanced tree whose leaves, branch-1-first, carry ``labels``.

    ``labels`` is a permutation of ``0..m-1``; ``labels[p]`` is the action at
    leaf position p (position 0 is reached by always taking branch 1).
    """
    labels = np.asarray(labels)
    m = check_n_actions(labels.size, 'number of labels')
    if labels.ndim != 1 or not np.issubdtype(labels.dtype, np.integer) \
            or not np.array_equal(np.sort(labels), np.arange(m)):
        raise ValueError(f'labels must be a permutation of 0..{m - 1}, got {labels.tolist()}')
    return _single(_bfs_tree(labels.tolist(), _halve), (m,))


def ordered_tree(n_actions):
    """Return the balanced tree over actions 0..m-1 in order (neighbours share subtrees)."""
    m = check_n_actions(n_actions)
    return labelled_tree(np.arange(m))


def random_tree(n_actions, rng=None):
    """Return a balanced tree over a random permutation of the actions (Fig. 9)."""
    m = check_n_actions(n_actions)
    return labelled_tree(as_rng(rng).permutation(m))


def grid_tree(shape, order='alternating'):
    """Return a tree over an action grid of ``shape`` (flat actions row-major).

    ``order='alternating'``: the node at depth d splits dimension ``d mod D``
    (the next one with more than one value left, cyclically), as the paper's
    sec. 5 tree for 8 x 8 joint targets: joint 1, joint 2, joint 1, ...
    ``order='sequential'``: split dimension 0 until it is resolved, then 1, ...
    Each split sends the lower ``ceil(k / 2)`` of the k values left to branch 1.
    """
    shape = check_shape(shape)
    if order not in ('alternating', 'sequential'):
        raise ValueError(f"order must be 'alternating' or 'sequential', got {order!r}")
    coords = np.array(np.unravel_index(np.arange(int(np.prod(shape))), shape)).T
    n_dims = len(shape)

    def split(group, depth):
        c = coords[group]
        start = depth % n_dims if order == 'alternating' else 0
        for step in range(n_dims):
            d = (start + step) % n_dims
            values = np.unique(c[:, d])
            if values.size > 1:
                break
        lower = values[:(values.size + 1) // 2]
        in1 = np.isin(c[:, d], lower)
        return [g for g, b in zip(group, in1) if b], [g for g, b in zip(group, in1) if not b]

    return _single(_bfs_tree(range(coords.shape[0]), split), shape)


def factored_tree(shape):
    """Return one independent ordered tree per dimension of ``shape`` (sec. 6).

    pi(a) is the product of the trees' leaf probabilities; the flat action is
    row-major over the per-dimension leaves. Nodes of tree t follow those of
    trees 0..t-1; a dimension of size 1 gets no tree.
    """
    shape = check_shape(shape)
    strides = np.cumprod((1,) + shape[::-1])[:-1][::-1]
    rows, roots, used = [], [], []
    for n, stride in zip(shape, strides):
        if n == 1:
            continue
        offset = len(rows)
        tree = _bfs_tree(range(n), _halve)
        rows.extend([[c + offset if c >= 0 else c for c in row] for row in tree])
        roots.append(offset)
        used.append(int(stride))
    children = np.array(rows, dtype=np.int64).reshape(-1, 2)
    return TreeStructure(children, tuple(roots), tuple(used), shape)


def points_tree(points):
    """Return a tree over actions given as points (m x D): recursive halving.

    Each node splits its group along the dimension of widest spread (max - min;
    the lowest such dimension on ties), sending the ``ceil(n / 2)`` points with
    the lowest coordinate (ties by action index) to branch 1.
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim == 1:
        points = points[:, None]
    if points.ndim != 2 or points.shape[1] == 0:
        raise ValueError(f'points must have shape (m, D), got {points.shape}')
    m = check_n_actions(points.shape[0], 'number of points')
    if not np.all(np.isfinite(points)):
        raise ValueError('points has non-finite values')

    def split(group, depth):
        p = points[group]
        d = int(np.argmax(p.max(axis=0) - p.min(axis=0)))
        order = sorted(range(len(group)), key=lambda i: (p[i, d], group[i]))
        return _halve([group[i] for i in order], depth)

    return _single(_bfs_tree(range(m), split), (m,))


def _check_structure(structure):
    children = np.asarray(structure.children)
    if children.ndim != 2 or children.shape[1] != 2 \
            or not np.issubdtype(children.dtype, np.integer):
        raise ValueError(f'tree children must be an integer array of shape (n, 2), got '
                         f'{children.dtype} {children.shape}')
    n_nodes = children.shape[0]
    if not structure.roots or any(not 0 <= r < n_nodes for r in structure.roots) \
            or (n_nodes and children.max() >= n_nodes):
        raise ValueError(f'tree roots and children must index nodes 0..{n_nodes - 1}')
    counts = []
    seen_nodes = set()
    for root in structure.roots:
        seen_leaves = []
        stack = [int(root)]
        while stack:
            node = stack.pop()
            if node in seen_nodes:
                raise ValueError('tree structure has a cycle or shared nodes')
            seen_nodes.add(node)
            for child in children[node]:
                if child >= 0:
                    stack.append(int(child))
                else:
                    seen_leaves.append(-int(child) - 1)
        if sorted(seen_leaves) != list(range(len(seen_leaves))):
            raise ValueError('tree leaves must be labelled 0..n-1 exactly once')
        counts.append(len(seen_leaves))
    if sum(c - 1 for c in counts) != n_nodes:
        raise ValueError('tree structure has unreachable or shared nodes')
    return counts


class BinaryTreePolicy:
    """Stochastic binary-tree policy; theta has one row of n_features per node.

    ``structure`` is a ``TreeStructure`` from a layout function, or an int m
    for the ordered tree (``BinaryTreePolicy(8, 140)``); the classmethods build
    each layout. ``theta`` starts at 0. ``x`` is dense or sparse (see
    ``btac_ros.core.validation``). Random draws: per tree (in
    ``structure.roots`` order) ``sample`` takes ``rng.random(depth of that
    tree)`` and uses the uniforms in order, one per node on the path, root
    first (a leaf above the deepest level leaves the rest unused).
    """

    def __init__(self, structure, n_features):
        if not isinstance(structure, TreeStructure):
            structure = ordered_tree(structure)
        self.structure = structure
        self.n_features = check_positive_int(n_features, 'n_features')
        leaves_per_tree = _check_structure(structure)
        self.shape = structure.shape
        self.n_actions = int(np.prod(leaves_per_tree))
        if self.n_actions != int(np.prod(self.shape)):
            raise ValueError('structure.shape does not match the number of leaves')
        self.n_nodes = structure.children.shape[0]
        self.theta = np.zeros((self.n_nodes, self.n_features))
        self._children = [tuple(int(c) for c in row) for row in structure.children]
        self._build_paths(leaves_per_tree)

    # Layout constructors.
    @classmethod
    def ordered(cls, n_actions, n_features):
        """Balanced tree over actions in order."""
        return cls(ordered_tree(n_actions), n_features)

    @classmethod
    def random(cls, n_actions, n_features, rng=None):
        """Balanced tree over randomly labelled actions (Fig. 9)."""
        return cls(random_tree(n_actions, rng), n_features)

    @classmethod
    def from_labels(cls, labels, n_features):
        """Balanced tree with the given leaf labels."""
        return cls(labelled_tree(labels), n_features)

    @classmethod
    def grid(cls, shape, n_features, order='alternating'):
        """Tree over an action grid; ``order`` 'alternating' (sec. 5) or 'sequential'."""
        return cls(grid_tree(shape, order), n_features)

    @classmethod
    def factored(cls, shape, n_features):
        """One independent tree per action dimension (sec. 6)."""
        return cls(factored_tree(shape), n_features)

    @classmethod
    def from_points(cls, points, n_features):
        """Tree over actions given as points, halving the widest dimension."""
        return cls(points_tree(points), n_features)

    def _build_paths(self, leaves_per_tree):
        tree_paths = []
        for root in self.structure.roots:
            paths = {}
            stack = [(root, [])]
            while stack:
                node, path = stack.pop()
                for y in (0, 1):
                    child = self._children[node][y]
                    if child >= 0:
                        stack.append((child, path + [(node, y)]))
                    else:
                        paths[-child - 1] = path + [(node, y)]
            tree_paths.append(paths)
        self._tree_depths = [max(len(p) for p in paths.values()) for paths in tree_paths]
        depth = sum(self._tree_depths)
        m = self.n_actions
        self.path_nodes = np.zeros((m, depth), dtype=np.int64)
        self.path_y = np.zeros((m, depth))
        self.path_mask = np.zeros((m, depth), dtype=bool)
        for a in range(m):
            path = []
            for paths, stride, n in zip(tree_paths, self.structure.strides, leaves_per_tree):
                path += paths[(a // stride) % n]
            self.path_nodes[a, :len(path)] = [j for j, _ in path]
            self.path_y[a, :len(path)] = [y for _, y in path]
            self.path_mask[a, :len(path)] = True
        self.path_len = self.path_mask.sum(axis=1)

    def unravel(self, action):
        """Return the grid coordinates of flat ``action`` (row-major over ``shape``)."""
        return tuple(int(i) for i in np.unravel_index(
            check_action(action, self.n_actions), self.shape))

    # Exact probabilities (vectorised over nodes and actions).
    def node_probs_sparse(self, idx, val):
        """Return f_j = sigmoid(theta_j . x) for every node j (eq. 8); x checked."""
        return sigmoid_array(self.theta[:, idx] @ val)

    def probs_sparse(self, idx, val):
        """Return pi(a|s) for every a: product over a's path of f_j or 1 - f_j (eq. 4)."""
        f = self.node_probs_sparse(idx, val)[self.path_nodes]
        branch = np.where(self.path_y == 1.0, f, 1.0 - f)
        return np.where(self.path_mask, branch, 1.0).prod(axis=1)

    def probs(self, x):
        """Return pi(a|s) for every action a (float64[n_actions], sums to 1)."""
        return self.probs_sparse(*check_features(x, self.n_features))

    def log_prob(self, x, action):
        """Return ln pi(action|s), summed per node in log space."""
        idx, val = check_features(x, self.n_features)
        a = check_action(action, self.n_actions)
        n = self.path_len[a]
        nodes = self.path_nodes[a, :n]
        z = self.theta[nodes][:, idx] @ val
        # ln f = -ln(1 + e^-z), ln(1 - f) = -ln(1 + e^z).
        return float(-np.logaddexp(0.0, np.where(self.path_y[a, :n] == 1.0, -z, z)).sum())

    # Eligibility (eq. 9) and sampling (sec. 3.3 step 3).
    def eligibility_sparse(self, idx, val, action):
        """Return (rows, coef): e_pi = coef[r] * x on rows, 0 elsewhere (eq. 9).

        rows are the path nodes j of ``action`` and coef_j = y_j - f_j.
        """
        n = self.path_len[action]
        nodes = self.path_nodes[action, :n]
        f_j = sigmoid_array(self.theta[nodes][:, idx] @ val)
        return nodes, self.path_y[action, :n] - f_j

    def eligibility(self, x, action):
        """Return (rows, coef) of d ln pi(action|s) / d theta = outer(coef, x) on rows."""
        idx, val = check_features(x, self.n_features)
        return self.eligibility_sparse(idx, val, check_action(action, self.n_actions))

    def sample_sparse(self, idx, val, rng):
        """Walk from the root, computing f_j only on the path (sec. 3.3 step 3 (a)-(e)).

        Returns (action, rows, coef) with the eligibility of eq. (9) on the path:
        rows = visited nodes j, coef = y_j - f_j. Cost O(depth * active features).
        """
        theta = self.theta
        children = self._children
        rows = []
        coef = []
        action = 0
        for root, stride, depth in zip(self.structure.roots, self.structure.strides,
                                       self._tree_depths):
            node = root
            for u in rng.random(depth).tolist():
                f_j = sigmoid(theta[node].take(idx).dot(val))
                y_j = 1 if u < f_j else 0
                rows.append(node)
                coef.append(y_j - f_j)
                child = children[node][y_j]
                if child < 0:
                    action += (-child - 1) * stride
                    break
                node = child
        return action, np.array(rows, dtype=np.int64), np.array(coef)

    def sample(self, x, rng=None):
        """Return (action, rows, coef): a sampled action and its eligibility (eq. 9)."""
        idx, val = check_features(x, self.n_features)
        return self.sample_sparse(idx, val, as_rng(rng))
