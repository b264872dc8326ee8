"""Actor-critic with eligibility traces in actor and critic (paper Fig. 3, sec. 3.3).

The actor is any policy with the ``BinaryTreePolicy`` / ``SoftmaxPolicy``
interface (``theta``, ``sample_sparse`` returning the eligibility as path rows
and coefficients), so the same learner is BTAC (binary tree) and the flat
Boltzmann actor-critic (softmax).

One step, for the transition s_t --a_t--> (r_t, s_{t+1}) (sec. 3.3):

(3) a_t ~ pi(.|s_t), e_pi(t) = coef_j * x(t) on the returned rows (eq. 9);
(4) delta = r_t + gamma V(s_{t+1}) - V(s_t), V(terminal) = 0;
(5) e_v <- x(t) + e_v;  w <- w + alpha_v delta e_v;
(6) e_pi <- e_pi(t) + e_pi;  theta <- theta + alpha_pi delta e_pi;
(7) e_v <- gamma lambda_v e_v;  e_pi <- gamma lambda_pi e_pi.

Traces are reset to 0 at ``start``. A truncated episode bootstraps on
V(s_{t+1}) and then ends (an addition: the paper's episodes end only at the
goal). Weights w and theta start at 0 (the paper does not say). Accumulation
touches only the rows on the path and the active features; for a dense policy
(``theta`` an array) the parameter step and the trace decay are dense array
operations; a policy with a ``store`` (``SparseNodeStore``, the N-d trees) keeps
theta and e_pi there and steps (6)-(7) touch only its live entries.

``start`` / ``step`` check their input (``validation``); ``start_trusted`` /
``step_trusted`` skip the checks for callers that already produce valid
features (a coder's ``active``) and give identical results.
"""
import numpy as np

from btac_ros.core.critic import apply_update, decay_trace, LinearCritic, td_error
from btac_ros.core.validation import as_rng, check_features, check_positive_int, check_rate, \
    check_reward, check_state_dict


def accumulate_actor_trace(e_pi, rows, coef, idx, val):
    """Accumulate the actor trace, sec. 3.3 step (6) with eq. (9), in place.

    e_pi_ji <- (y_j - f_j) x_i + e_pi_ji for the path nodes j = rows (coef_j =
    y_j - f_j) and active features i = idx; for the softmax actor rows are all
    actions and coef_j = 1[j = k] - Pr(a_j|s) (sec. 3.5).
    """
    n = e_pi.shape[1]
    flat = (rows[:, None] * n + idx[None, :]).ravel()
    e_pi.reshape(-1)[flat] += (coef[:, None] * val[None, :]).ravel()


