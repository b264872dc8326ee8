"""One learner factory: policies, state coders and actor-critics by name.

(Interface agreed between the engineers; the N-d trees, sparse store and N-d coders are
filled in by the core's tree work. Names used elsewhere: ALGORITHMS, TREE_LAYOUTS,
STATE_CODINGS, make_policy, make_coder, estimate_actor_mb.)
"""
import numpy as np

from btac_ros.core.softmax_policy import SoftmaxPolicy
from btac_ros.core.tile_coding import TileCoder
from btac_ros.core.tree_policy import BinaryTreePolicy

ALGORITHMS = ('btac', 'flat', 'flat-factored')
TREE_LAYOUTS = ('alternating', 'sequential', 'factored')
STATE_CODINGS = ('auto', 'tiles', 'hashed', 'pairs')


def make_coder(name, positions):
    """Return the state coder ``name`` over len(positions) joints."""
    if name == 'tiles':
        n = len(positions)
        return TileCoder(low=(0.0,) * n, high=(1.0,) * n)
    raise ValueError(f'state coding {name!r} is not available yet')


def make_policy(algorithm, layout, shape, n_features):
    """Return the actor's policy over the joint-action grid ``shape``."""
    shape = tuple(shape)
    if algorithm == 'flat':
        return SoftmaxPolicy(int(np.prod(shape)), n_features)
    if algorithm == 'btac':
        if layout == 'factored':
            return BinaryTreePolicy.factored(shape, n_features)
        return BinaryTreePolicy.grid(shape, n_features, order=layout)
    raise ValueError(f'algorithm {algorithm!r} is not available yet')


def estimate_actor_mb(algorithm, layout, shape, n_features):
    """Return the estimated memory of the dense actor (weights + traces) in MB."""
    m = int(np.prod(shape))
    rows = m if algorithm == 'flat' else m - 1
    return 2 * rows * n_features * 8 / 1e6
