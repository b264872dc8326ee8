"""The learner factory: policy, memory estimate and actor-critic for N joints (sec. 3.3-3.5, 5, 6).

Algorithms (``ALGORITHMS``):

* ``'btac'``: the binary-tree actor (sec. 3.2-3.3) over the grid of joint targets, in one of
  ``TREE_LAYOUTS`` ('alternating' is sec. 5's; 'sequential'; 'factored' is sec. 6's
  independent per-joint trees). Small trees (``is_dense_tree``: at most
  ``DENSE_TREE_MAX_ENTRIES`` parameters and ``DENSE_TREE_MAX_ACTIONS`` actions) are the dense
  ``BinaryTreePolicy`` of the 2-joint experiments; larger ones the implicit ``NdTreePolicy``,
  with a dense node store when its rows x features fit ``DENSE_STORE_MAX_ENTRIES`` (e.g. the
  factored trees at N = 8: 56 rows) and a sparse one otherwise (``uses_dense_store``);
* ``'flat'``: the flat Boltzmann actor over all prod(P) joint actions (sec. 3.5, eq. 10);
* ``'flat-factored'``: one Boltzmann actor per joint, pi the product (not in the paper).

``make_policy('btac', 'alternating', (8, 8), 140)`` is ``BinaryTreePolicy.grid((8, 8), 140,
order='alternating')`` and ``make_policy('flat', _, (8, 8), 140)`` is ``SoftmaxPolicy(64, 140)``:
the 2-joint learners of ``btac robot`` and the ROS learner, unchanged.
"""
import math
from typing import Any, Optional, Sequence, Union

from btac_ros.core.actor_critic import ActorCritic
from btac_ros.core.nd_tree_policy import LAYOUTS, NdTreePolicy, node_rows, uses_dense_store
from btac_ros.core.node_store import PRUNE_TOL
from btac_ros.core.softmax_policy import FactoredSoftmaxPolicy, SoftmaxPolicy
from btac_ros.core.settings import PAPER_ROBOT, PAPER_TASK
from btac_ros.core.state_coding import make_coder, state_point, STATE_CODINGS
from btac_ros.core.tree_policy import BinaryTreePolicy
from btac_ros.core.validation import check_positive_int, check_rate, check_shape

ALGORITHMS = ('btac', 'flat', 'flat-factored')
TREE_LAYOUTS = LAYOUTS
__all__ = ['ALGORITHMS', 'TREE_LAYOUTS', 'STATE_CODINGS', 'make_policy', 'make_agent',
           'make_coder', 'state_point', 'estimate_actor_mb', 'check_actor_memory']

DENSE_TREE_MAX_ENTRIES = 1 << 16
"""Trees with at most this many theta entries (nodes x features) are dense arrays..."""
DENSE_TREE_MAX_ACTIONS = 1 << 12
"""... and at most this many actions (BinaryTreePolicy keeps path tables per action)."""
BYTES_PER_SPARSE_ENTRY = 50
"""Upper estimate of a sparse entry's bytes: theta, trace and revived flag (17, up to 4/3 x
while the arrays grow) and its hash-table place (12 bytes at 45-80 % load)."""
_DENSE_ARRAYS = 3  # theta, e_pi and the update's scratch array, float64 each
Policy = Union[SoftmaxPolicy, FactoredSoftmaxPolicy, NdTreePolicy, BinaryTreePolicy]
"""The actor's policy types: flat, per-joint softmax, or a binary tree."""


def _check(algorithm, layout):
    if algorithm not in ALGORITHMS:
        raise ValueError(f'algorithm must be one of {", ".join(ALGORITHMS)}, got {algorithm!r}')
    if layout not in TREE_LAYOUTS:
        raise ValueError(f'tree_layout must be one of {", ".join(TREE_LAYOUTS)}, got '
                         f'{layout!r}')


def _tree_nodes(layout, shape):
    return sum(n - 1 for n in shape) if layout == 'factored' else math.prod(shape) - 1


def is_dense_tree(layout: str, shape: Sequence[int], n_features: int) -> bool:
    """Return True when 'btac' over ``shape`` uses the dense ``BinaryTreePolicy``."""
    return _tree_nodes(layout, shape) * n_features <= DENSE_TREE_MAX_ENTRIES \
        and math.prod(shape) <= DENSE_TREE_MAX_ACTIONS


