"""The learner's per-step rule, without ROS: pulses -> reward -> TD update -> safe command.

One call of :meth:`LearningController.act` is one control step of sec. 5:

1. reward r_t = encoder pulses since the last step (wrap-around handled), clipped to
   [reward_min, reward_max] (sec. 5: [-128, 127]);
2. state s_{t+1}: the two joint angles as a continuous position index
   i = (angle - low) / (high - low) * (positions - 1), coded as u = (i + 0.5) / positions in
   the tile box [0, 1]^2 (the same coding as ``btac robot``). ``state='commanded'`` uses the
   last command, as the paper does ("the angular position command is used as the current
   angle"); ``'measured'`` uses the joint states;
3. ActorCritic.step(r_t, x(s_{t+1})): TD update of critic and actor (Fig. 3 steps (4)-(7))
   and the next action a_{t+1} (step (3));
4. a_{t+1} = i1 * positions + i2 -> target angles -> SafetyFilter (joint limits, optional
   maximum change per step) -> command.

A step without a valid reward (first step, after a sensor gap, a simulator reset or an
impossible encoder jump) starts a fresh transition: ActorCritic.start(x), no TD update.
"""
import numpy as np

from btac_ros.control.encoder import clip_reward, EncoderTracker
from btac_ros.control.safety import SafetyFilter
from btac_ros.core.actor_critic import ActorCritic
from btac_ros.core.softmax_policy import SoftmaxPolicy
from btac_ros.core.tile_coding import TileCoder
from btac_ros.core.tree_policy import BinaryTreePolicy

FEATURE_CACHE = 4096  # state points whose features are kept (all 64 of 'commanded')


def make_policy(algorithm, layout, positions, n_features):
    """Return the actor's policy over positions x positions joint targets."""
    shape = (positions, positions)
    if algorithm == 'flat':
        return SoftmaxPolicy(positions * positions, n_features)
    if layout == 'factored':
        return BinaryTreePolicy.factored(shape, n_features)
    return BinaryTreePolicy.grid(shape, n_features, order=layout)


class LearningController:
    """Learner state between steps: the actor-critic, the encoder baseline, the last command."""

    def __init__(self, cfg):
        self.cfg = cfg
        self.positions = cfg.positions
        self.low = np.array(cfg.joint_low)
        self.high = np.array(cfg.joint_high)
        self.target_angles = np.linspace(self.low, self.high, cfg.positions, axis=1)
        self.coder = TileCoder()
        self._low, self._high = tuple(cfg.joint_low), tuple(cfg.joint_high)
        self._features = {}
        policy = make_policy(cfg.algorithm, cfg.tree_layout, cfg.positions,
                             self.coder.n_features)
        self.rng = np.random.default_rng(cfg.seed)
        self.agent = ActorCritic(policy, self.coder.n_features, gamma=cfg.gamma,
                                 alpha_v=cfg.alpha_v, alpha_pi=cfg.alpha_pi,
                                 lambda_v=cfg.lambda_v, lambda_pi=cfg.lambda_pi, rng=self.rng)
        self.encoder = EncoderTracker(cfg.encoder_bits, cfg.max_pulses_per_step)
        self.safety = SafetyFilter(self.low, self.high, cfg.max_step_change)
        self.step_count = 0
        self.distance_pulses = 0
        self.fresh_starts = 0
        self.command = None
        self.in_transition = False

    # -- learning switch -----------------------------------------------------------------
    @property
    def learning(self):
        """Return True when steps update the parameters (False = paused: act only)."""
        return self.agent.learning

    @learning.setter
    def learning(self, value):
        self.agent.learning = bool(value)

    # -- one step ------------------------------------------------------------------------
    def state_point(self, angles):
        """Return the tile-box point u = (i + 0.5) / positions of joint ``angles`` (rad)."""
        top = self.positions - 1
        return tuple((min(max((float(a) - lo) / (hi - lo) * top, 0.0), top) + 0.5)
                     / self.positions for a, lo, hi in zip(angles, self._low, self._high))

    def features(self, angles):
        """Return the sparse tile features of joint ``angles`` (cached per state point)."""
        u = self.state_point(angles)
        x = self._features.get(u)
        if x is None:
            x = self.coder.active(np.array(u))
            if len(self._features) < FEATURE_CACHE:
                self._features[u] = x
        return x

    def action_angles(self, action):
        """Return the target angles (rad) of flat action ``action`` = i1 * positions + i2."""
        i1, i2 = divmod(int(action), self.positions)
        return np.array([self.target_angles[0, i1], self.target_angles[1, i2]])

    def act(self, count, measured):
        """Run one control step on encoder ``count`` and ``measured`` angles.

        Returns (command float64[2], reward or None, pulses or None); reward is None for a
        fresh transition (no TD update).
        """
        pulses = self.encoder.update(count)
        source = self.command if self.cfg.state == 'commanded' and self.command is not None \
            else measured
        x = self.features(source)
        reward = None
        if self.in_transition and pulses is not None:
            reward = clip_reward(pulses, self.cfg.reward_min, self.cfg.reward_max)
            action = self.agent.step(reward, x)
            self.step_count += 1
            self.distance_pulses += pulses
        else:
            action = self.agent.start(x)
            self.in_transition = True
            self.fresh_starts += 1
        # Departure from the paper: with max_step_change set, the executed target may differ
        # from the sampled action; the eligibility stays that of the sampled action.
        self.command = self.safety(self.action_angles(action), reference=measured)
        return self.command, reward, pulses

    def interrupt(self):
        """End the current transition (sensor gap, reset): the next step starts fresh."""
        self.in_transition = False
        self.encoder.reset()

    @property
    def distance_m(self):
        """Return the distance travelled since the start, from the encoder (m)."""
        return self.distance_pulses * self.cfg.metres_per_pulse

    # -- checkpoints ---------------------------------------------------------------------
    def param_shapes(self):
        """Return {name: shape} of the learned parameters."""
        return {k: v.shape for k, v in self.agent.state_dict().items()}

    def checkpoint(self):
        """Return the keyword arguments of ``save_checkpoint`` for the current state."""
        return {'params': self.agent.state_dict(), 'step': self.step_count,
                'rng_state': self.rng.bit_generator.state,
                'config_hash': self.cfg.learner_hash(),
                'extra': {'distance_pulses': np.int64(self.distance_pulses)}}

    def restore(self, ckpt):
        """Load a checkpoint dict from ``load_checkpoint``; the next step starts fresh."""
        self.agent.load_state_dict(ckpt['params'])
        try:
            self.rng.bit_generator.state = ckpt['rng_state']
        except (TypeError, ValueError, KeyError) as exc:
            raise ValueError(f'checkpoint rng_state does not fit this generator: {exc}') \
                from exc
        self.step_count = ckpt['step']
        self.distance_pulses = int(ckpt['extra'].get('distance_pulses', 0))
        self.interrupt()

    def parameters_finite(self):
        """Return True when every learned parameter is finite."""
        return all(np.all(np.isfinite(v)) for v in self.agent.state_dict().values())
