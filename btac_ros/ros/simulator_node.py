"""Simulator node: a PyBullet crawler (any robot of ``btac_ros.robots``) behind the topic contract.

Publishes ``joint_states`` (sensor_msgs/JointState, rad, the robot's N joints),
``wheel_encoder`` (std_msgs/Int32, cumulative pulses wrapped to ``encoder_bits``), ``odom``
(nav_msgs/Odometry, the body's true pose and twist, frame ``odom``, child ``base_link``,
stamped as the joint state; only while someone subscribes), ``/clock``
(lockstep) and ``/diagnostics``; subscribes ``forward_position_controller/commands``
(std_msgs/Float64MultiArray, N target angles in the order of the robot's joint names).
Service ``~/reset`` (std_srvs/Trigger). ``bus: feetech | dynamixel`` (realtime): the servos
on a serial bus on a pty and the wheel as a serial counter instead of ``joint_states`` and
``wheel_encoder``, for ``servo_driver`` (:mod:`btac_ros.control.sim_bus`).

Lockstep: each accepted command advances exactly one control period of simulated time,
then joint states (stamped with the simulated time), encoder and /clock are published, in
that order; commands tagged for an observation that is no longer the latest are ignored
(:mod:`btac_ros.control.lockstep`). Realtime: physics follows the wall clock and the
sensors are published at ``publish_rate``; commands set the servo targets at once.
"""
import array
import sys
import time

from btac_ros.control import contract as c, inputs
from btac_ros.control.status import Counters, Status
from btac_ros.control.simulator_config import SIMULATOR_PARAMS, SimulatorConfig
from btac_ros.control.encoder import wrap_count
from btac_ros.control.lockstep import CommandGate, parse_tag, WHEEL_JOINT

NAME = c.SIMULATOR_NODE
THROTTLE = 5.0
CPU_EVERY = 64  # steps between readings of the process CPU time
COUNTERS = (inputs.WRONG_LENGTH, inputs.NON_FINITE, inputs.OUT_OF_LIMITS, 'ignored_commands',
            'republished', 'resets', 'relaxes')


