"""Linear critic V(s) = w . x with TD(lambda) and accumulating traces.

Paper eq. (7) and Fig. 3 steps (2), (3), (5) = sec. 3.3 steps (4), (5), (7).
The update rules are small functions so the learners share them and tests
can check each one. Features x are sparse ``(idx, val)`` pairs (see
``btac_ros.core.validation``); traces and weights are dense arrays.
"""
import numpy as np

from btac_ros.core.validation import check_features, check_positive_int, check_rate


def td_error(r, v, v_next, gamma):
    """Return the TD error, eq. (3): delta = r + gamma * V(s_{t+1}) - V(s_t).

    Pass ``v_next = 0`` for a terminal s_{t+1} (V(terminal) = 0).
    """
    return r + gamma * v_next - v


def accumulate_trace(e_v, idx, val):
    """Accumulate the critic trace, sec. 3.3 step (5): e_v_i <- x_i + e_v_i (e_v_i = x_i).

    Only the active features idx are touched, in place.
    """
    e_v[idx] += val


def apply_update(param, alpha, delta, trace, scratch=None):
    """Gradient step of Fig. 3 steps (3)/(4): param <- param + alpha * delta * trace, in place.

    ``scratch`` (optional, shaped like ``param``) receives alpha * delta * trace,
    saving an allocation per step.
    """
    param += np.multiply(trace, alpha * delta, out=scratch)


def decay_trace(trace, gamma, lam):
    """Discount a trace, Fig. 3 step (5) / sec. 3.3 step (7): e <- gamma * lambda * e."""
    trace *= gamma * lam


class LinearCritic:
    """V(s) = sum_i w_i x_i (eq. 7), weights w and accumulating trace e_v, both zero at start."""

    def __init__(self, n_features, *, gamma=1.0, alpha_v=0.1, lambda_v=0.9):
        self.n_features = check_positive_int(n_features, 'n_features')
        self.gamma = check_rate(gamma, 'gamma', 0.0, 1.0)
        self.alpha_v = check_rate(alpha_v, 'alpha_v')
        self.lambda_v = check_rate(lambda_v, 'lambda_v', 0.0, 1.0)
        self.w = np.zeros(self.n_features)
        self.e_v = np.zeros(self.n_features)
        self._scratch = np.empty(self.n_features)

    def value_sparse(self, idx, val):
        """Return V(s) = w . x for checked sparse x (eq. 7)."""
        return float(self.w.take(idx).dot(val))

    def value(self, x):
        """Return V(s) = w . x for dense or sparse x (eq. 7)."""
        return self.value_sparse(*check_features(x, self.n_features))

    def reset_trace(self):
        """Zero the trace (start of an episode)."""
        self.e_v.fill(0.0)

    def update(self, delta, idx, val):
        """TD(lambda) update for s_t with features (idx, val), sec. 3.3 steps (5) and (7).

        e_v <- x_t + e_v;  w <- w + alpha_v * delta * e_v;  e_v <- gamma * lambda_v * e_v.
        """
        accumulate_trace(self.e_v, idx, val)
        apply_update(self.w, self.alpha_v, delta, self.e_v, self._scratch)
        decay_trace(self.e_v, self.gamma, self.lambda_v)
