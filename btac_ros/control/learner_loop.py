"""The learner node's decisions, ROS-free: when to step, on which observation, what to send.

:class:`LearnerLoop` takes decoded sensor data (names, positions, stamps, counts) and clock
events from :mod:`btac_ros.ros.learner_node`, and answers through two callables it is given:
``send(command, label)`` publishes a command, ``learned(reward, distance_m)`` the per-step
values (called last in a step, after ``done`` is set). It holds the
:class:`~btac_ros.control.controller.LearningController` and decides

* lockstep: one step per new stamped observation (:mod:`btac_ros.control.lockstep`); the
  last command is re-sent after ``resend_timeout`` s without an answer;
* realtime: one step per control period k of ROS time (:mod:`btac_ros.control.clocking`),
  on the newest sample at or before the period's start; a period with no usable data is
  retried by the next sensor message or watch; while STALE the last command is held
  (re-published once per period); data older than a period starts a fresh transition;
* the watchdog's edges: STALE stops learning (realtime) or waits (lockstep);
* live parameter changes, taken at the next step; checkpoints, step log and summary;
* a person's hand (``joy``, :mod:`btac_ros.control.joy`): e-stop (nothing is sent, the
  driver is told to relax), pause, carry back (the last command held, no progress counted),
  intervention (the person's targets are the action, and the actor learns along them).

Nothing is sent before ``ready`` (the node sets it once the command topic has the
subscriptions it waits for), so the first commands are not lost.
"""
import array
import dataclasses
import json
import os
import pathlib
import time

from btac_ros.control import inputs, joy, pretrained, progress
from btac_ros.control.contract import COMMANDS, JOINT_STATES, WHEEL_ENCODER
from btac_ros.control.checkpoint import load_checkpoint, remove_stale_temporaries, \
    save_checkpoint
from btac_ros.control.clocking import NS, PeriodClock, SampleHold, SimClock
from btac_ros.control.controller import LearningController
from btac_ros.control.learner_config import LIVE_PARAMS
from btac_ros.control.lockstep import make_tag, ObservationPairer, PeerCheck, \
    split_wheel_count
from btac_ros.control.run_stats import percentiles_ms, RunStats
from btac_ros.control.status import Counters, Status, Throttle
from btac_ros.control.step_log import StepLog
from btac_ros.control.watchdog import OK, STALE, Watchdog
from btac_ros.core.settings import ConfigError

THROTTLE = 5.0  # s between repeated log lines of one kind
JS, ENC = JOINT_STATES.name, WHEEL_ENCODER.name  # the two sensor streams
PERIOD_PREFIX = 'period:'  # realtime commands' layout label: period index k
COUNTERS = (inputs.EMPTY, inputs.WRONG_LENGTH, inputs.DUPLICATE_JOINT, inputs.MISSING_JOINT,
            inputs.UNKNOWN_JOINTS, inputs.NON_FINITE, inputs.OUT_OF_LIMITS, 'encoder_jump',
            'time_backwards', 'duplicate_joint_states', 'resent_commands', 'stale_events',
            'checkpoint_errors', 'old_observations', 'held_periods', 'parameter_changes',
            'estops', 'carry_backs', 'human_steps')


