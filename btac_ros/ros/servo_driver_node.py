"""servo_driver node: hobby servos (PCA9685 board or a serial bus) and a measuring wheel.

Speaks the driver contract (docs/driver_contract.md) for any number of joints (up to the
board's 16 channels; 32 on a bus). Subscribes ``forward_position_controller/commands``
(std_msgs/Float64MultiArray, rad, in ``joints`` order; reliable, volatile). Publishes at
``publish_rate``: ``joint_states`` (sensor_msgs/JointState: on a PCA9685 the commanded
angles, since a PWM servo reports none, sec. 5; on a Feetech or Dynamixel bus the measured
position, velocity and effort, and nothing while a servo is silent), ``wheel_encoder``
(std_msgs/Int32, cumulative, wrapped as a 32-bit counter), both with the sensor-data QoS;
and ``/diagnostics`` once a second. The logic is ROS-free, in :mod:`btac_ros.drivers`.
"""
import array
import sys
import time

from btac_ros.control import contract as c
from btac_ros.control.encoder import wrap_count
from btac_ros.control.driver_health import DriverHealth
from btac_ros.control.status import Status
from btac_ros.core.settings import param_table
from btac_ros.drivers import encoder_inputs
from btac_ros.control.driver_config import ServoDriverConfig
from btac_ros.drivers.bus_servos import BusServos
from btac_ros.drivers.hardware import open_board, open_i2c, open_encoder, open_servo_bus
from btac_ros.drivers.pca9685_servos import Pca9685Servos

NAME = c.SERVO_DRIVER_NODE
PARAMS = param_table(ServoDriverConfig)
THROTTLE = 5.0