def make_policy(algorithm: str, layout: str, shape: Sequence[int], n_features: int, *,
                prune_tol: float = PRUNE_TOL) -> Policy:
    """Return the actor's policy over the joint-target grid ``shape`` (P_1, ..., P_N).

    ``layout`` (one of TREE_LAYOUTS) matters for 'btac' only. ``prune_tol`` is the sparse
    store's trace pruning (``node_store``; 0 = exact), used by large trees only: the
    ``NdTreePolicy`` picks its store ('auto': dense when rows x n_features <=
    ``DENSE_STORE_MAX_ENTRIES``, exact; else sparse).
    """
    _check(algorithm, layout)
    shape = check_shape(shape)
    n_features = check_positive_int(n_features, 'n_features')
    if algorithm == 'flat':
        return SoftmaxPolicy(math.prod(shape), n_features)
    if algorithm == 'flat-factored':
        return FactoredSoftmaxPolicy(shape, n_features)
    if not is_dense_tree(layout, shape, n_features):
        return NdTreePolicy(shape, n_features, layout, prune_tol=prune_tol)
    if layout == 'factored':
        return BinaryTreePolicy.factored(shape, n_features)
    return BinaryTreePolicy.grid(shape, n_features, order=layout)


def estimate_actor_mb(algorithm: str, layout: str, shape: Sequence[int], n_features: int, *,
                      n_active: Optional[int] = None, steps: Optional[int] = None) -> float:
    """Return the estimated actor memory in MB (10^6 bytes): theta, e_pi and helpers.

    Dense actors: rows x n_features x 3 float64 arrays (theta, e_pi, scratch), rows = prod(P)
    ('flat'), sum(P) ('flat-factored') or the tree's nodes ('btac', small trees; plus the
    BinaryTreePolicy path tables, prod(P) x (depth x 17 + 8) bytes). ``NdTreePolicy`` with a
    dense store: rows x n_features x (3 float64 arrays + 1 byte of the touched mask). Sparse
    trees grow with the run: at most ``steps`` x depth x ``n_active`` entries (capped at
    nodes x n_features) of BYTES_PER_SPARSE_ENTRY each; ``n_active`` is the coder's (default
    n_features, an upper bound: pass the coder's), ``steps`` the run length (default sec. 5's
    3000).
    """
    _check(algorithm, layout)
    shape = check_shape(shape)
    n_features = check_positive_int(n_features, 'n_features')
    if algorithm == 'flat':
        return math.prod(shape) * n_features * _DENSE_ARRAYS * 8 / 1e6
    if algorithm == 'flat-factored':
        return sum(shape) * n_features * _DENSE_ARRAYS * 8 / 1e6
    nodes = _tree_nodes(layout, shape)
    depths = [(n - 1).bit_length() for n in shape]
    if is_dense_tree(layout, shape, n_features):
        depth = sum(depths)
        tables = math.prod(shape) * (depth * 17 + 8)   # path nodes, y, mask; path_len
        return (nodes * n_features * _DENSE_ARRAYS * 8 + tables) / 1e6
    if uses_dense_store(layout, shape, n_features):
        return node_rows(layout, shape)[1] * n_features * (_DENSE_ARRAYS * 8 + 1) / 1e6
    n_active = n_features if n_active is None else check_positive_int(n_active, 'n_active')
    steps = PAPER_TASK.steps if steps is None else check_positive_int(steps, 'steps')
    entries = min(nodes * n_features, steps * sum(depths) * min(n_active, n_features))
    return entries * BYTES_PER_SPARSE_ENTRY / 1e6


def check_actor_memory(algorithm: str, layout: str, shape: Sequence[int], n_features: int,
                       max_actor_mb: float, *, n_active: Optional[int] = None,
                       steps: Optional[int] = None) -> float:
    """Raise ValueError (one line, naming the estimate) when the actor exceeds max_actor_mb."""
    limit = check_rate(max_actor_mb, 'max_actor_mb')
    mb = estimate_actor_mb(algorithm, layout, shape, n_features, n_active=n_active, steps=steps)
    if mb > limit:
        what = f'{algorithm}' + (f' ({layout})' if algorithm == 'btac' else '')
        raise ValueError(f'max_actor_mb: the {what} actor over {"x".join(map(str, shape))} '
                         f'actions and {n_features} features needs about {mb:.0f} MB '
                         f'(> {limit:g} MB)')
    return mb


def make_agent(algorithm: str, layout: str, shape: Sequence[int], n_features: int, *,
               rates: Any = PAPER_ROBOT, rng: Any = None,
               prune_tol: float = PRUNE_TOL) -> ActorCritic:
    """Return the ``ActorCritic`` with ``make_policy``'s actor and the rates of ``rates``.

    ``rates``: any object with gamma, alpha_v, alpha_pi, lambda_v, lambda_pi (a
    ``RobotSettings``, default the sec. 5 values, or a node config); ``rng``: Generator or
    seed of the actor's sampling.
    """
    policy = make_policy(algorithm, layout, shape, n_features, prune_tol=prune_tol)
    return ActorCritic(policy, policy.n_features, gamma=rates.gamma, alpha_v=rates.alpha_v,
                       alpha_pi=rates.alpha_pi, lambda_v=rates.lambda_v,
                       lambda_pi=rates.lambda_pi, rng=rng)
