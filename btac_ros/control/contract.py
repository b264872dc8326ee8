"""The driver contract, once: every topic and service name, message type, QoS and width.

Every node, the recorder, ``btac check-driver`` and the benchmarks take these names from
here; ``test/test_contract.py`` fails when a topic string is typed in anywhere else.
Relative names resolve in the node's namespace (a robot in ``/robot1`` has
``/robot1/joint_states``); ``~/`` names are private to the node. QoS profiles are plain
data here (ROS-free); :mod:`btac_ros.ros.qos` builds the rclpy profiles from them.
See docs/driver_contract.md for what a driver must keep.
"""
from dataclasses import dataclass
from typing import List, Tuple

from btac_ros.core import settings


@dataclass(frozen=True)
class Qos:
    """A QoS profile as plain data: keep-last ``depth``, reliable or best effort, volatile."""

    name: str
    reliable: bool
    depth: int


# Sensor streams (rclpy's qos_profile_sensor_data): a best-effort reader matches reliable and
# best-effort writers alike.
SENSOR = Qos('sensor', reliable=False, depth=5)
# Commands, the simulator's lockstep observations, services' companions: reliable, short.
RELIABLE = Qos('reliable', reliable=True, depth=10)
# A realtime learner's /clock reader: best effort (matches any clock), a few deep, since
# each message may start a step.
CLOCK_READER = Qos('clock reader', reliable=False, depth=10)
# /diagnostics and the learner's per-step values: the ROS default profile.
DEFAULT = Qos('default', reliable=True, depth=10)
# What only a viewer reads: best effort, so it never holds up the learner.
BEST_EFFORT = Qos('best effort', reliable=False, depth=10)
# The viewer's reader: best effort (the learner never waits for it), deep enough to take a
# lockstep burst while it logs.
VIEWER_READER = Qos('viewer reader', reliable=False, depth=1000)


@dataclass(frozen=True)
class Topic:
    """One topic of the contract: name, interface type and its reader's QoS."""

    name: str
    type: str
    qos: Qos

    def absolute(self, node: str = 'learner') -> str:
        """Return the name as it resolves for ``node`` in the root namespace."""
        if self.name.startswith('~/'):
            return f'/{node}/{self.name[2:]}'
        return self.name if self.name.startswith('/') else f'/{self.name}'


JOINT_STATES = Topic('joint_states', 'sensor_msgs/msg/JointState', SENSOR)
WHEEL_ENCODER = Topic('wheel_encoder', 'std_msgs/msg/Int32', SENSOR)
COMMANDS = Topic('forward_position_controller/commands', 'std_msgs/msg/Float64MultiArray',
                 RELIABLE)
CLOCK = Topic('/clock', 'rosgraph_msgs/msg/Clock', CLOCK_READER)
DIAGNOSTICS = Topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', DEFAULT)
REWARD = Topic('~/reward', 'std_msgs/msg/Float64', DEFAULT)         # the learner's, per step
DISTANCE = Topic('~/distance', 'std_msgs/msg/Float64', DEFAULT)     # metres since the start
# One learning step for a viewer (control.step_message): labelled Float64MultiArray.
LEARNER_STEP = Topic('~/step', 'std_msgs/msg/Float64MultiArray', BEST_EFFORT)
# Progress without a measuring wheel (control.progress): odometry or a pose, stamped.
ODOM = Topic('odom', 'nav_msgs/msg/Odometry', SENSOR)
POSE = Topic('pose', 'geometry_msgs/msg/PoseStamped', SENSOR)
ODOM_FRAME, BASE_FRAME = 'odom', 'base_link'   # the simulator's odometry frames
# A camera over the floor (the simulator's, or a real one) and the marker tracker's frame.
CAMERA_IMAGE = Topic('camera/image_raw', 'sensor_msgs/msg/Image', SENSOR)
CAMERA_INFO = Topic('camera/camera_info', 'sensor_msgs/msg/CameraInfo', SENSOR)
FLOOR_FRAME = 'floor'
TRACKER_NODE = 'marker_tracker'