class ServoDriverNode:
    """The driver: a thin ROS shell around :class:`btac_ros.drivers.pca9685_servos.Pca9685Servos`.

    A managed (lifecycle) node, as ros2_control's hardware and most ROS 2 drivers are:
    configure opens the port or board and the encoder and reads the present positions;
    activate takes the servos (goal = present, torque on) and publishes; deactivate holds or
    relaxes as ``on_timeout`` says and stops publishing; cleanup closes; shutdown, from any
    state, lets go (torque off, rest pose or full off) and closes. ``autostart`` goes through
    to active at start.
    """

    def __init__(self, node, cfg):
        from rclpy.clock import Clock, ClockType
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray, Int32
        from std_srvs.srv import Trigger
        from btac_ros.ros.diagnostics import DiagnosticsPublisher
        from btac_ros.ros.qos import topic_qos

        self.node = node
        self.cfg = cfg
        self.log = node.get_logger()
        self.done = False
        self.active = False
        self.servos = self.bus = self.encoder = self.board = None
        self.startup_error = None
        self._resets_seen = 0
        self.health = DriverHealth(cfg)
        self._js = JointState()
        self._js.name = list(cfg.joints)
        self._enc = Int32()
        self.pub_js = node.create_publisher(JointState, c.JOINT_STATES.name,
                                            topic_qos(c.JOINT_STATES))
        self.pub_enc = node.create_publisher(Int32, c.WHEEL_ENCODER.name,
                                             topic_qos(c.WHEEL_ENCODER))
        self.diagnostics = DiagnosticsPublisher(node, NAME, self.status)
        node.create_subscription(Float64MultiArray, c.COMMANDS.name, self._on_command,
                                 topic_qos(c.COMMANDS))
        node.create_service(Trigger, c.RELAX.name, self._srv_relax)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        node.create_timer(1.0 / cfg.publish_rate, self._on_tick, clock=steady)

    # -- the lifecycle's transitions (rclpy.lifecycle calls them; True = success) ----------
    def configure(self):
        """Open the servo port or board first (what a person checks first), then the encoder.

        Torque stays off: the servos are only read. An error is kept in ``startup_error``.
        """
        cfg = self.cfg
        try:
            if cfg.bus:
                self.bus = open_servo_bus(cfg)
            else:
                self.bus = open_i2c(cfg)
                self.board = open_board(cfg, self.bus)
            self.encoder = open_encoder(cfg)
            if cfg.bus:
                self.servos = BusServos(cfg, self.bus, time.monotonic())
            else:
                self.servos = Pca9685Servos(cfg, self.board, time.monotonic())
        except Exception as exc:
            self._close_hardware()
            self.startup_error = exc
            if not cfg.autostart:  # else the start-up's one line says it
                self.log.error(f'configure failed: {exc}')
            return False
        self.startup_error = None
        return True

    def activate(self):
        """Take the servos (goal = present, torque on, or the start pose) and publish."""
        self.servos.start(time.monotonic())
        self.active = True
        self.log.info(self.servos.describe())
        return True

    def deactivate(self):
        """Stop publishing and taking commands; hold or relax as ``on_timeout`` says."""
        self.active = False
        self.servos.stop()
        self.log.info(f'deactivated: servos {"relaxed" if self.servos.relaxed else "holding"}')
        return True

    def cleanup(self):
        """Close the port or board and the encoder (torque is off or held as deactivate left)."""
        self._close_hardware(let_go=False)
        return True

    def shutdown(self):
        """From any state: torque off (rest pose or full off on a board), then close."""
        self.active = False
        self.close()
        return True

    def _on_command(self, msg):
        if not self.active:
            return  # an inactive driver takes no command
        problem = self.servos.command(msg.data, time.monotonic())
        if problem is not None:
            self.log.warning(f'command {problem}: {len(msg.data)} values '
                             f'{"clamped into the range" if problem == "clamped" else "ignored"}',
                             throttle_duration_sec=THROTTLE)

    def _srv_relax(self, request, response):
        """Relax (an e-stop): torque off on a bus, PWM full off on a board, until a command."""
        if self.servos is None:
            response.success, response.message = False, 'not configured: no servos to relax'
            return response
        self.servos.relax()
        self.log.warning('relaxed on request: servos limp until the next command')
        self.diagnostics.publish()
        response.success, response.message = True, 'servos limp until the next command'
        return response

    def _on_tick(self):
        if not self.active:
            return
        if self.servos.check_timeout(time.monotonic()):
            what = 'servos relaxed' if self.cfg.on_timeout == 'relax' \
                else 'holding the targets'
            self.log.warning(f'no command for {self.cfg.command_timeout} s: {what}')
        self.encoder.poll()
        resets = self.encoder.counters.get(encoder_inputs.RESETS, 0)
        if resets > self._resets_seen:
            self._resets_seen = resets
            self.log.warning('encoder counter reset (the count went back to 0); '
                             'wheel_encoder stays cumulative')
            self.diagnostics.publish()
        self._js.header.stamp = self.node.get_clock().now().to_msg()
        if self.cfg.bus:
            if not self._read_bus():
                return  # no joint state while a servo is silent: the learner goes STALE
        else:
            self._js.position = array.array('d', self.servos.angles)
        self._enc.data = wrap_count(self.encoder.count, c.WHEEL_ENCODER_BITS)
        self.pub_js.publish(self._js)
        self.pub_enc.publish(self._enc)

    def _read_bus(self):
        silent = list(self.servos.silent)
        state = self.servos.read()
        if self.servos.silent != silent:
            if self.servos.silent:
                self.log.error(f'servo {self.servos.silent} silent after {self.cfg.retries} '
                               'retries: joint_states stopped', throttle_duration_sec=THROTTLE)
            else:
                self.log.info(f'servo {silent} answers again: joint_states resumed')
            self.diagnostics.publish()
        for i in self.servos.new_holds:
            self.log.error(f'servo {i} held, torque off: {self.servos.held[i]}')
            self.diagnostics.publish()
        if state is None:
            return False
        self._js.position = array.array('d', state[0])
        self._js.velocity = array.array('d', state[1])
        self._js.effort = array.array('d', state[2])
        return True

    def status(self):
        """Return the driver's Status for /diagnostics."""
        if not self.active:
            state = 'inactive' if self.servos is not None else 'unconfigured'
            return Status('WARN', f'{state}: not driving the servos (~/change_state)',
                          {'hardware': self.cfg.hardware})
        return self.health.status(self.servos, self.encoder)

    def waiting(self):
        """Return what the driver waits for: the first command (it holds until then)."""
        if not self.active:
            return ['~/change_state to active']
        if self.servos.commands:
            return []
        return [f'commands on {c.COMMANDS.name} '
                f'({self.node.count_publishers(c.COMMANDS.name)} publisher(s))']

    def _close_hardware(self, let_go=True):
        if self.servos is not None and let_go:
            self.servos.close()
        for part in (self.bus, self.encoder):
            if part is not None:
                part.close()
        self.servos = self.bus = self.encoder = self.board = None

    def close(self):
        """Shutdown: rest pose or full off (torque off on a bus), then release the ports."""
        if self.servos is None:
            self._close_hardware()
            return
        commands = self.servos.commands
        self._close_hardware()
        what = 'torque off' if self.cfg.bus else f'rest pose {list(self.cfg.rest_pose)}' \
            if self.cfg.rest_pose else 'full off'
        self.log.info(f'stopped after {commands} commands: servos {what}')


SUMMARY = ('Hobby-servo driver: PCA9685 board over I2C, or Feetech / Dynamixel serial-bus '
           'servos, and a measuring wheel (btac_ros).')


def make(node, cfg):
    """Return the driver node's shell on managed ``node``; autostart: through to active."""
    from btac_ros.ros.lifecycle import autostart
    shell = ServoDriverNode(node, cfg)
    node.shell = shell
    if cfg.autostart:
        autostart(node, shell)
    return shell


def main(argv=None):
    from btac_ros.ros.runner import run_node
    argv = sys.argv if argv is None else argv
    from btac_ros.ros.lifecycle import managed_node
    return run_node(argv, NAME, PARAMS, ServoDriverConfig, make, NAME, SUMMARY,
                    make_node=managed_node)


if __name__ == '__main__':
    sys.exit(main())
