"""Learner node: the binary-tree actor-critic learning through ROS 2 topics.

Subscribes ``joint_states`` (sensor_msgs/JointState, joints matched by name) and
``wheel_encoder`` (std_msgs/Int32, cumulative pulses), both with sensor-data QoS; publishes
``forward_position_controller/commands`` (std_msgs/Float64MultiArray, reliable), per step
``~/reward`` (std_msgs/Float64, clipped pulses) and ``~/distance`` (std_msgs/Float64, metres
since the start, from the encoder), and ``/diagnostics``. Services ``~/save_checkpoint``
(std_srvs/Trigger) and ``~/set_learning`` (std_srvs/SetBool: false pauses learning, the
policy still acts; true resumes).

Lockstep mode steps once per simulator observation (protocol in
:mod:`btac_ros.control.lockstep`); realtime mode steps on a timer at ``control_period`` in
ROS time with the latest sensor values. The per-step rule is
:class:`btac_ros.control.controller.LearningController`.
"""
import array
import json
import os
import pathlib
import sys
import time

from btac_ros.control import inputs
from btac_ros.control.checkpoint import load_checkpoint, remove_stale_temporaries, \
    save_checkpoint
from btac_ros.control.config import LEARNER_PARAMS, LearnerConfig
from btac_ros.control.lockstep import make_tag, ObservationPairer, stamp_ns
from btac_ros.control.watchdog import OK, STALE, Watchdog
import numpy as np

NAME = 'learner'
SUMMARY = 'Binary-tree actor-critic learner node (btac_ros).'
THROTTLE = 5.0  # s between repeated log lines of one kind
COUNTERS = (inputs.EMPTY, inputs.LENGTH_MISMATCH, inputs.MISSING_JOINT, inputs.UNKNOWN_JOINTS,
            inputs.NON_FINITE, inputs.OUT_OF_RANGE, 'encoder_jump', 'time_backwards',
            'duplicate_joint_states', 'resent_commands', 'stale_events', 'checkpoint_errors')


def open_step_log(path, resume_step):
    """Open the per-step CSV for appending; on resume keep only rows up to ``resume_step``.

    Steps done after the checkpoint that was resumed from were lost with the learner; they
    are dropped from the log, so every step appears once.
    """
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = 'step,reward,distance_cm\n'
    rows = []
    if resume_step and path.exists():
        for line in path.read_text().splitlines(keepends=True)[1:]:
            head = line.split(',', 1)[0]
            if line.endswith('\n') and head.isdigit() and int(head) <= resume_step:
                rows.append(line)
    tmp = path.with_suffix('.tmp')
    tmp.write_text(header + ''.join(rows))
    os.replace(tmp, path)
    return open(path, 'a')


