"""Learner node: the binary-tree actor-critic learning through ROS 2 topics, N joints.

Subscribes ``joint_states`` (joints matched by name) and the progress: ``wheel_encoder``
(cumulative pulses), or with ``progress_source`` odometry (``odom``) or a pose (``pose``);
publishes ``forward_position_controller/commands`` (N targets), per step ``~/reward``
(clipped pulses), ``~/distance`` (metres since the start) and ``~/step``, and
``/diagnostics``. Services ``~/save_checkpoint`` and ``~/set_learning`` (false pauses
learning, the policy still acts). With ``joy_topic`` it takes a person's gamepad
(:mod:`btac_ros.control.joy`): e-stop, pause, carry back, intervention; on an e-stop it
calls the drivers' ``~/relax``. Names, types and QoS: :mod:`btac_ros.control.contract`.

This node only decodes messages and keeps the timers; every decision (which period, which
observation, holds, re-sends, live parameters) is :class:`btac_ros.control.learner_loop.
LearnerLoop`'s. It sends nothing until ``forward_position_controller/commands`` has
``command_subscribers`` subscriptions, so the driver gets the first command. Structural
parameters are read-only; the live ones (``LIVE_PARAMS``) take effect at the next step.
"""
import sys
import time

from btac_ros.control import contract as c
from btac_ros.control.clocking import NS
from btac_ros.control.learner_config import LEARNER_PARAMS, LearnerConfig
from btac_ros.control.learner_loop import LearnerLoop
from btac_ros.control.lockstep import stamp_ns
from btac_ros.control import progress
from btac_ros.view import step_message
from btac_ros.ros.messages import pose_of

NAME = c.LEARNER_NODE
SUMMARY = 'Binary-tree actor-critic learner node (btac_ros).'  # --help (also under -OO)
TICK_OFFSET = 0.001  # s after each period boundary that the wall-clock tick fires


