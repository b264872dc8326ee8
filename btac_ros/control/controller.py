"""The learner's per-step rule, without ROS: pulses -> reward -> TD update -> safe command.

One call of :meth:`LearningController.act` is one control step of sec. 5:

1. reward r_t = progress since the last step, clipped to [reward_min, reward_max] (sec. 5:
   [-128, 127]): the encoder's pulses (wrap-around handled), or a pose's displacement in
   ``progress_unit`` (:mod:`btac_ros.control.progress`);
2. state s_{t+1}: the N joint angles as continuous position indices
   i_j = (angle_j - low_j) / (high_j - low_j) * (P_j - 1), coded as u_j = (i_j + 0.5) / P_j in
   the unit box (the same coding as ``btac robot``, :func:`btac_ros.core.agents.state_point`)
   by the configured state coder. ``state='commanded'`` uses the last command, as the paper
   does ("the angular position command is used as the current angle"); ``'measured'`` uses
   the joint states;
3. ActorCritic.step(r_t, x(s_{t+1})): TD update of critic and actor (Fig. 3 steps (4)-(7))
   and the next action a_{t+1} (step (3));
4. a_{t+1}, a flat row-major index over the P_1 x ... x P_N joint targets (for two joints
   a = i1 * P_2 + i2) -> target angles -> SafetyFilter (joint limits, optional maximum
   change per step) -> command.

A step without a valid reward (first step, after a sensor gap, a simulator reset, an
impossible encoder jump or a bad pose) starts a fresh transition: ActorCritic.start(x),
no TD update.
"""
import json

import numpy as np

from btac_ros.control import pretrained
from btac_ros.control.policy_watch import PolicyWatch
from btac_ros.control.progress import make_progress, reward_of
from btac_ros.control.safety import SafetyFilter
from btac_ros.core.agents import make_agent, make_coder, state_point

FEATURE_CACHE = 4096  # state points whose features are kept (all 64 of 'commanded' at N = 2)


