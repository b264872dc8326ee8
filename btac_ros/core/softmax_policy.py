"""Flat Boltzmann (softmax) policy (paper sec. 3.5, eq. 10).

Pr(a_k|s) = exp(theta_k . x) / sum_j exp(theta_j . x), computed after
subtracting the largest preference (numerically stable). The eligibility is
e_pi_ji = (1[j = k] - Pr(a_j|s)) x_i for the chosen action a_k: every row j
is touched, so a step costs O(m * active features), against O(log m) for the
tree. Same interface as ``BinaryTreePolicy``.

``FactoredSoftmaxPolicy`` ('flat-factored'): one such Boltzmann policy per joint of an action
grid, pi(a|s) = prod_d Pr_d(a_d|s) (what a MultiDiscrete policy is). Not in the paper (sec. 6
suggests independent trees per action dimension; this is the flat counterpart). ln pi is a sum,
so the eligibility is sec. 3.5's per joint: e_pi_(d,j)i = (1[j = a_d] - Pr_d(j|s)) x_i.
"""
import math

import numpy as np

from btac_ros.core.validation import as_rng, check_action, check_features, \
    check_n_actions, check_positive_int, check_shape


class SoftmaxPolicy:
    """Boltzmann policy over ``n_actions`` with theta of shape (n_actions, n_features).

    ``sample`` takes one ``u = rng.random()`` per call (inverse-CDF sampling):
    action k for u in [c_(k-1), c_k), c the cumulative sums of Pr.
    """

    def __init__(self, n_actions, n_features):
        self.n_actions = check_n_actions(n_actions)
        self.n_features = check_positive_int(n_features, 'n_features')
        self.shape = (self.n_actions,)
        self.theta = np.zeros((self.n_actions, self.n_features))
        self._rows = np.arange(self.n_actions)

    def probs_sparse(self, idx, val):
        """Return Pr(a_k|s) for every k (eq. 10); x already checked."""
        pref = self.theta[:, idx] @ val
        p = np.exp(pref - pref.max())
        return p / p.sum()

    def probs(self, x):
        """Return Pr(a|s) for every action a (float64[n_actions], sums to 1)."""
        return self.probs_sparse(*check_features(x, self.n_features))

    def log_prob(self, x, action):
        """Return ln Pr(action|s) = theta_k . x - logsumexp_j(theta_j . x)."""
        idx, val = check_features(x, self.n_features)
        a = check_action(action, self.n_actions)
        pref = self.theta[:, idx] @ val
        top = pref.max()
        return float(pref[a] - top - np.log(np.exp(pref - top).sum()))

    def eligibility_from_probs(self, p, action):
        """Return (rows, coef) with coef_j = 1[j = k] - Pr(a_j|s) (sec. 3.5); e_pi = coef x."""
        coef = -p
        coef[action] += 1.0
        return self._rows, coef

    def eligibility_sparse(self, idx, val, action):
        """Return (rows, coef) of the eligibility of ``action``; x already checked."""
        return self.eligibility_from_probs(self.probs_sparse(idx, val), action)

    def eligibility(self, x, action):
        """Return (rows, coef): d ln Pr(action|s) / d theta = outer(coef, x) on rows."""
        idx, val = check_features(x, self.n_features)
        return self.eligibility_sparse(idx, val, check_action(action, self.n_actions))

    def sample_sparse(self, idx, val, rng):
        """Return (action, rows, coef): an action drawn from eq. (10) and its eligibility."""
        p = self.probs_sparse(idx, val)
        action = min(int(np.searchsorted(np.cumsum(p), rng.random(), side='right')),
                     self.n_actions - 1)
        rows, coef = self.eligibility_from_probs(p, action)
        return action, rows, coef

    def sample(self, x, rng=None):
        """Return (action, rows, coef) for dense or sparse ``x``."""
        idx, val = check_features(x, self.n_features)
        return self.sample_sparse(idx, val, as_rng(rng))


