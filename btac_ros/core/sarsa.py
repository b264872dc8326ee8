"""SARSA(lambda) with linear Q(s, a) = sum_i x_i w_ai and epsilon-greedy (paper sec. 3.5).

Update for (s_t, a_t, r_t, s_{t+1}, a_{t+1}), for all i (accumulating traces):
    delta = r_t + gamma Q(s_{t+1}, a_{t+1}) - Q(s_t, a_t)   (Q(terminal) = 0)
    e_{a_t i} <- x_i(t) + e_{a_t i}
    w_ai <- w_ai + alpha e_ai delta              for all a
    e_ai <- gamma lambda e_ai                     for all a
Defaults are the paper's: alpha = 0.1, epsilon = 0.1, lambda = 0.9, gamma = 1.
Weights and traces start at 0; traces are reset at ``start``. a_{t+1} is drawn
epsilon-greedily (see ``q_learning.epsilon_greedy``) before the update, from
the weights before the update; on truncation it is drawn only to bootstrap.
"""
import numpy as np

from btac_ros.core.critic import apply_update, decay_trace, td_error
from btac_ros.core.q_learning import epsilon_greedy, q_values
from btac_ros.core.validation import as_rng, check_features, check_n_actions, \
    check_positive_int, check_rate, check_reward, check_state_dict


def accumulate_q_trace(e, action, idx, val):
    """Sec. 3.5: e_{a_t i} <- x_i(t) + e_{a_t i}, on the active features only, in place."""
    e[action, idx] += val


class Sarsa:
    """Epsilon-greedy SARSA(lambda): ``start(x) -> a``, ``step(r, x_next, ...) -> a | None``.

    ``x`` dense or sparse as for ``ActorCritic``. ``state_dict`` holds 'w'.
    """

    def __init__(self, n_actions, n_features, *, alpha=0.1, epsilon=0.1, lambda_=0.9,
                 gamma=1.0, rng=None):
        self.n_actions = check_n_actions(n_actions)
        self.n_features = check_positive_int(n_features, 'n_features')
        self.alpha = check_rate(alpha, 'alpha')
        self.epsilon = check_rate(epsilon, 'epsilon', 0.0, 1.0)
        self.lambda_ = check_rate(lambda_, 'lambda_', 0.0, 1.0)
        self.gamma = check_rate(gamma, 'gamma', 0.0, 1.0)
        self.w = np.zeros((self.n_actions, self.n_features))
        self.e = np.zeros_like(self.w)
        self._scratch = np.empty_like(self.w)
        self.rng = as_rng(rng)
        self.learning = True
        self.delta = 0.0
        self._x = None
        self._action = None

    def _act(self, idx, val):
        return epsilon_greedy(q_values(self.w, idx, val), self.epsilon, self.rng)

    def start(self, x):
        """Begin an episode at features ``x``: reset the traces, return a_0."""
        idx, val = check_features(x, self.n_features)
        self.e.fill(0.0)
        self._x = (idx, val)
        self._action = self._act(idx, val)
        return self._action

    def step(self, reward, x_next, terminated=False, truncated=False):
        """Learn from (r_t, s_{t+1}, a_{t+1}); return a_{t+1}, or None when the episode ended.

        ``terminated``: Q(s_{t+1}, .) = 0; ``truncated``: bootstraps on Q(s_{t+1}, a_{t+1}).
        """
        if self._x is None:
            raise RuntimeError('Sarsa.step() called before start()')
        r = check_reward(reward)
        idx1, val1 = check_features(x_next, self.n_features, 'x_next')
        next_action = None if terminated else self._act(idx1, val1)
        if self.learning:
            idx, val = self._x
            a = self._action
            q = float(self.w[a, idx] @ val)
            q_next = 0.0 if terminated else float(self.w[next_action, idx1] @ val1)
            self.delta = delta = td_error(r, q, q_next, self.gamma)
            accumulate_q_trace(self.e, a, idx, val)
            apply_update(self.w, self.alpha, delta, self.e, self._scratch)
            decay_trace(self.e, self.gamma, self.lambda_)
        if terminated or truncated:
            self._x = None
            return None
        self._x = (idx1, val1)
        self._action = next_action
        return next_action

    def state_dict(self):
        """Return a copy of the weights: {'w': float64[n_actions, n_features]}."""
        return {'w': self.w.copy()}

    def load_state_dict(self, state):
        """Load weights (shape checked, ValueError naming the key); ends the episode."""
        self.w[:] = check_state_dict(state, {'w': self.w.shape})['w']
        self.e.fill(0.0)
        self._x = None
