"""Learner node: the binary-tree actor-critic learning through ROS 2 topics, N joints.

Subscribes ``joint_states`` (sensor_msgs/JointState, joints matched by name) and
``wheel_encoder`` (std_msgs/Int32, cumulative pulses), both with sensor-data QoS; publishes
``forward_position_controller/commands`` (std_msgs/Float64MultiArray of N targets, reliable),
per step ``~/reward`` (std_msgs/Float64, clipped pulses) and ``~/distance`` (std_msgs/Float64,
metres since the start, from the encoder), and ``/diagnostics``. Services
``~/save_checkpoint`` (std_srvs/Trigger) and ``~/set_learning`` (std_srvs/SetBool: false
pauses learning, the policy still acts; true resumes).

Lockstep mode steps once per simulator observation (protocol in
:mod:`btac_ros.control.lockstep`). Realtime mode steps once per ``control_period`` of ROS
time (:mod:`btac_ros.control.clocking`): on the wall clock, on a timer aligned to the period
boundaries; under ``use_sim_time``, on the ``/clock`` messages (and sensor stamps) that
reach a new period, so it follows a simulated clock at any speed, also one that stops at a
boundary until the command arrives; each command's layout label is ``period:<k>``, the
period index k = floor(t / control_period). The per-step rule is
:class:`btac_ros.control.controller.LearningController`. Structural parameters are
read-only; the live ones (``LIVE_PARAMS``) take effect at the next step.
"""
import array
import dataclasses
import json
import os
import pathlib
import sys
import time

from btac_ros.control import inputs
from btac_ros.control.checkpoint import load_checkpoint, remove_stale_temporaries, \
    save_checkpoint
from btac_ros.control.clocking import NS, PeriodClock, SampleHold, SimClock
from btac_ros.control.config import LEARNER_PARAMS, LearnerConfig, LIVE_PARAMS
from btac_ros.control.lockstep import make_tag, ObservationPairer, split_wheel_count, \
    stamp_ns
from btac_ros.control.run_stats import percentiles_ms, RunStats
from btac_ros.control.step_log import StepLog
from btac_ros.control.watchdog import OK, STALE, Watchdog
from btac_ros.core.settings import ConfigError

NAME = 'learner'
THROTTLE = 5.0  # s between repeated log lines of one kind
TICK_OFFSET = 0.001  # s after each period boundary that the wall-clock tick fires
PERIOD_PREFIX = 'period:'  # realtime commands' layout label: period index k
COUNTERS = (inputs.EMPTY, inputs.LENGTH_MISMATCH, inputs.MISSING_JOINT, inputs.UNKNOWN_JOINTS,
            inputs.NON_FINITE, inputs.OUT_OF_RANGE, 'encoder_jump', 'time_backwards',
            'duplicate_joint_states', 'resent_commands', 'stale_events', 'checkpoint_errors',
            'old_observations', 'held_periods', 'parameter_changes')