def _softmax(pref):
    """Return exp(pref - max) / sum (eq. 10, numerically stable)."""
    p = np.exp(pref - pref.max())
    return p / p.sum()


class FactoredSoftmaxPolicy:
    """Per-joint Boltzmann policies over an action grid of ``shape`` (module docstring).

    theta has one row per joint value: rows ``offsets[d] .. offsets[d] + P_d - 1`` are joint
    d's (sum_d P_d rows). The flat action is row-major over ``shape``. ``sample`` takes one
    ``u = rng.random()`` per joint with P_d >= 2, in joint order, inverse-CDF as
    ``SoftmaxPolicy``.
    """

    def __init__(self, shape, n_features):
        self.shape = check_shape(shape)
        self.n_features = check_positive_int(n_features, 'n_features')
        self.n_actions = math.prod(self.shape)
        self.strides = tuple(math.prod(self.shape[d + 1:]) for d in range(len(self.shape)))
        self.offsets = tuple(int(o) for o in np.cumsum((0,) + self.shape[:-1]))
        self.theta = np.zeros((sum(self.shape), self.n_features))
        self._rows = np.arange(self.theta.shape[0])

    def joint_probs_sparse(self, idx, val):
        """Return [Pr_d(.|s)] per joint d (eq. 10 on joint d's rows); x already checked."""
        pref = self.theta[:, idx] @ val
        return [_softmax(pref[o:o + n]) for o, n in zip(self.offsets, self.shape)]

    def probs_sparse(self, idx, val):
        """Return pi(a|s) = prod_d Pr_d(a_d|s) for every flat action a (small grids)."""
        pi = np.ones(1)
        for p in self.joint_probs_sparse(idx, val):
            pi = np.multiply.outer(pi, p).ravel()
        return pi

    def probs(self, x):
        """Return pi(a|s) for every action a (float64[n_actions], sums to 1)."""
        return self.probs_sparse(*check_features(x, self.n_features))

    def log_prob(self, x, action):
        """Return ln pi(action|s) = sum_d ln Pr_d(a_d|s)."""
        idx, val = check_features(x, self.n_features)
        a = check_action(action, self.n_actions)
        pref = self.theta[:, idx] @ val
        total = 0.0
        for o, n, stride in zip(self.offsets, self.shape, self.strides):
            p = pref[o:o + n]
            top = p.max()
            total += float(p[a // stride % n] - top - np.log(np.exp(p - top).sum()))
        return total

    def _coef(self, probs, coords):
        coef = -np.concatenate(probs)
        for o, k in zip(self.offsets, coords):
            coef[o + k] += 1.0
        return coef

    def eligibility_sparse(self, idx, val, action):
        """Return (rows, coef): all rows, coef_(d,j) = 1[j = a_d] - Pr_d(j|s) (sec. 3.5)."""
        coords = [action // s % n for s, n in zip(self.strides, self.shape)]
        return self._rows, self._coef(self.joint_probs_sparse(idx, val), coords)

    def eligibility(self, x, action):
        """Return (rows, coef): d ln pi(action|s) / d theta = outer(coef, x) on rows."""
        idx, val = check_features(x, self.n_features)
        return self.eligibility_sparse(idx, val, check_action(action, self.n_actions))

    def sample_sparse(self, idx, val, rng):
        """Return (action, rows, coef): a_d drawn from each Pr_d (eq. 10), its eligibility."""
        probs = self.joint_probs_sparse(idx, val)
        coords = []
        for p, n in zip(probs, self.shape):
            if n == 1:
                coords.append(0)
                continue
            coords.append(min(int(np.searchsorted(np.cumsum(p), rng.random(), side='right')),
                              n - 1))
        action = sum(k * s for k, s in zip(coords, self.strides))
        return action, self._rows, self._coef(probs, coords)

    def sample(self, x, rng=None):
        """Return (action, rows, coef) for dense or sparse ``x``."""
        idx, val = check_features(x, self.n_features)
        return self.sample_sparse(idx, val, as_rng(rng))
