"""Simulator node: a PyBullet crawler (any robot of ``btac_ros.robots``) behind the topic contract.

Publishes ``joint_states`` (rad, the robot's N joints), ``wheel_encoder`` (cumulative pulses
wrapped to ``encoder_bits``), ``odom`` (the body's true pose and twist, frame ``odom``, child
``base_link``, stamped as the joint state; only while someone subscribes), ``/clock``
(lockstep) and ``/diagnostics``; subscribes ``forward_position_controller/commands`` (N
target angles in the robot's joint order). Services ``~/reset`` and ``~/relax``. ``bus``
(a vendor's name, realtime): the servos on a serial bus on a pty and the wheel as a serial
counter instead, for ``servo_driver`` (:mod:`btac_ros.control.sim_bus`).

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
from btac_ros.control.simulator_config import check_start_index, SIMULATOR_PARAMS, \
    SimulatorConfig
from btac_ros.control.encoder import wrap_count
from btac_ros.control.clocking import Pacer
from btac_ros.control.lockstep import CommandGate, parse_tag, WHEEL_JOINT
from btac_ros.control.run_stats import StepCpu
from btac_ros.robots.models import label, model
from btac_ros.ros.messages import fill_odometry

NAME = c.SIMULATOR_NODE
THROTTLE = 5.0
COUNTERS = (inputs.WRONG_LENGTH, inputs.NON_FINITE, inputs.OUT_OF_LIMITS, 'ignored_commands',
            'republished', 'resets', 'relaxes')


class SimulatorNode:
    """The simulator: a thin ROS shell around btac_ros.robots.crawler.CrawlerSim."""

    def __init__(self, node, cfg):
        from rclpy.clock import Clock, ClockType
        from rosgraph_msgs.msg import Clock as ClockMsg
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray, Int32
        from std_srvs.srv import Trigger
        from btac_ros.robots.crawler import CrawlerSim
        from btac_ros.ros.diagnostics import DiagnosticsPublisher
        from btac_ros.ros.qos import RELIABLE_QOS, topic_qos

        self.node = node
        self.cfg = cfg
        self.log = node.get_logger()
        self.done = False
        self.sim = CrawlerSim(cfg.robot, control_period=cfg.control_period,
                              physics_hz=cfg.physics_hz, servo=cfg.servo, seed=cfg.seed,
                              variant=cfg.variant, variant_scale=cfg.variant_scale)
        self.low, self.high = self.sim.joint_limits
        self.counters = Counters(COUNTERS)
        self.gate = CommandGate()
        self.cpu = StepCpu()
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
                                                    self._on_command, topic_qos(c.COMMANDS))
            # On a bus, servo_driver owns the robot's endpoints and services.
            node.create_service(Trigger, c.RESET.name, self._srv_reset)
            node.create_service(Trigger, c.RELAX.name, self._srv_relax)
        self.start_index = cfg.start_index
        self.camera = self.bus = None
        if cfg.bus:
            from btac_ros.control.sim_bus import SimBus
            self.bus = SimBus(self.sim, cfg.bus, cfg.bus_port, cfg.encoder_port)
            self.log.info(self.bus.describe())
        if cfg.camera:
            from btac_ros.ros.sim_camera import SimCamera
            self.camera = SimCamera(node, self.sim, cfg)
        from btac_ros.ros.params import on_live_parameter
        # start_index, the only live parameter: taken at the next reset.
        on_live_parameter(node, 'start_index',
                          lambda v: check_start_index(v, model(cfg.robot)),
                          lambda v: setattr(self, 'start_index', v))
        self.diagnostics = DiagnosticsPublisher(node, NAME, self.status)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if cfg.mode == 'lockstep':
            self.pub_clock = node.create_publisher(ClockMsg, c.CLOCK.name, RELIABLE_QOS)
            node.create_timer(cfg.idle_republish / 2, self._on_idle, clock=steady)
            self._last_pub = 0.0
            self._publish()
        else:
            self.pacer = Pacer(cfg.physics_hz)
            node.create_timer(1.0 / cfg.publish_rate, self._on_realtime, clock=steady)
        self.log.info(f'robot {label(cfg.robot)} ({len(self.sim.joint_names)} joints '
                      f'{list(self.sim.joint_names)}), {cfg.mode}, control period '
                      f'{cfg.control_period} s, variant {cfg.variant}'
                      + (f' (ranges x {cfg.variant_scale:g})' if cfg.variant_scale != 1 else ''))

    # -- publishing ----------------------------------------------------------------------
    def _publish(self):
        """Publish joint states, encoder and (lockstep) /clock of the current state."""
        if self.cfg.mode == 'lockstep':
            ns = round(self.sim.sim_time * 1e9)
            sec, nanosec = divmod(ns, 1_000_000_000)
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
        self.pub_odom.publish(fill_odometry(self._odom, self._js.header.stamp,
                                            *self.sim.odometry()))

    def _on_idle(self):
        if time.monotonic() - self._last_pub >= self.cfg.idle_republish:
            # Nobody answered: publish the latest observation again (late or lost learner).
            self.counters.add('republished')
            self._publish()

    def _on_realtime(self):
        n = self.pacer.due()
        if n:
            self.sim.advance(n)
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
        self.cpu.step()
        self._publish()

    def _srv_reset(self, request, response):
        self.sim.reset(start_index=self.start_index or None)
        self.counters.add('resets')
        if self.cfg.mode == 'realtime':
            self.pacer.restart()
        self._publish()
        response.success, response.message = True, 'reset: simulated time and encoder at zero'
        return response

    def _srv_relax(self, request, response):
        self.sim.relax()
        self.counters.add('relaxes')
        self.log.warning('relaxed: the motors are limp until the next command')
        response.success, response.message = True, 'motors limp until the next command'
        return response

    steps = property(lambda self: self.cpu.steps, doc='The commands stepped so far.')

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
        if self.cpu.line():
            self.log.info(self.cpu.line())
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