class LearnerNode:
    """The learner: a thin ROS shell around LearningController (built by :func:`make`)."""

    def __init__(self, node, cfg):
        from rclpy.clock import Clock, ClockType
        from rosgraph_msgs.msg import Clock as ClockMsg
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64, Float64MultiArray, Int32, MultiArrayDimension
        from std_srvs.srv import SetBool, Trigger
        from btac_ros.control.controller import LearningController
        from btac_ros.ros.diagnostics import Counters
        from btac_ros.ros.qos import CLOCK_QOS, RELIABLE_QOS, SENSOR_QOS
        from diagnostic_msgs.msg import DiagnosticArray

        self.node = node
        self.cfg = cfg
        self.n = len(cfg.joints)
        self.log = node.get_logger()
        self.ctl = LearningController(cfg)
        self.counters = Counters(COUNTERS)
        self.watchdog = Watchdog(cfg.stale_timeout)
        self.pairer = ObservationPairer()
        self.period = PeriodClock(cfg.control_period)
        self.hold = SampleHold()
        self.stats = RunStats(self.n)
        self.sim_time = bool(node.get_parameter('use_sim_time').value)
        self.realtime = cfg.mode == 'realtime'
        self.done = False
        self.on_done = None  # set by the runner: ends the spin
        self.last_checkpoint_step = None
        self._pending_cfg = None  # live parameter changes, taken at the next step
        self.sim_clock = SimClock()  # sim time from /clock and sensor stamps
        self._retry = False  # a due period found no usable data: sensors may trigger it
        self._last_obs_stamp = None
        self._load_checkpoint()
        self._reward_msg, self._distance_msg = Float64(), Float64()
        self._cmd = Float64MultiArray()
        self._cmd.layout.dim = [MultiArrayDimension(label='joints', size=self.n,
                                                    stride=self.n)]
        self._dim = self._cmd.layout.dim[0]
        self._cmd_sent_at = None
        self._log = StepLog(cfg.steps_csv, self.ctl.step_count) if cfg.steps_csv else None
        self.pub_cmd = node.create_publisher(Float64MultiArray,
                                             'forward_position_controller/commands',
                                             RELIABLE_QOS)
        self.pub_reward = node.create_publisher(Float64, '~/reward', 10)
        self.pub_distance = node.create_publisher(Float64, '~/distance', 10)
        self.pub_diag = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.sub_js = node.create_subscription(JointState, 'joint_states',
                                               self._on_joint_state, SENSOR_QOS)
        self.sub_enc = node.create_subscription(Int32, 'wheel_encoder', self._on_encoder,
                                                SENSOR_QOS)
        node.create_service(Trigger, '~/save_checkpoint', self._srv_save)
        node.create_service(SetBool, '~/set_learning', self._srv_set_learning)
        node.add_on_set_parameters_callback(self._on_set_parameters)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        # Watchdog and re-sends run on the wall clock: in lockstep, ROS time stops with the
        # simulator, so a sim-time timeout would never fire.
        node.create_timer(min(0.05, cfg.resend_timeout / 2), self._on_watch, clock=steady)
        node.create_timer(1.0, self._publish_diagnostics, clock=steady)
        if self.realtime and self.sim_time:
            # Timers of the events executor do not follow sim time: /clock drives the steps.
            self.sub_clock = node.create_subscription(ClockMsg, '/clock', self._on_clock,
                                                      CLOCK_QOS)
        elif self.realtime:
            self._system = Clock(clock_type=ClockType.SYSTEM_TIME)
            wait = (self.period.period_ns - time.time_ns() % self.period.period_ns) / NS
            self._align = node.create_timer(wait + TICK_OFFSET, self._start_ticks,
                                            clock=self._system)
        self.log.info(
            f'{cfg.algorithm} learner, {cfg.mode}{" (sim time)" if self.sim_time else ""}, '
            f'{self.n} joints {list(cfg.joints)}, step {self.ctl.step_count}, checkpoint '
            f'{cfg.checkpoint_path or "off"}')

    # -- checkpoints ---------------------------------------------------------------------
    def _load_checkpoint(self):
        path = self.cfg.checkpoint_path
        if path and remove_stale_temporaries(path):
            self.log.warning(f'removed the temporary file of an interrupted write of {path}')
        if not path or not os.path.exists(path):
            return
        ckpt = load_checkpoint(path, config_hash=self.cfg.learner_hash(),
                               shapes=self.ctl.param_shapes())
        self.ctl.restore(ckpt)
        self.last_checkpoint_step = self.ctl.step_count
        differ = {k: v for k, v in ckpt.get('live', {}).items()
                  if k in LIVE_PARAMS and v != getattr(self.cfg, k)}
        note = f' (it was saved with {differ}; the parameters given now apply)' if differ else ''
        self.log.info(f'resumed from {path} at step {self.ctl.step_count}{note}')

    def save(self):
        """Write the checkpoint now (if a path is set); return (ok, message)."""
        if not self.cfg.checkpoint_path:
            return False, 'checkpoint_path is not set'
        if self._log is not None:
            self._log.flush()  # the step log on disk covers every checkpointed step
        live = {k: getattr(self.cfg, k) for k in LIVE_PARAMS}
        try:
            save_checkpoint(self.cfg.checkpoint_path, **self.ctl.checkpoint(), live=live)
        except OSError as exc:
            self.counters.add('checkpoint_errors')
            self.log.error(f'checkpoint not written: {exc}', throttle_duration_sec=THROTTLE)
            return False, str(exc)
        self.last_checkpoint_step = self.ctl.step_count
        return True, f'step {self.ctl.step_count} -> {self.cfg.checkpoint_path}'

    def _srv_save(self, request, response):
        response.success, response.message = self.save()
        return response

    def _srv_set_learning(self, request, response):
        self.ctl.learning = bool(request.data)
        response.success = True
        response.message = 'learning' if request.data else 'paused: acting only'
        self.log.info(response.message)
        return response

    # -- parameters ----------------------------------------------------------------------
    def _on_set_parameters(self, params):
        """Validate live parameter changes; they take effect at the next step.

        Read-only parameters never get here (rclpy rejects them first, naming them).
        """
        from rcl_interfaces.msg import SetParametersResult
        from btac_ros.ros.params import plain
        base = self._pending_cfg or self.cfg
        changes = {}
        for p in params:
            if p.name not in LIVE_PARAMS:
                continue
            value = plain(p.value)
            if isinstance(getattr(base, p.name), float) and isinstance(value, int) \
                    and not isinstance(value, bool):
                value = float(value)
            changes[p.name] = value
        if not changes:
            return SetParametersResult(successful=True)
        try:
            new = dataclasses.replace(base, **changes)
        except (ConfigError, TypeError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._pending_cfg = new
        return SetParametersResult(successful=True)

    def _apply_pending(self):
        new, self._pending_cfg = self._pending_cfg, None
        changed = {k: getattr(new, k) for k in LIVE_PARAMS
                   if getattr(new, k) != getattr(self.cfg, k)}
        self.cfg = new
        self.ctl.apply_live(new)
        self.watchdog.timeout = new.stale_timeout
        self.counters.add('parameter_changes')
        self.log.info(f'live parameters from step {self.ctl.step_count + 1}: {changed}')

    # -- sensors -------------------------------------------------------------------------
    def _bad(self, problem, what):
        self.counters.add(problem)
        totals = {k: v for k, v in self.counters.items() if v}
        self.log.warning(f'{what}: {problem}, message skipped (at most one line per '
                         f'{THROTTLE:g} s; counts so far: {totals})',
                         throttle_duration_sec=THROTTLE)

    def _on_joint_state(self, msg):
        t0 = time.monotonic()
        cfg = self.cfg
        names, positions, count = msg.name, msg.position, None
        if not self.realtime:
            # The lockstep simulator's encoder count of this observation (control.lockstep).
            try:
                names, positions, count = split_wheel_count(names, positions)
            except ValueError:
                self._bad(inputs.NON_FINITE, 'joint_states')
                return
        angles, problem = inputs.joint_angles(names, positions, cfg.joints,
                                              cfg.joint_low, cfg.joint_high,
                                              cfg.angle_tolerance)
        if problem == inputs.UNKNOWN_JOINTS:
            self.counters.add(problem)
        elif problem is not None:
            self._bad(problem, 'joint_states')
            return
        self.watchdog.feed('joint_states', t0)
        stamp = stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
        if self.realtime:
            kind = self.hold.joint_state(stamp, angles)
            if kind == SampleHold.DUPLICATE:
                self.counters.add('duplicate_joint_states')
            elif kind == SampleHold.BACKWARDS:
                self._time_backwards()
            return
        kind = self.pairer.on_joint_state(stamp, angles, count)
        if kind == ObservationPairer.DUPLICATE:
            self.counters.add('duplicate_joint_states')
            return
        self._try_lockstep_step(t0)

    def _on_encoder(self, msg):
        t0 = time.monotonic()
        self.watchdog.feed('wheel_encoder', t0)
        if self.realtime:
            self.hold.encoder(int(msg.data))
            self._sensor_tick(t0)
            return
        self.pairer.on_encoder(int(msg.data))
        self._try_lockstep_step(t0)

    def _time_backwards(self):
        self.counters.add('time_backwards')
        self.log.warning('sensor time went backwards (reset?): fresh transition',
                         throttle_duration_sec=THROTTLE)
        self.ctl.interrupt()

    # -- lockstep ------------------------------------------------------------------------
    def _try_lockstep_step(self, t0):
        obs = self.pairer.pop()
        if obs is None:
            return
        stamp, angles, count, restarted = obs
        if restarted:
            self._time_backwards()
        self._dim.label = make_tag(stamp)
        self._step(angles, count, t0)

    # -- realtime: one step per control period -------------------------------------------
    def _start_ticks(self):
        """First wall-clock tick, just after a period boundary; then one per period."""
        self._align.cancel()
        self.node.create_timer(self.cfg.control_period, self._on_tick, clock=self._system)
        self._on_tick()

    def _on_tick(self):
        self._tick(time.monotonic(), time.time_ns())

    def _on_clock(self, msg):
        t0 = time.monotonic()
        self._tick(t0, self.sim_clock.clock(stamp_ns(msg.clock.sec, msg.clock.nanosec)))

    def _sensor_tick(self, t0):
        """Step a due period from a sensor message (sim time, or after no data was there)."""
        if self.sim_time:
            # The newest stamp is sim time too: it stands in for a lost or late /clock.
            stamp = self.hold.newest_stamp
            if stamp is not None:
                self._tick(t0, self.sim_clock.stamp(stamp))
        elif self._retry:
            self._tick(t0, time.time_ns())

    def _tick(self, t0, t):
        """Step period k = floor(t / control_period) of ROS time ``t`` (ns) once."""
        k = self.period.due(t)
        if k is None:
            return
        self._dim.label = f'{PERIOD_PREFIX}{k}'
        state = self._watch(t0)
        obs = self.hold.sample(t) if state == OK else None
        if obs is None:
            self._retry = True
            if state == STALE and self._cmd_sent_at is not None:
                self.counters.add('held_periods')
                self.pub_cmd.publish(self._cmd)  # hold the last command
                self.period.done(k)
            return
        self._retry = False
        stamp, angles, count, age = obs
        if age > self.period.period_ns or stamp == self._last_obs_stamp:
            # No new data for a whole period: no TD update across the gap.
            self.counters.add('old_observations')
            self.ctl.interrupt()
        self._last_obs_stamp = stamp
        self.stats.observation_age(age / NS)
        self.period.done(k)
        self._step(angles, count, t0)

    # -- one step ------------------------------------------------------------------------
    def _step(self, angles, count, t0):
        if self._pending_cfg is not None:
            self._apply_pending()
        ctl = self.ctl
        jumps = ctl.encoder.jumps
        command, reward, pulses = ctl.act(count, angles)
        if ctl.encoder.jumps != jumps:
            self._bad('encoder_jump', 'wheel_encoder')
        self._cmd.data = array.array('d', command.tolist())
        self.pub_cmd.publish(self._cmd)
        now = time.monotonic()
        self.stats.command(t0, now, command)
        self._cmd_sent_at = now
        if reward is None:
            return
        self.stats.learning_step(now)
        step = ctl.step_count
        distance = ctl.distance_m
        # Nobody listening (as in `btac graph`): skip building and sending these two.
        if self.pub_reward.get_subscription_count():
            self._reward_msg.data = float(reward)
            self.pub_reward.publish(self._reward_msg)
        if self.pub_distance.get_subscription_count():
            self._distance_msg.data = distance
            self.pub_distance.publish(self._distance_msg)
        if self._log is not None:
            self._log.write(step, reward, distance)
        interval = self.cfg.checkpoint_interval
        if interval and step % interval == 0:
            self.save()
        if self.cfg.max_steps and step >= self.cfg.max_steps:
            self.done = True
            if self.on_done is not None:
                self.on_done()

    # -- wall-clock watch ----------------------------------------------------------------
    def _watch(self, now):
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
            self._publish_diagnostics()
        elif changed and state == OK:
            if not self.watchdog.stale_events:
                self.log.info('sensors OK')
            else:
                self.log.info('sensors back: fresh transition' if self.realtime
                              else 'sensors back: the transition goes on (lockstep)')
            self._publish_diagnostics()
        return state

    def _on_watch(self):
        now = time.monotonic()
        state = self._watch(now)
        if self._retry and state == OK and self.realtime:
            self._sensor_tick(now)  # data back after a hold: step the current period
        if (not self.realtime and self._cmd_sent_at is not None
                and now - self._cmd_sent_at > self.cfg.resend_timeout):
            # No observation answered the last command: send it again. The tag makes this
            # idempotent at the simulator (see btac_ros.control.lockstep).
            self.counters.add('resent_commands')
            self.pub_cmd.publish(self._cmd)
            self._cmd_sent_at = now

    def _publish_diagnostics(self):
        from btac_ros.ros.diagnostics import diagnostic_array
        state = self.watchdog.state
        if state == STALE:
            level, message = 'STALE', 'sensors stale: holding the last command'
        elif self.counters.take_new():
            level, message = 'WARN', 'bad or unusual input in the last period (see counters)'
        else:
            level, message = 'OK', 'waiting for sensors' if state != OK else 'learning' \
                if self.ctl.learning else 'paused'
        recent = percentiles_ms(self.stats.interval[-1000:])
        values = {'state': state, 'learning': self.ctl.learning, 'step': self.ctl.step_count,
                  'joints': self.n, 'distance_m': f'{self.ctl.distance_m:.4f}',
                  'fresh_transitions': self.ctl.fresh_starts,
                  'limited_commands': self.ctl.safety.limited,
                  'periods_stepped': self.period.done_periods,
                  'missed_periods': self.period.missed,
                  **{f'interval_{k}_ms': '' if recent[k] is None else f'{recent[k]:.2f}'
                     for k in ('p50', 'p99', 'max')},
                  **self.counters}
        if self.ctl.command is not None:
            values.update({f'command/{j}': f'{c:.4f}'
                           for j, c in zip(self.cfg.joints, self.ctl.command)})
        self.pub_diag.publish(diagnostic_array(self.node.get_clock().now().to_msg(),
                                               f'{NAME}: {self.node.get_fully_qualified_name()}',
                                               level, message, values))

    # -- shutdown ------------------------------------------------------------------------
    def summary(self):
        """Return a dict of what the run did: steps, timing percentiles (ms), counters."""
        return {'steps': self.ctl.step_count, 'joints': list(self.cfg.joints),
                'distance_m': self.ctl.distance_m, **self.stats.summary(),
                'periods': {'stepped': self.period.done_periods,
                            'missed': self.period.missed, 'restarts': self.period.restarts},
                'parameters_finite': bool(self.ctl.parameters_finite()),
                'fresh_transitions': self.ctl.fresh_starts, 'counters': dict(self.counters)}

    def close(self):
        """Save the checkpoint, flush the step log, write the summary."""
        if self.cfg.checkpoint_path and self.last_checkpoint_step != self.ctl.step_count:
            self.save()
        if self._log is not None:
            self._log.close()
            self._log = None
        if self.cfg.summary_path:
            path = pathlib.Path(self.cfg.summary_path)
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix('.tmp')
            tmp.write_text(json.dumps(self.summary(), indent=1))
            os.replace(tmp, path)


def make(node, cfg):
    """Binary-tree actor-critic learner node (btac_ros)."""
    return LearnerNode(node, cfg)


def main(argv=None):
    argv = sys.argv if argv is None else argv
    from btac_ros.ros.runner import run_node
    return run_node(argv, NAME, LEARNER_PARAMS, LearnerConfig, make, 'learner')


if __name__ == '__main__':
    sys.exit(main())
