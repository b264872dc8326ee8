"""Flat Boltzmann (softmax) policy (paper sec. 3.5, eq. 10).

Pr(a_k|s) = exp(theta_k . x) / sum_j exp(theta_j . x), computed after
subtracting the largest preference (numerically stable). The eligibility is
e_pi_ji = (1[j = k] - Pr(a_j|s)) x_i for the chosen action a_k: every row j
is touched, so a step costs O(m * active features), against O(log m) for the
tree. Same interface as ``BinaryTreePolicy``.
"""
import numpy as np

from btac_ros.core.validation import as_rng, check_action, check_features, \
    check_n_actions, check_positive_int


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