class ActorCritic:
    """Actor-critic learner: ``start(x) -> a``, then ``step(r, x_next, ...) -> a | None``.

    ``x`` is a dense float64[n_features] vector or a sparse ``(idx, val)`` pair
    as ``TileCoder.active`` returns (cheapest). Defaults are the paper's
    puddle-world values: gamma = 1, alpha_v = 0.1, alpha_pi = 0.01,
    lambda_v = lambda_pi = 0.9. ``rng`` (Generator or seed) drives the policy's
    sampling. With ``learning = False`` the learner only acts. ``e_pi`` is the
    dense actor trace, or None when the policy keeps it in ``policy.store``.
    """

    def __init__(self, policy, n_features, *, gamma=1.0, alpha_v=0.1, alpha_pi=0.01,
                 lambda_v=0.9, lambda_pi=0.9, rng=None):
        self.n_features = check_positive_int(n_features, 'n_features')
        if policy.n_features != self.n_features:
            raise ValueError(f'policy.n_features ({policy.n_features}) != n_features '
                             f'({self.n_features})')
        self.policy = policy
        self.n_actions = policy.n_actions
        self.critic = LinearCritic(self.n_features, gamma=gamma, alpha_v=alpha_v,
                                   lambda_v=lambda_v)
        self.gamma = self.critic.gamma
        self.alpha_pi = check_rate(alpha_pi, 'alpha_pi')
        self.lambda_pi = check_rate(lambda_pi, 'lambda_pi', 0.0, 1.0)
        self.store = getattr(policy, 'store', None)
        if self.store is None:
            self.e_pi = np.zeros_like(policy.theta)
            self._scratch = np.empty_like(policy.theta)
        else:
            self.e_pi = None
        self.rng = as_rng(rng)
        self.learning = True
        self.delta = 0.0
        self._x = None
        self._elig = None

    def _act(self, idx, val):
        action, rows, coef = self.policy.sample_sparse(idx, val, self.rng)
        self._x = (idx, val)
        self._elig = (rows, coef)
        return action

    def _reset_traces(self):
        self.critic.reset_trace()
        if self.store is None:
            self.e_pi.fill(0.0)
        else:
            self.store.reset_trace()

    def start(self, x):
        """Begin an episode at features ``x``: reset both traces, return a_0."""
        return self.start_trusted(*check_features(x, self.n_features))

    def start_trusted(self, idx, val):
        """``start`` for a valid sparse x (int64 idx strictly increasing in range, finite val).

        No check and no copy: the arrays must stay unchanged until the next step (a coder's
        ``active`` gives fresh idx and a shared read-only val).
        """
        self._reset_traces()
        return self._act(idx, val)

    @property
    def eligibility(self):
        """Return (rows, coef) of the action just chosen: e_pi(t) = coef_j x(t) (eq. 9)."""
        return self._elig

    def take(self, action):
        """Replace the action just chosen by ``action`` (a person's): learn along its path.

        Departure from the paper (its actions are always sampled from pi): the next
        ``step``'s actor update, step (6), uses e_pi(t) = coef_j x(t) of ``action``'s path
        (eq. 9: coef_j = y_j - f_j on the nodes the action's leaf passes; sec. 3.5 for the
        softmax actor), so theta <- theta + alpha_pi delta e_pi makes ``action`` more likely
        where delta > 0. The critic learns as always. The sampled action's draw still
        happened, so the random stream does not depend on who acted.
        """
        if self._x is None:
            raise RuntimeError('ActorCritic.take() called before start()')
        self._elig = self.policy.eligibility_sparse(*self._x, int(action))

    def step(self, reward, x_next, terminated=False, truncated=False):
        """Learn from (r_t, s_{t+1}) and return a_{t+1}, or None when the episode ended.

        ``terminated``: s_{t+1} is terminal, V(s_{t+1}) = 0. ``truncated``: the
        episode is cut off; the update bootstraps on V(s_{t+1}).
        """
        if self._x is None:
            raise RuntimeError('ActorCritic.step() called before start()')
        r = check_reward(reward)
        idx1, val1 = check_features(x_next, self.n_features, 'x_next')
        return self.step_trusted(r, idx1, val1, terminated, truncated)

    def step_trusted(self, reward, idx1, val1, terminated=False, truncated=False):
        """``step`` for a finite float reward and valid sparse x_next (see ``start_trusted``)."""
        if self.learning:
            idx, val = self._x
            critic = self.critic
            v = critic.value_sparse(idx, val)
            v_next = 0.0 if terminated else critic.value_sparse(idx1, val1)
            self.delta = delta = td_error(reward, v, v_next, self.gamma)
            critic.update(delta, idx, val)
            rows, coef = self._elig
            if self.store is None:
                accumulate_actor_trace(self.e_pi, rows, coef, idx, val)
                apply_update(self.policy.theta, self.alpha_pi, delta, self.e_pi, self._scratch)
                decay_trace(self.e_pi, self.gamma, self.lambda_pi)
            else:
                self.store.accumulate(rows, coef, idx, val)
                self.store.update(self.alpha_pi, delta, self.gamma, self.lambda_pi)
        if terminated or truncated:
            self._x = None
            self._elig = None
            return None
        return self._act(idx1, val1)

    def state_dict(self):
        """Return copies of the learned parameters.

        Dense policy: {'w': critic weights, 'theta': policy theta}. Sparse store: {'w',
        'theta_nodes', 'theta_features', 'theta'}, 1-D of the stored entries (their number
        grows with the steps taken).
        """
        if self.store is None:
            return {'w': self.critic.w.copy(), 'theta': self.policy.theta.copy()}
        nodes, features, theta = self.store.entries()
        return {'w': self.critic.w.copy(), 'theta_nodes': nodes, 'theta_features': features,
                'theta': theta}

    def state_shapes(self):
        """Return {key: shape} of ``state_dict``; None stands for a length that grows."""
        if self.store is None:
            return {'w': self.critic.w.shape, 'theta': self.policy.theta.shape}
        return {'w': self.critic.w.shape, 'theta_nodes': (None,), 'theta_features': (None,),
                'theta': (None,)}

    def load_state_dict(self, state):
        """Load parameters (shapes checked, ValueError naming the key); ends the episode."""
        if self.store is None:
            state = check_state_dict(state, {'w': self.critic.w.shape,
                                             'theta': self.policy.theta.shape})
            self.critic.w[:] = state['w']
            self.policy.theta[:] = state['theta']
        else:
            if not isinstance(state, dict):
                raise ValueError(f'state_dict must be a dict, got {type(state).__name__}')
            n = np.shape(state.get('theta', ()))
            checked = check_state_dict(state, {'w': self.critic.w.shape, 'theta_nodes': n,
                                               'theta_features': n, 'theta': n})
            # The ids go in as given (integers): a float copy would round ids above 2^53.
            self.store.load(state['theta_nodes'], state['theta_features'], checked['theta'])
            self.critic.w[:] = checked['w']
        self._reset_traces()
        self._x = None
        self._elig = None