class SimulatorNode:
    """The simulator: a thin ROS shell around btac_ros.robots.crawler.CrawlerSim."""

    def __init__(self, node, cfg):
        import dataclasses
        from rclpy.clock import Clock, ClockType
        from rosgraph_msgs.msg import Clock as ClockMsg
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray, Int32
        from std_srvs.srv import Trigger
        from btac_ros.robots.crawler import CrawlerSim, default_servo
        from btac_ros.ros.diagnostics import DiagnosticsPublisher
        from btac_ros.ros.qos import RELIABLE_QOS

        self.node = node
        self.cfg = cfg
        self.log = node.get_logger()
        self.done = False
        servo = default_servo(cfg.robot)
        if cfg.servo_speed > 0:
            servo = dataclasses.replace(servo, max_speed=cfg.servo_speed)
        self.sim = CrawlerSim(cfg.robot, control_period=cfg.control_period,
                              physics_hz=cfg.physics_hz, servo=servo, seed=cfg.seed,
                              variant=cfg.variant)
        self.low, self.high = self.sim.joint_limits
        self.counters = Counters(COUNTERS)
        self.gate = CommandGate()
        self.steps = 0
        self.commanded = False  # a command arrived (the runner's waiting line stops)
        self._js = JointState()
        self._js.name = list(self.sim.joint_names)
        if cfg.mode == 'lockstep':
            self._js.name.append(WHEEL_JOINT)  # the encoder count, in the stamped message
        self._enc = Int32()
        self._clock = ClockMsg()
        if not cfg.bus:  # on a bus, servo_driver has these endpoints, not the simulator
            # Reliable sensor writers: in lockstep no observation may be lost.
            self.pub_js = node.create_publisher(JointState, c.JOINT_STATES.name, RELIABLE_QOS)
            self.pub_enc = node.create_publisher(Int32, c.WHEEL_ENCODER.name, RELIABLE_QOS)
            self._odom = Odometry()
            self._odom.header.frame_id, self._odom.child_frame_id = c.ODOM_FRAME, c.BASE_FRAME
            self.pub_odom = node.create_publisher(Odometry, c.ODOM.name, RELIABLE_QOS)
            self.sub_cmd = node.create_subscription(Float64MultiArray, c.COMMANDS.name,
                                                    self._on_command, RELIABLE_QOS)
            # On a bus, servo_driver owns the robot's endpoints and services.
            node.create_service(Trigger, c.RESET.name, self._srv_reset)
            node.create_service(Trigger, c.RELAX.name, self._srv_relax)
        self.start_index = cfg.start_index
        self.camera = self.bus = None
        if cfg.bus:
            from btac_ros.control.sim_bus import SimBus
            self.bus = SimBus(self.sim, cfg.bus, cfg.bus_port, cfg.encoder_port)
            low, high = self.bus.calibration()
            self.log.info(f'{cfg.bus} bus on {self.bus.bus_path} (ids {self.bus.ids}, '
                          f'{self.bus.model.name}; ticks_low {low}, ticks_high {high}), wheel '
                          f'counter on {self.bus.encoder_path}')
        if cfg.camera:
            from btac_ros.ros.sim_camera import SimCamera
            self.camera = SimCamera(node, self.sim, cfg)
        node.add_on_set_parameters_callback(self._on_set_parameters)
        self.diagnostics = DiagnosticsPublisher(node, NAME, self.status)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if cfg.mode == 'lockstep':
            self.pub_clock = node.create_publisher(ClockMsg, c.CLOCK.name, RELIABLE_QOS)
            node.create_timer(cfg.idle_republish / 2, self._on_idle, clock=steady)
            self._last_pub = 0.0
            self._publish()
        else:
            self._wall0 = time.monotonic()
            self._substeps_done = 0
            node.create_timer(1.0 / cfg.publish_rate, self._on_realtime, clock=steady)
        self.log.info(f'robot {cfg.robot} ({len(self.sim.joint_names)} joints '
                      f'{list(self.sim.joint_names)}), '
                      f'{cfg.mode}, control period {cfg.control_period} s, variant {cfg.variant}')

    # -- publishing ----------------------------------------------------------------------
    def _stamp(self):
        ns = round(self.sim.sim_time * 1e9)
        return ns, divmod(ns, 1_000_000_000)

    def _publish(self):
        """Publish joint states, encoder and (lockstep) /clock of the current state."""
        if self.cfg.mode == 'lockstep':
            ns, (sec, nanosec) = self._stamp()
            self._js.header.stamp.sec, self._js.header.stamp.nanosec = sec, nanosec
        else:
            ns = None
            self._js.header.stamp = self.node.get_clock().now().to_msg()
        self._enc.data = wrap_count(self.sim.encoder_count(), self.cfg.encoder_bits)
        positions = self.sim.joint_positions().tolist()
        if self.cfg.mode == 'lockstep':
            positions.append(float(self._enc.data))
        self._js.position = array.array('d', positions)
        self.pub_js.publish(self._js)
        if self.cfg.mode == 'realtime' or self.pub_enc.get_subscription_count():
            # Lockstep: the joint state carries the count; the Int32 only for whoever asks.
            self.pub_enc.publish(self._enc)
        if self.pub_odom.get_subscription_count():
            self._publish_odometry()
        if self.camera is not None:
            self.camera.publish(self._js.header.stamp, ns if ns is not None else
                                self.node.get_clock().now().nanoseconds)
        if self.cfg.mode == 'lockstep':
            self._clock.clock.sec, self._clock.clock.nanosec = sec, nanosec
            self.pub_clock.publish(self._clock)
            self.gate.published(ns)
            self._last_pub = time.monotonic()

    def _publish_odometry(self):
        """Publish the body's true pose and twist, stamped as the joint state."""
        msg, (p, q, v, w) = self._odom, map(list, self.sim.odometry())
        msg.header.stamp = self._js.header.stamp
        pose, twist = msg.pose.pose, msg.twist.twist
        (pose.position.x, pose.position.y, pose.position.z) = p
        (pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w) = q
        (twist.linear.x, twist.linear.y, twist.linear.z) = v
        (twist.angular.x, twist.angular.y, twist.angular.z) = w
        self.pub_odom.publish(msg)

    def _on_idle(self):
        if time.monotonic() - self._last_pub >= self.cfg.idle_republish:
            # Nobody answered: publish the latest observation again (late or lost learner).
            self.counters.add('republished')
            self._publish()

    def _on_realtime(self):
        due = int((time.monotonic() - self._wall0) * self.cfg.physics_hz)
        n = due - self._substeps_done
        if n > 0:
            # Catch up at most one second of physics if the machine stalled.
            self.sim.advance(min(n, int(self.cfg.physics_hz)))
            self._substeps_done = due
            if self.camera is not None:
                self.camera.after_step()
        if self.bus is not None:
            self.bus.sync()
        else:
            self._publish()

    # -- commands ------------------------------------------------------------------------
    def _on_command(self, msg):
        self.commanded = True
        angles, problem = inputs.command_angles(msg.data, self.low, self.high)
        if problem is not None:
            self.counters.add(problem)
            self.log.warning(f'command skipped: {problem} ({len(msg.data)} values)',
                             throttle_duration_sec=THROTTLE)
            return
        if self.cfg.mode == 'realtime':
            self.sim.set_targets(angles)
            return
        tag = parse_tag(msg.layout.dim[0].label) if msg.layout.dim else None
        if self.gate.decide(tag) == CommandGate.IGNORE:
            # A re-sent or duplicated command: never advance twice; show the latest state.
            self.counters.add('ignored_commands')
            self._publish()
            return
        self.sim.step_period(angles)
        if self.camera is not None:
            self.camera.after_step()
        self.steps += 1
        if self.steps % CPU_EVERY == 1:  # a system call: read now and then
            cpu = time.process_time()
            if self.steps == 1:
                self._cpu_first = cpu
            self._cpu_last, self._cpu_steps = cpu, self.steps - 1
        self._publish()

    def _on_set_parameters(self, params):
        """Take a new ``start_index`` (the only live parameter) for the next reset."""
        from rcl_interfaces.msg import SetParametersResult
        from btac_ros.control.simulator_config import check_start_index
        from btac_ros.core.settings import ConfigError
        from btac_ros.robots.models import model
        from btac_ros.ros.params import plain
        for p in params:
            if p.name == 'start_index':
                try:
                    self.start_index = check_start_index(plain(p.value), model(self.cfg.robot))
                except ConfigError as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _srv_reset(self, request, response):
        self.sim.reset(start_index=self.start_index or None)
        self.counters.add('resets')
        if self.cfg.mode == 'realtime':
            self._wall0 = time.monotonic()
            self._substeps_done = 0
        self._publish()
        response.success = True
        response.message = 'reset: simulated time and encoder at zero'
        return response

    def _srv_relax(self, request, response):
        self.sim.relax()
        self.counters.add('relaxes')
        self.log.warning('relaxed: the motors are limp until the next command')
        response.success, response.message = True, 'motors limp until the next command'
        return response

    def status(self):
        """Return the simulator's Status for /diagnostics."""
        level = 'WARN' if self.counters.take_new() else 'OK'
        message = 'bad commands in the last period (see counters)' if level == 'WARN' \
            else 'running'
        values = {'robot': self.cfg.robot, 'joints': len(self.sim.joint_names),
                  'mode': self.cfg.mode, 'steps': self.steps,
                  'sim_time': f'{self.sim.sim_time:.3f}', **self.counters}
        if self.camera is not None:
            values['carried_back'] = self.camera.carried
        return Status(level, message, values)

    def waiting(self):
        """Return what the simulator waits for: a learner's commands (not on a bus)."""
        if self.commanded or self.cfg.bus:
            return []
        return [f'commands on {c.COMMANDS.name} '
                f'({self.node.count_publishers(c.COMMANDS.name)} publisher(s))']

    def close(self):
        """Log the step count and CPU time spent stepping; disconnect the physics client."""
        if self.steps > CPU_EVERY:
            self.log.info(f'stepped {self.steps} commands; CPU over {self._cpu_steps} steps '
                          f'after the first: {self._cpu_last - self._cpu_first:.3f} s')
        if self.camera is not None:
            self.camera.close()
        if self.bus is not None:
            self.bus.close()
        self.sim.close()


SUMMARY = 'PyBullet crawler simulator node (btac_ros).'


def make(node, cfg):
    """Return the simulator node's shell on ``node``."""
    return SimulatorNode(node, cfg)


def main(argv=None):
    from btac_ros.ros.runner import run_node
    argv = sys.argv if argv is None else argv
    return run_node(argv, NAME, SIMULATOR_PARAMS, SimulatorConfig, make, 'simulator', SUMMARY)


if __name__ == '__main__':
    sys.exit(main())