class LearningController:
    """Learner state between steps: the actor-critic, the encoder baseline, the last command."""

    def __init__(self, cfg):
        self.cfg = cfg
        self.positions = cfg.positions
        self.low = np.array(cfg.joint_low)
        self.high = np.array(cfg.joint_high)
        self.target_angles = [np.linspace(lo, hi, p)
                              for lo, hi, p in zip(cfg.joint_low, cfg.joint_high, cfg.positions)]
        self.coder = make_coder(cfg.coding, cfg.positions)
        self._limits = tuple(zip(cfg.joint_low, cfg.joint_high, cfg.positions))
        self._features = {}
        self.rng = np.random.default_rng(cfg.seed)
        self.agent = make_agent(cfg.algorithm, cfg.tree_layout, cfg.positions,
                                self.coder.n_features, rates=cfg, rng=self.rng)
        self.progress = make_progress(cfg)
        self.safety = SafetyFilter(self.low, self.high, cfg.max_step_change)
        self.step_count = 0
        self.distance_units = 0  # progress since the start: pulses, or pose units
        self.fresh_starts = 0
        self.command = None
        self.action = None  # the flat index of the last executed action
        self.x = self.measured = None
        self.in_transition = False
        self.pretrained = None  # the btac pretrain record of a loaded pretrained checkpoint
        self.transfer = None  # its TransferCheck, while it runs
        self.actor_resets = 0
        self.temperature = 1.0  # the policy's temperature (pretrained.Temperature)
        self.schedule = None  # a loaded pretrained policy's Temperature, until it reaches 1
        self.explored = 0  # learning steps since the pretrained load
        self.watch = PolicyWatch(seed=cfg.seed)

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
        """Return the unit-box point u_j = (i_j + 0.5) / P_j of joint ``angles`` (rad).

        i_j is the continuous position index of angle_j, clipped to [0, P_j - 1].
        """
        index = [min(max((float(a) - lo) / (hi - lo) * (p - 1), 0.0), p - 1)
                 for a, (lo, hi, p) in zip(angles, self._limits)]
        return tuple(state_point(index, self.positions).tolist())

    def features(self, angles):
        """Return the sparse features (idx, val) of joint ``angles`` (cached per state point).

        The coder validates each new point, so the agent takes them on its trusted path.
        """
        u = self.state_point(angles)
        x = self._features.get(u)
        if x is None:
            x = self.coder.active(np.array(u))
            if len(self._features) < FEATURE_CACHE:
                self._features[u] = x
        return x

    def step_report(self):
        """Return the last step's TD error, V(s_{t+1}), target indices and per-joint policy.

        ``policy[j]``: how sure the policy was of joint j's target, pi(a) normalised over
        joint j's targets with the other joints' kept (all of pi from a dense policy; on a
        sparse store's independent per-joint trees, that tree's path probability).
        """
        agent, (idx, val) = self.agent, self.x
        chosen = self.action_indices(self.action)
        policy = agent.policy
        n = len(self.positions)
        if getattr(policy, 'store', None) is None:
            probs = policy.probs_sparse(idx, val).reshape(self.positions)
            p = [float(probs[tuple(chosen)] / probs[tuple(chosen[:j]) + (slice(None),)
                                                   + tuple(chosen[j + 1:])].sum())
                 for j in range(n)]
        elif self.cfg.tree_layout == 'factored':
            rows, coef = agent.eligibility  # node ids k * N + d: joint d's tree
            taken = 1.0 - np.abs(coef)
            p = [float(np.prod(taken[rows % n == j])) for j in range(n)]
        else:
            p = [float('nan')] * n  # a single sparse tree over all joints: not split by joint
        return {'td_error': agent.delta, 'value': agent.critic.value_sparse(idx, val),
                'action': chosen, 'policy': p, 'measured': [float(a) for a in self.measured],
                'commanded': self.command.tolist()}

    def action_indices(self, action):
        """Return the target index of each joint of flat row-major ``action``."""
        return [int(i) for i in np.unravel_index(int(action), self.positions)]

    def action_angles(self, action):
        """Return the target angles (rad) of flat row-major ``action`` over the joint grid."""
        index = np.unravel_index(int(action), self.positions)
        return np.array([t[i] for t, i in zip(self.target_angles, index)])

    def act(self, reading, measured, person=None):
        """Run one control step on a progress ``reading`` and ``measured`` angles.

        ``person``: target indices (one per joint) a person chose (control.joy): executed
        instead of the sampled action, and the actor learns along their path
        (:meth:`~btac_ros.core.actor_critic.ActorCritic.take`).

        ``reading``: the encoder count, or a :class:`~btac_ros.control.progress.Pose`.
        Returns (command float64[N], reward or None, units or None); reward is None for a
        fresh transition (no TD update).
        """
        units = self.progress.update(reading)
        source = self.command if self.cfg.state == 'commanded' and self.command is not None \
            else measured
        idx, val = self.features(source)
        self.x = (idx, val)  # the new state's features (the step report's V(s))
        self.measured = measured
        reward = None
        if self.in_transition and units is not None:
            reward = reward_of(self.progress, units, self.cfg.reward_min, self.cfg.reward_max)
            action = self.agent.step_trusted(float(reward), idx, val)
            self.step_count += 1
            self.distance_units += units
            if self.schedule is not None and self.agent.learning:
                self._explore(self.explored + 1)
            self.watch.add(self.agent.policy, (idx, val), units, self.temperature,
                           self.step_count)
            if self.transfer is not None and self.transfer.add(units) in pretrained.FAILED \
                    and self.cfg.on_bad_transfer == 'reset':
                pretrained.reset_actor(self.agent)
                self.schedule = None  # the actor starts from zero: no policy to temper
                self._set_temperature(1.0)
                self.actor_resets += 1
                self.in_transition = False  # the reset ended the agent's transition
        else:
            action = self.agent.start_trusted(idx, val)
            self.in_transition = True
            self.fresh_starts += 1
        if person is not None:
            action = int(np.ravel_multi_index(tuple(person), self.positions))
            if self.in_transition:  # not after an actor reset, which ended the transition
                self.agent.take(action)
        self.action = int(action)
        # Departure from the paper: with max_step_change set, the executed target may differ
        # from the sampled action; the eligibility stays that of the sampled action.
        self.command = self.safety(self.action_angles(action), reference=measured)
        return self.command, reward, units

    def apply_live(self, cfg):
        """Take the live settings of ``cfg`` (rates, step limit) from the next step on."""
        agent = self.agent
        agent.alpha_pi = cfg.alpha_pi / self.temperature
        agent.lambda_pi = cfg.lambda_pi
        agent.critic.alpha_v = cfg.alpha_v
        agent.critic.lambda_v = cfg.lambda_v
        agent.gamma = agent.critic.gamma = cfg.gamma
        self.safety.max_step = cfg.max_step_change
        self.cfg = cfg

    def interrupt(self):
        """End the current transition (sensor gap, reset): the next step starts fresh.

        The fresh start's state comes from the joint states: after a gap or a reset the
        last command need not be where the joints are.
        """
        self.in_transition = False
        self.progress.reset()
        self.command = None

    @property
    def distance_m(self):
        """Return the distance travelled since the start, from the progress measure (m)."""
        return self.distance_units * self.progress.metres_per_unit

    # -- temperature (a pretrained policy on a new robot) ------------------------------
    def _set_temperature(self, temperature):
        """Sample the policy at ``temperature`` T from the next step on (not in the paper).

        f_j = sigmoid(theta_j . x / T) (eq. 8 at temperature T): the actor holds theta / T and
        steps with alpha_pi / T, so sec. 3.3 step (6) changes theta, the policy as learned, by
        alpha_pi delta e_pi with e_pi = (y_j - f_j) x of the tempered policy. Departure: the
        gradient of ln pi_T is e_pi / T; the step without the 1 / T learned more on the
        validation variants (docs/pretraining.md).
        """
        pretrained.actor_weights(self.agent)[...] *= self.temperature / temperature
        self.temperature = temperature
        self.agent.alpha_pi = self.cfg.alpha_pi / temperature

    def _explore(self, t):
        """Set the temperature of learning step ``t`` after the load; drop a finished schedule."""
        self.explored = t
        self._set_temperature(self.schedule.at(t))
        if self.schedule.steps and t >= self.schedule.steps:
            self.schedule = None  # T = 1 from here on: the policy as learned

    # -- checkpoints ---------------------------------------------------------------------
    def param_shapes(self):
        """Return {name: shape} of the learned parameters (None: a length that grows)."""
        return self.agent.state_shapes()

    def checkpoint(self):
        """Return the keyword arguments of ``save_checkpoint`` for the current state."""
        extra = {'distance_units': np.float64(self.distance_units),
                 pretrained.LAYOUT: json.dumps(self.cfg.layout())}
        if self.schedule is not None:
            extra[pretrained.EXPLORED] = np.int64(self.explored)
        # theta as learned (the actor holds theta / T): a restart resumes the schedule.
        return {'params': pretrained.learned_weights(self.agent.state_dict(), self.temperature),
                'step': self.step_count, 'rng_state': self.rng.bit_generator.state,
                'config_hash': self.cfg.learner_hash(), 'extra': extra}

    def restore(self, ckpt):
        """Load a checkpoint dict from ``load_checkpoint``; the next step starts fresh.

        A pretrained checkpoint (:mod:`btac_ros.control.pretrained`) starts the temperature
        schedule (``pretrained_exploration``, ``pretrained_exploration_steps``) and the transfer
        check; its generator state is not restored (this learner's ``seed`` drives the
        sampling). The learner's own checkpoint taken during the schedule resumes it.
        """
        self.agent.load_state_dict(ckpt['params'])
        self.temperature = 1.0
        self.schedule = None
        self.pretrained = pretrained.pretrained_info(ckpt['extra'])
        explored = 0 if self.pretrained is not None else ckpt['extra'].get(pretrained.EXPLORED)
        if explored is not None:
            self.schedule = pretrained.Temperature(self.cfg.pretrained_exploration,
                                                   self.cfg.pretrained_exploration_steps)
            self._explore(int(explored))
        if self.pretrained is not None:
            if self.cfg.transfer_check_steps:
                steps = self.cfg.transfer_check_steps
                self.transfer = pretrained.TransferCheck(steps, pretrained.chance_units(
                    self.pretrained, steps, self.progress.metres_per_unit))
        else:
            try:
                self.rng.bit_generator.state = ckpt['rng_state']
            except (TypeError, ValueError, KeyError) as exc:
                raise ValueError(f'checkpoint rng_state does not fit this generator: {exc}') \
                    from exc
        self.step_count = ckpt['step']
        extra = ckpt['extra']
        units = extra.get('distance_units', extra.get('distance_pulses', 0))
        self.distance_units = int(units) if self.progress.integer else float(units)
        self.interrupt()

    def parameters_finite(self):
        """Return True when every learned parameter is finite."""
        return all(np.all(np.isfinite(v)) for v in self.agent.state_dict().values())
