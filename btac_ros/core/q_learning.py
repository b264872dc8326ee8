"""Q-learning with linear Q(s, a) = sum_i x_i w_ai and epsilon-greedy (paper sec. 3.5).

Update for the transition (s_t, a_t, r_t, s_{t+1}), for all i:
    delta = r_t + gamma max_a Q(s_{t+1}, a) - Q(s_t, a_t)   (max term 0 if terminal)
    w_{a_t i} <- w_{a_t i} + alpha x_i(t) delta
Defaults are the paper's: alpha = 0.5, epsilon = 0.1, gamma = 1. Weights start
at 0 (the paper does not say). a_{t+1} is chosen after the update, from the new
weights.

Epsilon-greedy (``epsilon_greedy``): one ``rng.random()``; below epsilon, a
uniformly random action (``rng.integers(m)``, possibly the greedy one);
otherwise the greedy action, ties broken uniformly at random
(``rng.integers(number of ties)`` when there is more than one; the paper does
not say how ties are broken).
"""
import numpy as np

from btac_ros.core.critic import td_error
from btac_ros.core.validation import as_rng, check_features, check_n_actions, \
    check_positive_int, check_rate, check_reward, check_state_dict


def greedy_action(q, rng):
    """Return argmax_a q[a], ties broken uniformly at random from ``rng``."""
    best = np.flatnonzero(q == q.max())
    if best.size == 1:
        return int(best[0])
    return int(best[rng.integers(best.size)])


def epsilon_greedy(q, epsilon, rng):
    """Return a random action with probability epsilon, else a greedy one (sec. 3.5)."""
    if rng.random() < epsilon:
        return int(rng.integers(q.size))
    return greedy_action(q, rng)


def q_values(w, idx, val):
    """Return Q(s, a) = sum_i x_i w_ai for every a (sec. 3.5), x sparse."""
    return w[:, idx] @ val


def q_learning_update(w, action, idx, val, delta, alpha):
    """Sec. 3.5: w_{a_t i} <- w_{a_t i} + alpha x_i(t) delta for the active features i."""
    w[action, idx] += alpha * delta * val


class QLearning:
    """Epsilon-greedy Q-learning agent: ``start(x) -> a``, ``step(r, x_next, ...) -> a | None``.

    ``x`` dense or sparse as for ``ActorCritic``. ``state_dict`` holds 'w'.
    """

    def __init__(self, n_actions, n_features, *, alpha=0.5, epsilon=0.1, gamma=1.0, rng=None):
        self.n_actions = check_n_actions(n_actions)
        self.n_features = check_positive_int(n_features, 'n_features')
        self.alpha = check_rate(alpha, 'alpha')
        self.epsilon = check_rate(epsilon, 'epsilon', 0.0, 1.0)
        self.gamma = check_rate(gamma, 'gamma', 0.0, 1.0)
        self.w = np.zeros((self.n_actions, self.n_features))
        self.rng = as_rng(rng)
        self.learning = True
        self.delta = 0.0
        self._x = None
        self._action = None

    def _act(self, idx, val):
        self._x = (idx, val)
        self._action = epsilon_greedy(q_values(self.w, idx, val), self.epsilon, self.rng)
        return self._action

    def start(self, x):
        """Begin an episode at features ``x``; return a_0."""
        return self._act(*check_features(x, self.n_features))

    def step(self, reward, x_next, terminated=False, truncated=False):
        """Learn from (r_t, s_{t+1}) and return a_{t+1}, or None when the episode ended.

        ``terminated``: the max term is 0; ``truncated``: bootstraps, then ends.
        """
        if self._x is None:
            raise RuntimeError('QLearning.step() called before start()')
        r = check_reward(reward)
        idx1, val1 = check_features(x_next, self.n_features, 'x_next')
        if self.learning:
            idx, val = self._x
            q = float(self.w[self._action, idx] @ val)
            q_next = 0.0 if terminated else float(q_values(self.w, idx1, val1).max())
            self.delta = delta = td_error(r, q, q_next, self.gamma)
            q_learning_update(self.w, self._action, idx, val, delta, self.alpha)
        if terminated or truncated:
            self._x = None
            return None
        return self._act(idx1, val1)

    def state_dict(self):
        """Return a copy of the weights: {'w': float64[n_actions, n_features]}."""
        return {'w': self.w.copy()}

    def load_state_dict(self, state):
        """Load weights (shape checked, ValueError naming the key); ends the episode."""
        self.w[:] = check_state_dict(state, {'w': self.w.shape})['w']
        self._x = None