class LearnerLoop:
    """One learner's state between messages; every method is called from one thread.

    ``log`` has ``info(text)``, ``warning(text)`` and ``error(text)``; ``send(command,
    label)`` publishes a command (a float64 ``array.array``); ``learned(reward, distance)``
    is called after each learning step; ``changed()`` after a watchdog edge; ``wall_ns()``
    is the wall clock.
    """

    def __init__(self, cfg, *, send, learned, log, changed=lambda: None, wall_ns=time.time_ns,
                 relax=lambda: None):
        self.cfg = cfg
        self.relax = relax  # tells the driver to let the servos go limp (an e-stop)
        self.wall_ns = wall_ns  # the wall clock (ns) of a retried realtime period
        self.send, self.learned, self.log, self.changed = send, learned, log, changed
        self.realtime = cfg.mode == 'realtime'
        self.ctl = LearningController(cfg)
        self.pose_source = cfg.progress_source != progress.WHEEL
        self.progress_name = cfg.progress_topic_name or ENC  # the reward's stream
        self.counters = Counters(COUNTERS + (progress.PROBLEMS if self.pose_source else ()))
        self.throttle = Throttle(THROTTLE)
        self.watchdog = Watchdog(cfg.stale_timeout, (JS, self.progress_name))
        self.pairer = ObservationPairer()
        self.peer_check = PeerCheck(round(cfg.control_period * NS))
        self.failure = None  # why the loop stopped on its own (a wrong peer), or None
        self.period = PeriodClock(cfg.control_period)
        self.hold = SampleHold()
        self.sim_clock = SimClock()  # sim time from /clock and sensor stamps
        self.stats = RunStats(len(cfg.joints))
        self.ready = False  # set by the node once the command topic has matched
        # Lockstep: the joint states carry the encoder count, the Int32 stream is not needed.
        self.counts_in_joint_states = False
        self.done = False
        self.last_checkpoint_step = None
        self.pending_cfg = None  # live parameter changes, taken at the next step
        self.retry = False  # a due period found no usable data: sensors may trigger it
        self.waiting_since = None  # lockstep: wall time a joint state began to wait for its pose
        self.last_obs_stamp = None
        self.command = None  # the last command sent (array.array) and its label
        self.label = ''
        self.command_sent_at = None
        self.step_log = None
        self.joy = joy.JoyInput(cfg.joy)
        # Held-to-run starts stopped: the robot moves only while the deadman is held.
        self.estopped = cfg.joy_deadman
        self.carrying = False
        self.person = None  # while intervening: the person's target index per joint
        self.person_joint = 0
        self.resume_note = self._load_checkpoint()
        if cfg.steps_csv:
            self.step_log = StepLog(cfg.steps_csv, self.ctl.step_count)

    # -- checkpoints ---------------------------------------------------------------------
    def _load_checkpoint(self):
        """Resume from ``checkpoint_path`` if it exists; return the log line or None."""
        path = self.cfg.checkpoint_path
        if path and remove_stale_temporaries(path):
            self.log.warning(f'removed the temporary file of an interrupted write of {path}')
        if not path or not os.path.exists(path):
            return None
        ckpt = load_checkpoint(path, config_hash=self.cfg.learner_hash(),
                               shapes=self.ctl.param_shapes(), layout=self.cfg.layout())
        self.ctl.restore(ckpt)
        self.last_checkpoint_step = self.ctl.step_count
        differ = {k: v for k, v in ckpt.get('live', {}).items()
                  if k in LIVE_PARAMS and v != getattr(self.cfg, k)}
        note = f' (it was saved with {differ}; the parameters given now apply)' if differ else ''
        info = self.ctl.pretrained
        if info is not None:
            steps = self.cfg.pretrained_exploration_steps
            return (f'pretrained policy from {path} ({info.get("summary", "btac pretrain")}), '
                    f'temperature {self.ctl.temperature:g}'
                    + (f', back to 1 over {steps} learning steps' if steps else ' for good'))
        return f'resumed from {path} at step {self.ctl.step_count}{note}'

    def save(self):
        """Write the checkpoint now (if a path is set); return (ok, message)."""
        if not self.cfg.checkpoint_path:
            return False, 'checkpoint_path is not set'
        if self.step_log is not None:
            self.step_log.flush()  # the step log on disk covers every checkpointed step
        live = {k: getattr(self.cfg, k) for k in LIVE_PARAMS}
        try:
            save_checkpoint(self.cfg.checkpoint_path, **self.ctl.checkpoint(), live=live)
        except OSError as exc:
            self.counters.add('checkpoint_errors')
            if self.throttle.due('checkpoint'):
                self.log.error(f'checkpoint not written: {exc}')
            return False, str(exc)
        self.last_checkpoint_step = self.ctl.step_count
        return True, f'step {self.ctl.step_count} -> {self.cfg.checkpoint_path}'

    # -- parameters ----------------------------------------------------------------------
    def propose(self, changes):
        """Validate live parameter ``changes`` ({name: value}); return (ok, reason).

        Accepted changes take effect at the next step. Integers for float fields are taken.
        """
        base = self.pending_cfg or self.cfg
        changes = {k: float(v) if isinstance(getattr(base, k), float)
                   and isinstance(v, int) and not isinstance(v, bool) else v
                   for k, v in changes.items() if k in LIVE_PARAMS}
        if not changes:
            return True, ''
        try:
            self.pending_cfg = dataclasses.replace(base, **changes)
        except (ConfigError, TypeError) as exc:
            return False, str(exc)
        return True, ''

    def _apply_pending(self):
        new, self.pending_cfg = self.pending_cfg, None
        changed = {k: getattr(new, k) for k in LIVE_PARAMS
                   if getattr(new, k) != getattr(self.cfg, k)}
        self.cfg = new
        self.ctl.apply_live(new)
        self.watchdog.timeout = new.stale_timeout
        self.counters.add('parameter_changes')
        self.log.info(f'live parameters from step {self.ctl.step_count + 1}: {changed}')

    # -- sensors -------------------------------------------------------------------------
    def bad(self, problem, what):
        """Count a skipped message of ``what`` and log it (throttled)."""
        self.counters.add(problem)
        if self.throttle.due('bad input'):
            totals = {k: v for k, v in self.counters.items() if v}
            self.log.warning(f'{what}: {problem}, message skipped (at most one line per '
                             f'{THROTTLE:g} s; counts so far: {totals})')

    def joint_state(self, t0, stamp, names, positions):
        """Take a joint state received at wall time ``t0`` (s), stamped ``stamp`` (ns)."""
        cfg = self.cfg
        count = None
        if not self.realtime:
            # The lockstep simulator's encoder count of this observation (control.lockstep).
            try:
                names, positions, count = split_wheel_count(names, positions)
            except ValueError:
                self.bad(inputs.NON_FINITE, JS)
                return
        angles, problem = inputs.joint_angles(names, positions, cfg.joints, cfg.joint_low,
                                              cfg.joint_high, cfg.angle_tolerance)
        if problem == inputs.UNKNOWN_JOINTS:
            self.counters.add(problem)
        elif problem is not None:
            self.bad(problem, JS)
            return
        self.watchdog.feed(JS, t0)
        if count is not None and not self.pose_source:
            # The joint state carries the encoder count: both streams are fresh.
            self.watchdog.feed(ENC, t0)
            self.counts_in_joint_states = True
        if self.realtime:
            kind = self.hold.joint_state(stamp, angles)
            if kind == SampleHold.DUPLICATE:
                self.counters.add('duplicate_joint_states')
            elif kind == SampleHold.BACKWARDS:
                self._time_backwards()
            return
        counted = count is not None
        if self.pose_source:
            count = None  # the reading is the pose of the same stamp
        if self.pairer.on_joint_state(stamp, angles, count) == ObservationPairer.DUPLICATE:
            self.counters.add('duplicate_joint_states')
            return
        failure = self.peer_check.observation(stamp, counted)
        if failure is not None:
            self.stop(failure)
            return
        self.waiting_since = t0
        self.lockstep_step(t0)

    # -- a person's hand (control.joy) --------------------------------------------------
    def joy_message(self, t0, axes, buttons):
        """Take a Joy message received at wall time ``t0`` (s); act on its events."""
        deadman = self.cfg.joy_deadman
        for event in self.joy.update(t0, axes, buttons):
            if event == joy.ESTOP and not deadman:
                self._estop('e-stop button')
            elif event == joy.RESUME and self.estopped and not deadman:
                self._resume(t0, 'resume button')
            elif event == joy.PAUSE:
                self.ctl.learning = not self.ctl.learning
                self.log.info('learning (joy)' if self.ctl.learning
                              else 'paused: acting only (joy)')
                self.changed()
            elif event == joy.CARRY_BACK:
                self._carry(not self.carrying)
            elif event == joy.INTERVENE_ON:
                ctl = self.ctl
                self.person = ctl.action_indices(ctl.action) if ctl.action is not None \
                    else [p // 2 for p in self.cfg.positions]
                self.log.info(f'intervening: the d-pad drives {self._person_text()}')
            elif event == joy.INTERVENE_OFF:
                self.person = None
                self.log.info(f'intervention over: {self.counters["human_steps"]} human '
                              'steps so far')
            elif event in (joy.JOINT_PREVIOUS, joy.JOINT_NEXT):
                step = 1 if event == joy.JOINT_NEXT else -1
                self.person_joint = (self.person_joint + step) % len(self.cfg.joints)
                if self.person is not None:
                    self.log.info(f'intervening: the d-pad drives {self._person_text()}')
            elif event in (joy.TARGET_UP, joy.TARGET_DOWN) and self.person is not None:
                j = self.person_joint
                step = 1 if event == joy.TARGET_UP else -1
                self.person[j] = min(max(self.person[j] + step, 0), self.cfg.positions[j] - 1)
        if deadman and self.joy.deadman_held == self.estopped:
            if self.estopped:
                self._resume(t0, 'deadman held')
            else:
                self._estop('deadman released')

    def _person_text(self):
        j = self.person_joint
        return (f'joint {self.cfg.joints[j]} (target {self.person[j]} of 0..'
                f'{self.cfg.positions[j] - 1}; all targets {self.person})')

    def _estop(self, reason):
        """Stop at once: nothing more is sent until resumed; the driver is told to relax."""
        self.estopped = True
        self.counters.add('estops')
        self.command_sent_at = None  # no re-send
        self.ctl.interrupt()
        self.relax()
        how = 'hold the deadman button to run' if self.cfg.joy_deadman \
            else 'press resume (Start) to go on'
        self.log.warning(f'E-STOP ({reason}): no command leaves the learner, the servos are '
                         f'told to relax; {how}')
        self.changed()

    def _resume(self, t0, reason):
        self.estopped = False
        self.ctl.interrupt()  # the robot may have been moved: no TD update across the stop
        self.log.info(f'resumed ({reason}): fresh transition')
        self.changed()
        if not self.realtime:
            self.lockstep_step(t0)  # the observation that waited

    def _carry(self, on):
        self.carrying = on
        if on:
            self.log.info('carrying back: the last command is held and no progress counts; '
                          'press carry back again once the robot is down')
        else:
            self.counters.add('carry_backs')
            self.ctl.interrupt()  # a new baseline: the move is no reward
            self.log.info('carried back: a fresh transition from here')
        self.changed()

    def stop(self, reason):
        """Stop on our own: nothing more is sent, the node exits with ``reason`` (one line)."""
        self.failure = reason
        self.done = True
        self.ready = False
        self.command_sent_at = None  # no re-send either

    def encoder(self, t0, count, sim_time):
        """Take an encoder reading at wall time ``t0``; ``sim_time``: the learner is on /clock."""
        self.reading(t0, count, sim_time)

    def pose(self, t0, pose, sim_time):
        """Take a progress pose (:class:`~btac_ros.control.progress.Pose`) at wall time ``t0``."""
        self.reading(t0, pose, sim_time, pose.stamp)

    def reading(self, t0, value, sim_time, stamp=None):
        """Take a progress reading (a count or a pose stamped ``stamp``) at wall time ``t0``."""
        self.watchdog.feed(self.progress_name, t0)
        if self.realtime:
            self.hold.encoder(value)
            self.sensor_tick(t0, sim_time)
            return
        self.pairer.on_encoder(value, stamp)
        self.lockstep_step(t0)

    def _time_backwards(self):
        self.counters.add('time_backwards')
        if self.throttle.due('time backwards'):
            self.log.warning('sensor time went backwards (reset?): fresh transition')
        self.ctl.interrupt()

    # -- lockstep ------------------------------------------------------------------------
    def lockstep_step(self, t0):
        """Step on a complete new observation, if there is one and the loop is ready."""
        if not self.ready or self.estopped:
            return  # the observation waits in the pairer (or comes again)
        obs = self.pairer.pop()
        if obs is None:
            return
        self.waiting_since = None
        stamp, angles, reading, restarted = obs
        if restarted:
            self._time_backwards()
        self._step(angles, reading, t0, make_tag(stamp))

    # -- realtime: one step per control period -------------------------------------------
    def clock(self, t0, clock_ns):
        """Take a /clock message (realtime under sim time)."""
        self.tick(t0, self.sim_clock.clock(clock_ns))

    def sensor_tick(self, t0, sim_time):
        """Step a due period from a sensor message (sim time, or after no data was there)."""
        if sim_time:
            # The newest stamp is sim time too: it stands in for a lost or late /clock.
            stamp = self.hold.newest_stamp
            if stamp is not None:
                self.tick(t0, self.sim_clock.stamp(stamp))
        elif self.retry:
            self.tick(t0, self.wall_ns())

    def tick(self, t0, t):
        """Step period k = floor(t / control_period) of ROS time ``t`` (ns) once."""
        if not self.ready:
            return
        k = self.period.due(t)
        if k is None:
            return
        if self.estopped:
            self.period.done(k)  # a stopped period: nothing is sent
            return
        label = f'{PERIOD_PREFIX}{k}'
        state = self.watch_state(t0)
        obs = self.hold.sample(t) if state == OK else None
        if obs is None:
            self.retry = True
            if state == STALE and self.command is not None:
                self.counters.add('held_periods')
                self.send(self.command, label)  # hold the last command
                self.period.done(k)
            return
        self.retry = False
        stamp, angles, reading, age = obs
        if age > self.period.period_ns or stamp == self.last_obs_stamp:
            # No new data for a whole period: no TD update across the gap.
            self.counters.add('old_observations')
            self.ctl.interrupt()
        self.last_obs_stamp = stamp
        self.stats.observation_age(age / NS)
        self.period.done(k)
        self._step(angles, reading, t0, label)

    # -- one step ------------------------------------------------------------------------
    def _step(self, angles, reading, t0, label):
        if self.pending_cfg is not None:
            self._apply_pending()
        if self.carrying and self.command is not None:
            self.label = label
            self.send(self.command, label)  # held while carried: no step, no progress
            self.command_sent_at = time.monotonic()
            return
        ctl = self.ctl
        transfer_verdict = ctl.transfer.verdict if ctl.transfer is not None else None
        if self.person is not None:
            self.counters.add('human_steps')
        exploring = ctl.schedule is not None
        command, reward, _ = ctl.act(reading, angles, self.person)
        if ctl.transfer is not None and ctl.transfer.verdict != transfer_verdict:
            self._transfer_verdict(ctl.transfer)
        if exploring and ctl.schedule is None and not ctl.actor_resets:
            self.log.info(f'temperature back to 1 after {ctl.explored} learning steps: the '
                          'pretrained policy as learned from here on')
        problem = ctl.progress.problem
        if problem in progress.NOT_BAD:
            self.counters.add(problem)
            self.log.info(f'{self.progress_name}: {problem} (a jump of at least '
                          f'{self.cfg.progress_reposition} m): fresh transition')
        elif problem is not None:
            self.bad(problem, self.progress_name)
        self.command, self.label = array.array('d', command.tolist()), label
        self.send(self.command, label)
        now = time.monotonic()
        self.stats.command(t0, now, command)
        self.command_sent_at = now
        if reward is None:
            return
        self.stats.learning_step(now)
        step = ctl.step_count
        distance = ctl.distance_m
        if self.step_log is not None:
            self.step_log.write(step, reward, distance)
        interval = self.cfg.checkpoint_interval
        if interval and step % interval == 0:
            self.save()
        if self.cfg.max_steps and step >= self.cfg.max_steps:
            self.done = True
        self.learned(reward, distance)

    def _transfer_verdict(self, check):
        metres = self.ctl.progress.metres_per_unit
        distance, chance = check.units * metres, check.chance * metres
        if check.verdict == pretrained.OK:
            self.log.info(f'pretrained policy: {distance:.3f} m over the first {check.steps} '
                          f'steps, better than chance ({chance:.3f} m)')
            return
        what = 'actor restarted from zero' if self.cfg.on_bad_transfer == 'reset' \
            else 'kept (on_bad_transfer: warn)'
        if check.verdict == pretrained.NO_PROGRESS:
            self.log.warning(f'pretrained policy: no progress ({distance:.3f} m) over the first '
                             f'{check.steps} steps, no better than chance (does '
                             f'{self.progress_name} reach the learner?); {what}')
        else:
            self.log.warning(f'pretrained policy worse than chance on this robot: '
                             f'{distance:.3f} m over the first {check.steps} steps (chance '
                             f'{chance:.3f} m); {what}')
        self.changed()

    # -- wall-clock watch ----------------------------------------------------------------
    def watch_state(self, now):
        """Check the sensor watchdog; act on and log each change of state; return the state.

        The only caller of ``Watchdog.check``, so no change of state goes unlogged.
        """
        state, changed = self.watchdog.check(now)
        if changed and state == STALE:
            self.counters.add('stale_events')
            stale = ', '.join(self.watchdog.stale_streams(now))
            if self.realtime:
                self.log.warning(f'STALE: no {stale} for {self.cfg.stale_timeout} s; holding '
                                 'the last command, learning stopped')
                self.ctl.interrupt()
            else:
                # Lockstep: the simulation waits for the command too, so the transition in
                # progress stays valid (a restarted simulator shows as time going back).
                self.log.warning(f'STALE: no {stale} for {self.cfg.stale_timeout} s; '
                                 're-sending the last command, the transition waits')
            self.changed()
        elif changed and state == OK:
            if not self.watchdog.stale_events:
                self.log.info('sensors OK')
            else:
                self.log.info('sensors back: fresh transition' if self.realtime
                              else 'sensors back: the transition goes on (lockstep)')
            self.changed()
        return state

    def watch(self, now, sim_time):
        """Run the wall-clock watch (every few tens of ms): watchdog, retries, re-sends."""
        state = self.watch_state(now)
        if self.cfg.joy_deadman and not self.estopped and \
                self.joy.stale(now, self.cfg.joy_timeout):
            self._estop(f'no joy message for {self.cfg.joy_timeout:g} s (joy_deadman)')
        if self.estopped:
            return
        if (self.pose_source and self.waiting_since is not None and self.ready
                and self.watchdog.last[self.progress_name] is not None
                and now - self.waiting_since > self.cfg.resend_timeout / 2):
            # Lockstep: the observation's pose never came (a frame without the marker):
            # answer the observation without it, a fresh transition. Not before the first
            # pose: until the pose stream has matched, the simulator re-publishes.
            obs = self.pairer.pop_unpaired()
            self.waiting_since = None
            if obs is not None:
                self._step(obs[1], None, now, make_tag(obs[0]))
        if self.retry and state == OK and self.realtime:
            self.sensor_tick(now, sim_time)  # data back after a hold: step the current period
        if (not self.realtime and self.command_sent_at is not None
                and now - self.command_sent_at > self.cfg.resend_timeout):
            # No observation answered the last command: send it again. The tag makes this
            # idempotent at the simulator (see btac_ros.control.lockstep).
            self.counters.add('resent_commands')
            self.send(self.command, self.label)
            self.command_sent_at = now

    # -- reports -------------------------------------------------------------------------
    def status(self):
        """Return the learner's :class:`~btac_ros.control.status.Status` for /diagnostics."""
        state = self.watchdog.state
        if self.estopped:
            level, message = 'WARN', 'e-stopped: no commands' + (
                ' (hold the deadman button to run)' if self.cfg.joy_deadman
                else ' (resume: Start)')
        elif state == STALE:
            level, message = 'STALE', 'sensors stale: holding the last command'
        elif self._bad_transfer():
            failed = 'worse than chance' if self.ctl.transfer.verdict == pretrained.BAD \
                else 'made no progress'
            level, message = 'WARN', f'pretrained policy {failed} on this robot' + (
                ': actor restarted from zero' if self.ctl.actor_resets else '')
        elif self.counters.take_new():
            level, message = 'WARN', 'bad or unusual input in the last period (see counters)'
        elif not self.ready:
            level, message = 'OK', 'waiting for the command topic to match'
        else:
            level, message = 'OK', 'waiting for sensors' if state != OK else 'learning' \
                if self.ctl.learning else 'paused'
        recent = percentiles_ms(self.stats.interval[-1000:])
        hand = 'e-stop' if self.estopped else 'carrying' if self.carrying else \
            'intervening' if self.person is not None else ''
        values = {'state': state, 'learning': self.ctl.learning, 'step': self.ctl.step_count,
                  'hand': hand,
                  'joints': len(self.cfg.joints), 'distance_m': f'{self.ctl.distance_m:.4f}',
                  'fresh_transitions': self.ctl.fresh_starts,
                  'limited_commands': self.ctl.safety.limited,
                  'periods_stepped': self.period.done_periods,
                  **self._transfer_values(), **self._watch_values(),
                  'missed_periods': self.period.missed,
                  **{f'interval_{k}_ms': '' if recent[k] is None else f'{recent[k]:.2f}'
                     for k in ('p50', 'p99', 'max')},
                  **self.counters}
        if self.ctl.command is not None:
            values.update({f'command/{j}': f'{c:.4f}'
                           for j, c in zip(self.cfg.joints, self.ctl.command)})
        return Status(level, message, values)

    def _transfer_values(self):
        check = self.ctl.transfer
        if check is None:
            return {}
        return {'transfer': check.verdict or f'checking ({check.done}/{check.steps})',
                'transfer_chance_m': f'{check.chance * self.ctl.progress.metres_per_unit:.4f}',
                'actor_resets': self.ctl.actor_resets}

    def _watch_values(self):
        """Return the temperature and the last window's progress, entropy and change."""
        values = {'temperature': f'{self.ctl.temperature:.3f}'}
        last = self.ctl.watch.last
        if last is not None:
            values.update({
                f'distance_{self.ctl.watch.window}_steps_m':
                    f'{last.units * self.ctl.progress.metres_per_unit:.4f}',
                'policy_entropy_nats': f'{last.entropy:.3f}',
                'policy_change_nats': '' if last.change is None else f'{last.change:.5f}',
                'policy_changing': {True: 'yes', False: 'no', None: ''}[last.changing]})
        return values

    def progress_windows(self):
        """Return every closed window of the run (step, distance_m, temperature, nats)."""
        metres = self.ctl.progress.metres_per_unit
        return [{'step': w.step, 'distance_m': w.units * metres, 'temperature': w.temperature,
                 'entropy_nats': w.entropy, 'change_nats': w.change, 'changing': w.changing}
                for w in self.ctl.watch.windows]

    def _bad_transfer(self):
        check = self.ctl.transfer
        return check is not None and check.verdict in pretrained.FAILED

    def summary(self):
        """Return a dict of what the run did: steps, timing percentiles (ms), counters."""
        return {'steps': self.ctl.step_count, 'joints': list(self.cfg.joints),
                'distance_m': self.ctl.distance_m, **self.stats.summary(),
                'periods': {'stepped': self.period.done_periods,
                            'missed': self.period.missed, 'restarts': self.period.restarts},
                'parameters_finite': bool(self.ctl.parameters_finite()),
                'fresh_transitions': self.ctl.fresh_starts, **self._transfer_values(),
                'temperature': self.ctl.temperature, 'windows': self.progress_windows(),
                'counters': dict(self.counters)}

    def waiting(self, command_subscriptions):
        """Return what the loop still waits for before its first step (empty once stepping).

        ``command_subscriptions``: how many subscriptions the command topic has now.
        """
        if self.ctl.step_count or self.command is not None or self.done:
            return []
        waits = []
        if not self.ready:
            waits.append(f'{COMMANDS.name} to have {self.cfg.command_subscribers} '
                         f'subscription(s) (has {command_subscriptions})')
        streams = [JS] if self.counts_in_joint_states else [JS, self.progress_name]
        waits += [f'a message on {name}' for name in streams
                  if self.watchdog.last[name] is None]
        if self.cfg.joy_deadman and self.estopped:
            waits.append(f'the deadman button held on {self.cfg.joy_topic} (joy_deadman)')
        return waits

    def start_line(self, sim_time):
        """Return the line a run starts with: learner, mode, joints, step, checkpoint."""
        cfg = self.cfg
        return (f'{cfg.algorithm} learner, {cfg.mode}{" (sim time)" if sim_time else ""}, '
                f'{len(cfg.joints)} joints {list(cfg.joints)}, step {self.ctl.step_count}, '
                f'checkpoint {cfg.checkpoint_path or "off"}')

    def set_learning(self, on):
        """Pause (False: the policy only acts) or resume learning; return what it does."""
        self.ctl.learning = bool(on)
        return 'learning' if on else 'paused: acting only'

    def step_values(self, reward, distance):
        """Return the labelled values of the last step (the viewer's learner/step)."""
        ctl = self.ctl
        return {'step': ctl.step_count, 'reward': reward, 'distance_cm': 100 * distance,
                **ctl.step_report()}

    def exit_line(self):
        """Return the one line a run ends with: steps, distance, checkpoint, counters."""
        path = self.cfg.checkpoint_path
        if not path:
            saved = 'no checkpoint (checkpoint_path is empty)'
        elif self.last_checkpoint_step is not None and \
                self.last_checkpoint_step == self.ctl.step_count and self.failure is None:
            saved = f'checkpoint {path} (step {self.last_checkpoint_step})'
        else:
            saved = f'checkpoint {path} not written'
        counts = {k: v for k, v in self.counters.items() if v}
        return (f'stopped after {self.ctl.step_count} steps, {self.ctl.distance_m:.3f} m; '
                f'{saved}' + (f'; counters {counts}' if counts else ''))

    def close(self):
        """Save the checkpoint, flush the step log, write the summary."""
        if self.cfg.checkpoint_path and self.last_checkpoint_step != self.ctl.step_count \
                and self.failure is None:
            self.save()  # not after a refused run: its steps are not the robot's
        if self.step_log is not None:
            self.step_log.close()
            self.step_log = None
        if self.cfg.summary_path:
            path = pathlib.Path(self.cfg.summary_path)
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix('.tmp')
            tmp.write_text(json.dumps(self.summary(), indent=1))
            os.replace(tmp, path)