class LearnerNode:
    """The learner: a thin ROS shell around LearnerLoop (built by :func:`make`)."""

    def __init__(self, node, cfg):
        from rclpy.clock import Clock, ClockType
        from rosgraph_msgs.msg import Clock as ClockMsg
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64, Float64MultiArray, Int32, MultiArrayDimension
        from std_srvs.srv import SetBool, Trigger
        from btac_ros.ros.diagnostics import DiagnosticsPublisher
        from btac_ros.ros.qos import topic_qos

        self.node, self.cfg = node, cfg
        self.log = node.get_logger()
        self.done = False
        self.on_done = None  # set by the runner: ends the spin
        self.sim_time = bool(node.get_parameter('use_sim_time').value)
        self._reward_msg, self._distance_msg = Float64(), Float64()
        self._cmd = Float64MultiArray()
        self._cmd.layout.dim = [MultiArrayDimension(label='joints', size=len(cfg.joints),
                                                    stride=len(cfg.joints))]
        self.pub_cmd = node.create_publisher(Float64MultiArray, c.COMMANDS.name,
                                             topic_qos(c.COMMANDS))
        self.pub_reward = node.create_publisher(Float64, c.REWARD.name, topic_qos(c.REWARD))
        self.pub_distance = node.create_publisher(Float64, c.DISTANCE.name,
                                                  topic_qos(c.DISTANCE))
        self.pub_step = node.create_publisher(Float64MultiArray, c.LEARNER_STEP.name,
                                              topic_qos(c.LEARNER_STEP))
        self._step_msg = Float64MultiArray()
        self._step_msg.layout.dim = [MultiArrayDimension(label=label, size=size, stride=size)
                                     for label, size in step_message.layout(len(cfg.joints))]
        self.loop = LearnerLoop(cfg, send=self._send, learned=self._learned, log=self.log,
                                changed=lambda: self.diagnostics.publish(), relax=self._relax)
        if self.loop.resume_note:
            self.log.info(self.loop.resume_note)
        self.diagnostics = DiagnosticsPublisher(node, NAME, self.loop.status)
        self.sub_js = node.create_subscription(JointState, c.JOINT_STATES.name,
                                               self._on_joint_state,
                                               topic_qos(c.JOINT_STATES))
        self.sub_enc = self.sub_progress = None
        if cfg.progress_source == progress.WHEEL:
            self.sub_enc = node.create_subscription(Int32, c.WHEEL_ENCODER.name,
                                                    self._on_encoder,
                                                    topic_qos(c.WHEEL_ENCODER))
        else:
            from geometry_msgs.msg import PoseStamped
            from nav_msgs.msg import Odometry
            odometry = cfg.progress_source == progress.ODOMETRY
            self.sub_progress = node.create_subscription(
                Odometry if odometry else PoseStamped, cfg.progress_topic_name,
                lambda m: self._on_pose(m.header, m.pose.pose if odometry else m.pose),
                topic_qos(c.ODOM if odometry else c.POSE))
        self.relax_clients = [node.create_client(Trigger, name) for name in c.RELAX_SERVICES]
        self._relax_request = Trigger.Request()
        if cfg.joy_topic:
            from sensor_msgs.msg import Joy
            self.sub_joy = node.create_subscription(Joy, cfg.joy_topic, self._on_joy,
                                                    topic_qos(c.JOY))
        node.create_service(Trigger, c.SAVE_CHECKPOINT.name, self._srv_save)
        node.create_service(SetBool, c.SET_LEARNING.name, self._srv_set_learning)
        node.add_on_set_parameters_callback(self._on_set_parameters)
        # Watchdog and re-sends run on the wall clock: in lockstep, ROS time stops with the
        # simulator, so a sim-time timeout would never fire.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        node.create_timer(min(0.05, cfg.resend_timeout / 2), self._on_watch, clock=steady)
        self._system = Clock(clock_type=ClockType.SYSTEM_TIME)
        self._align = None
        if cfg.mode == 'realtime' and self.sim_time:
            # Timers of the events executor do not follow sim time: /clock drives the steps.
            self.sub_clock = node.create_subscription(ClockMsg, c.CLOCK.name, self._on_clock,
                                                      topic_qos(c.CLOCK))
        self.log.info(self.loop.start_line(self.sim_time))

    # -- outputs of the loop -------------------------------------------------------------
    def _send(self, command, label):
        self._cmd.data = command
        self._cmd.layout.dim[0].label = label
        self.pub_cmd.publish(self._cmd)

    def _learned(self, reward, distance):
        # Nobody listening (as in `btac graph`): skip building and sending these two.
        if self.pub_reward.get_subscription_count():
            self._reward_msg.data = float(reward)
            self.pub_reward.publish(self._reward_msg)
        if self.pub_distance.get_subscription_count():
            self._distance_msg.data = distance
            self.pub_distance.publish(self._distance_msg)
        if self.pub_step.get_subscription_count():
            self._step_msg.data = step_message.pack(self.loop.step_values(reward, distance),
                                                    len(self.cfg.joints))
            self.pub_step.publish(self._step_msg)
        if self.loop.done:
            self._finish()

    def _finish(self):
        self.done = True
        if self.on_done is not None:
            self.on_done()

    @property
    def failure(self):
        """Why the learner stopped on its own (one line), or None."""
        return self.loop.failure

    def _relax(self):
        """Ask every driver relax service that is there to let the servos go limp."""
        ready = [cl for cl in self.relax_clients if cl.service_is_ready()]
        for client in ready:
            client.call_async(self._relax_request)
        if not ready:
            self.log.warning(f'e-stop: no driver offers {" or ".join(c.RELAX_SERVICES)}; '
                             'the commands stopped, the servos hold their last target')

    # -- services and parameters ---------------------------------------------------------
    def _srv_save(self, request, response):
        response.success, response.message = self.loop.save()
        return response

    def _srv_set_learning(self, request, response):
        response.success, response.message = True, self.loop.set_learning(request.data)
        self.log.info(response.message)
        return response

    def _on_set_parameters(self, params):
        """Validate live parameter changes (read-only ones never get here: rclpy refuses)."""
        from rcl_interfaces.msg import SetParametersResult
        from btac_ros.ros.params import plain
        ok, reason = self.loop.propose({p.name: plain(p.value) for p in params})
        return SetParametersResult(successful=ok, reason=reason)

    # -- sensors and clocks --------------------------------------------------------------
    def _on_joint_state(self, msg):
        self.loop.joint_state(time.monotonic(),
                              stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec),
                              msg.name, msg.position)
        if self.loop.failure is not None:
            self._finish()
            return
        if self.sub_enc is not None and self.loop.counts_in_joint_states:
            # Lockstep with the count in the joint state: one message per step, not two
            # (the simulator stops publishing wheel_encoder when nobody subscribes).
            self.node.destroy_subscription(self.sub_enc)
            self.sub_enc = None

    def _on_joy(self, msg):
        self.loop.joy_message(time.monotonic(), msg.axes, msg.buttons)

    def _on_encoder(self, msg):
        self.loop.encoder(time.monotonic(), int(msg.data), self.sim_time)

    def _on_pose(self, header, pose):
        self.loop.pose(time.monotonic(), pose_of(header, pose), self.sim_time)

    def _on_clock(self, msg):
        self.loop.clock(time.monotonic(), stamp_ns(msg.clock.sec, msg.clock.nanosec))

    def _on_tick(self):
        self.loop.tick(time.monotonic(), time.time_ns())

    def _on_watch(self):
        loop = self.loop
        if loop.done:
            return
        if not loop.ready and self.pub_cmd.get_subscription_count() >= \
                self.cfg.command_subscribers:
            self._start()
        loop.watch(time.monotonic(), self.sim_time)

    def _start(self):
        """Start stepping and sending: the command topic has matched."""
        self.loop.ready = True
        self.log.info(f'{c.COMMANDS.name}: {self.pub_cmd.get_subscription_count()} '
                      'subscription(s) matched; stepping')
        if self.cfg.mode == 'lockstep':
            self.loop.lockstep_step(time.monotonic())  # an observation may be waiting
        elif not self.sim_time:
            period_ns = self.loop.period.period_ns
            wait = (period_ns - time.time_ns() % period_ns) / NS
            self._align = self.node.create_timer(wait + TICK_OFFSET, self._start_ticks,
                                                 clock=self._system)

    def _start_ticks(self):
        """First wall-clock tick, just after a period boundary; then one per period."""
        self._align.cancel()
        self.node.create_timer(self.cfg.control_period, self._on_tick, clock=self._system)
        self._on_tick()

    # -- reports -------------------------------------------------------------------------
    def waiting(self):
        """Return what the learner waits for before it can step (the runner says so)."""
        return self.loop.waiting(self.pub_cmd.get_subscription_count())

    def exit_line(self):
        """Return the run's one closing line."""
        return self.loop.exit_line()

    # -- shutdown ------------------------------------------------------------------------
    def close(self):
        """Save the checkpoint, flush the step log, write the summary."""
        self.loop.close()


def make(node, cfg):
    """Return the learner node's shell on ``node``."""
    return LearnerNode(node, cfg)


def main(argv=None):
    argv = sys.argv if argv is None else argv
    from btac_ros.ros.runner import run_node
    return run_node(argv, NAME, LEARNER_PARAMS, LearnerConfig, make, 'learner', SUMMARY)


if __name__ == '__main__':
    sys.exit(main())