# A person's gamepad (control.joy): the joy package's topic, reliable as joy_node's.
JOY = Topic('joy', 'sensor_msgs/msg/Joy', RELIABLE)
JOY_FRAME = 'joy'  # joy_node's header.frame_id

# What a bag records by default (control.bag): the robot's side, /clock, /diagnostics and
# the learner's per-step values.
BAG_TOPICS = (JOINT_STATES, WHEEL_ENCODER, COMMANDS, CLOCK, DIAGNOSTICS, REWARD, DISTANCE)

# The robot's side: what a driver (or the simulator) publishes and subscribes.
SENSOR_TOPICS = (JOINT_STATES, WHEEL_ENCODER)
LEARNER_TOPICS = (COMMANDS, REWARD, DISTANCE)

@dataclass(frozen=True)
class Service:
    """One service of the contract: name (``~/`` = private to the node) and interface type."""

    name: str
    type: str

    def on(self, node: str) -> str:
        """Return the service's name on another ``node`` (relative: in the caller's namespace)."""
        return f'{node}/{self.name[2:]}' if self.name.startswith('~/') else self.name


# Services: the learner's, the simulator's reset, the drivers' relax, and the standard ones
# of rclpy (parameters) and of a managed node (servo_driver's lifecycle).
SAVE_CHECKPOINT = Service('~/save_checkpoint', 'std_srvs/srv/Trigger')
SET_LEARNING = Service('~/set_learning', 'std_srvs/srv/SetBool')  # false: learning paused
RESET = Service('~/reset', 'std_srvs/srv/Trigger')  # simulated time and encoder back to zero
RELAX = Service('~/relax', 'std_srvs/srv/Trigger')  # the servos limp until a command
SET_PARAMETERS = Service('~/set_parameters', 'rcl_interfaces/srv/SetParameters')
GET_STATE = Service('~/get_state', 'lifecycle_msgs/srv/GetState')
CHANGE_STATE = Service('~/change_state', 'lifecycle_msgs/srv/ChangeState')

LEARNER_NODE = 'learner'
SIMULATOR_NODE = 'simulator'
SERVO_DRIVER_NODE = 'servo_driver'
RECORDER_NODE = 'recorder'
GAMEPAD_NODE = 'gamepad'
VIEWER_NODE = 'viewer'
NODES = (LEARNER_NODE, SIMULATOR_NODE, SERVO_DRIVER_NODE, TRACKER_NODE, RECORDER_NODE,
         GAMEPAD_NODE, VIEWER_NODE)
"""The package's nodes: the sections a parameters file may hold (control.params_file)."""

def resolve(topic: Topic, namespace: str = '', node: str = LEARNER_NODE) -> str:
    """Return the absolute name of ``topic`` in ``namespace`` (``~/`` names: ``node``'s)."""
    name = topic.absolute(node)
    ns = namespace.strip('/')
    return name if topic.name.startswith('/') or not ns else f'/{ns}{name}'


# What the viewer reads (btac_ros.view), and which of its views each one feeds.
VIEWER_TOPICS = ((JOINT_STATES, 'measured_joints'), (COMMANDS, 'commands'),
                 (LEARNER_STEP, 'learner_step'), (ODOM, 'odometry'), (POSE, 'tracked_pose'),
                 (CAMERA_IMAGE, 'image'), (DIAGNOSTICS, 'statuses'))


def viewer_topics(namespace: str = '') -> List[Tuple[str, str, str]]:
    """Return [(absolute topic, message type, view method)] of the viewer in ``namespace``."""
    return [(resolve(t, namespace), t.type, method) for t, method in VIEWER_TOPICS]


# The drivers' relax services the learner calls on an e-stop (relative: in its namespace).
RELAX_SERVICES = tuple(RELAX.on(node) for node in (SERVO_DRIVER_NODE, SIMULATOR_NODE))

# Clocks and sizes.
MODES = ('lockstep', 'realtime')
MAX_JOINTS = settings.MAX_JOINTS
ENCODER_BITS = (16, 32, 64)   # counter widths a learner unwraps
WHEEL_ENCODER_BITS = 32       # std_msgs/Int32: what a driver publishes