class LearnerNode:
    """The learner: a thin ROS shell around LearningController (built by :func:`make`)."""

    def __init__(self, node, cfg):
        from rclpy.clock import Clock, ClockType
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64, Float64MultiArray, Int32, MultiArrayDimension
        from std_srvs.srv import SetBool, Trigger
        from btac_ros.control.controller import LearningController
        from btac_ros.ros.diagnostics import Counters
        from btac_ros.ros.qos import RELIABLE_QOS, SENSOR_QOS
        from diagnostic_msgs.msg import DiagnosticArray

        self.node = node
        self.cfg = cfg
        self.log = node.get_logger()
        self.ctl = LearningController(cfg)
        self.counters = Counters(COUNTERS)
        self.watchdog = Watchdog(cfg.stale_timeout)
        self.pairer = ObservationPairer()
        self.done = False
        self.on_done = None  # set by the runner: ends the spin
        self.latencies = []
        self.first_step_at = self.last_step_at = None
        self.cmd_min = np.full(2, np.inf)
        self.cmd_max = np.full(2, -np.inf)
        self.started = time.monotonic()
        self.last_checkpoint_step = None
        self._load_checkpoint()
        self._reward_msg, self._distance_msg = Float64(), Float64()
        self._cmd = Float64MultiArray()
        self._cmd.layout.dim = [MultiArrayDimension(label='joints', size=2, stride=2)]
        self._cmd_sent_at = None
        self._latest = None  # realtime: (stamp, angles)
        self._latest_count = None
        self._last_step_stamp = None
        self._csv = None
        if cfg.steps_csv:
            self._csv = open_step_log(cfg.steps_csv, self.ctl.step_count)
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
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        # Watchdog and re-sends run on the wall clock: in lockstep, ROS time stops with the
        # simulator, so a sim-time timeout would never fire.
        node.create_timer(min(0.05, cfg.resend_timeout / 2), self._on_watch, clock=steady)
        node.create_timer(1.0, self._publish_diagnostics, clock=steady)
        if cfg.mode == 'realtime':
            node.create_timer(cfg.control_period, self._on_control_timer)
        self.log.info(
            f'{cfg.algorithm} learner, {cfg.mode}, joints {list(cfg.joints)}, '
            f'step {self.ctl.step_count}, checkpoint {cfg.checkpoint_path or "off"}')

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
        self.log.info(f'resumed from {path} at step {self.ctl.step_count}')

    def save(self):
        """Write the checkpoint now (if a path is set); return (ok, message)."""
        if not self.cfg.checkpoint_path:
            return False, 'checkpoint_path is not set'
        if self._csv is not None:
            self._csv.flush()  # the step log on disk covers every checkpointed step
        try:
            save_checkpoint(self.cfg.checkpoint_path, **self.ctl.checkpoint())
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
        angles, problem = inputs.joint_angles(msg.name, msg.position, cfg.joints,
                                              cfg.joint_low, cfg.joint_high,
                                              cfg.angle_tolerance)
        if problem == inputs.UNKNOWN_JOINTS:
            self.counters.add(problem)
        elif problem is not None:
            self._bad(problem, 'joint_states')
            return
        self.watchdog.feed('joint_states', t0)
        stamp = stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
        if cfg.mode == 'realtime':
            self._realtime_joint_state(stamp, angles)
            return
        kind = self.pairer.on_joint_state(stamp, angles)
        if kind == ObservationPairer.DUPLICATE:
            self.counters.add('duplicate_joint_states')
            return
        self._try_lockstep_step(t0)

    def _on_encoder(self, msg):
        t0 = time.monotonic()
        self.watchdog.feed('wheel_encoder', t0)
        if self.cfg.mode == 'realtime':
            self._latest_count = int(msg.data)
            return
        self.pairer.on_encoder(int(msg.data))
        self._try_lockstep_step(t0)

    def _realtime_joint_state(self, stamp, angles):
        if self._latest is not None:
            if stamp == self._latest[0]:
                self.counters.add('duplicate_joint_states')
                return
            if stamp < self._latest[0]:
                self._time_backwards()
        self._latest = (stamp, angles)

    def _time_backwards(self):
        self.counters.add('time_backwards')
        self.log.warning('sensor time went backwards (reset?): fresh transition',
                         throttle_duration_sec=THROTTLE)
        self.ctl.interrupt()

    # -- stepping ------------------------------------------------------------------------
    def _try_lockstep_step(self, t0):
        obs = self.pairer.pop()
        if obs is None:
            return
        stamp, angles, count, restarted = obs
        if restarted:
            self._time_backwards()
        self._step(angles, count, t0, tag=make_tag(stamp))

    def _on_control_timer(self):
        t0 = time.monotonic()
        state, _ = self.watchdog.check(t0)
        if state != OK or self._latest is None or self._latest_count is None:
            self._hold()
            return
        stamp, angles = self._latest
        if self._last_step_stamp is not None and stamp == self._last_step_stamp:
            self._hold()  # no new joint state since the last step
            return
        self._last_step_stamp = stamp
        self._step(angles, self._latest_count, t0, tag='joints')

    def _hold(self):
        """Send the last command again (or nothing before the first step)."""
        if self._cmd_sent_at is not None:
            self.pub_cmd.publish(self._cmd)

    def _step(self, angles, count, t0, tag):
        jumps = self.ctl.encoder.jumps
        command, reward, pulses = self.ctl.act(count, angles)
        if self.ctl.encoder.jumps != jumps:
            self._bad('encoder_jump', 'wheel_encoder')
        self._cmd.layout.dim[0].label = tag
        self._cmd.data = array.array('d', command)
        self.pub_cmd.publish(self._cmd)
        now = time.monotonic()
        self.latencies.append(now - t0)
        self._cmd_sent_at = now
        np.minimum(self.cmd_min, command, out=self.cmd_min)
        np.maximum(self.cmd_max, command, out=self.cmd_max)
        if reward is None:
            return
        cpu = time.process_time()
        if self.first_step_at is None:
            self.first_step_at, self.first_step_cpu = now, cpu
        self.last_step_at, self.last_step_cpu = now, cpu
        step = self.ctl.step_count
        distance = self.ctl.distance_m
        # Nobody listening (as in `btac graph`): skip building and sending these two.
        if self.pub_reward.get_subscription_count():
            self._reward_msg.data = float(reward)
            self.pub_reward.publish(self._reward_msg)
        if self.pub_distance.get_subscription_count():
            self._distance_msg.data = distance
            self.pub_distance.publish(self._distance_msg)
        if self._csv is not None:
            self._csv.write(f'{step},{reward},{distance * 100:.4f}\n')
            if step % 100 == 0:
                self._csv.flush()
        interval = self.cfg.checkpoint_interval
        if interval and step % interval == 0:
            self.save()
        if self.cfg.max_steps and step >= self.cfg.max_steps:
            self.done = True
            if self.on_done is not None:
                self.on_done()

    # -- wall-clock watch ----------------------------------------------------------------
    def _on_watch(self):
        now = time.monotonic()
        state, changed = self.watchdog.check(now)
        if changed and state == STALE:
            self.counters.add('stale_events')
            stale = ', '.join(self.watchdog.stale_streams(now))
            self.log.warning(f'STALE: no {stale} for {self.cfg.stale_timeout} s; holding the '
                             'last command, learning stopped')
            self.ctl.interrupt()
            self._publish_diagnostics()
        elif changed and state == OK:
            self.log.info('sensors back: fresh transition' if self.watchdog.stale_events
                          else 'sensors OK')
            self._publish_diagnostics()
        if (self.cfg.mode == 'lockstep' and self._cmd_sent_at is not None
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
        values = {'state': state, 'learning': self.ctl.learning, 'step': self.ctl.step_count,
                  'distance_m': f'{self.ctl.distance_m:.4f}',
                  'fresh_transitions': self.ctl.fresh_starts,
                  'limited_commands': self.ctl.safety.limited, **self.counters}
        self.pub_diag.publish(diagnostic_array(self.node.get_clock().now().to_msg(),
                                               f'{NAME}: {self.node.get_fully_qualified_name()}',
                                               level, message, values))

    # -- shutdown ------------------------------------------------------------------------
    def summary(self):
        """Return a dict of what the run did: steps, latency percentiles (ms), counters."""
        lat = np.array(self.latencies) * 1e3
        pct = {f'p{q}': float(np.percentile(lat, q)) for q in (50, 90, 99)} if lat.size else {}
        span = (self.last_step_at - self.first_step_at) if self.first_step_at else 0.0
        return {'steps': self.ctl.step_count, 'distance_m': self.ctl.distance_m,
                'wall_s': time.monotonic() - self.started, 'stepping_s': span,
                'cpu_stepping_s': (self.last_step_cpu - self.first_step_cpu)
                if self.first_step_at else 0.0,
                'steps_per_s': (self.ctl.step_count - 1) / span if span > 0 else None,
                'latency_ms': {**pct, 'max': float(lat.max()) if lat.size else None,
                               'n': int(lat.size)},
                'parameters_finite': bool(self.ctl.parameters_finite()),
                'command_min': self.cmd_min.tolist(), 'command_max': self.cmd_max.tolist(),
                'fresh_transitions': self.ctl.fresh_starts, 'counters': dict(self.counters)}

    def close(self):
        """Save the checkpoint, flush the step log, write the summary."""
        if self.cfg.checkpoint_path and self.last_checkpoint_step != self.ctl.step_count:
            self.save()
        if self._csv is not None:
            self._csv.close()
            self._csv = None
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
