"""The simulated robots, once: name, URDF, servo joints, servo settings and reference gait.

``ROBOTS`` is the list of robot names every other module takes its choices from;
``model(name)`` returns the :class:`RobotModel` of one robot.

* Robot A (sec. 5, Fig. 13): a box body with a two-link arm (shoulder, elbow).
* Robot B (sec. 5, Fig. 13): two boxes joined by a bend joint and a twist joint.
* Robot C (not in the paper): a four-legged crawler with 8 servos, a hip (fore and aft) and a
  knee (foot up and down) per leg: the paper's task with an 8-d action space (sec. 6).

A gait is a cycle of joint-target index tuples, one per 0.2 s control step, held open-loop
(the servos often do not finish a move inside one step; each gait is tuned with that lag).
"""
from dataclasses import dataclass
import pathlib

from btac_ros.robots.servo_model import ServoConfig

URDF_DIR = pathlib.Path(__file__).resolve().parent / 'urdf'


@dataclass(frozen=True)
class RobotModel:
    """One simulated robot.

    Attributes
    ----------
    name : str
        'a', 'b' or 'c'.
    title : str
        One-line description.
    urdf : pathlib.Path
        The URDF file shipped in ``btac_ros/robots/urdf``.
    joint_names : tuple of str
        The URDF names of the N servo joints, in action and observation order.
    servo : ServoConfig
        Default servo settings (N joint ranges).
    gait : tuple of tuples of int
        The hand-written reference gait: one N-tuple of target indices per control step.
    physics_hz : float
        Default physics rate of the simulation in Hz.
    contact_erp : float or None
        Bullet's contact error reduction per physics step (None: Bullet's default, 0.2).
    tree_layout : str
        The learner's tree layout for this robot (``config/robot_<name>.yaml``, ``btac
        graph``): the paper's 'alternating' for A and B; 'factored' for C, where it learns
        the gait and the alternating tree does not (docs/robots.md).

    """

    name: str
    title: str
    urdf: pathlib.Path
    joint_names: tuple
    servo: ServoConfig
    gait: tuple
    physics_hz: float = 240.0
    contact_erp: float = None
    tree_layout: str = 'alternating'

    def __post_init__(self):
        n = len(self.joint_names)
        if self.servo.n_joints != n:
            raise ValueError(f'robot {self.name}: {n} joints but a servo config for '
                             f'{self.servo.n_joints}')
        for pose in self.gait:
            self.servo.index_to_angle(pose)  # validates: N ints in range

    @property
    def n_joints(self):
        """Return the number of servo joints N."""
        return len(self.joint_names)


# Robot A: joint1 = shoulder (positive = tip down), joint2 = elbow (positive = tip back).
#   (0, 0) tip up and forward -> (5, 0) press it down -> (5, 7) pull it back (drags the
#   body forward) -> (0, 7) lift it -> repeat
# Robot B: joint1 = bend (positive = middle up), joint2 = twist (3 and 4 = untwisted).
#   (2, 3) flat -> (7, 3) bend up while the nose pad grips (pulls the rear box forward)
#   -> (7, 7) twist onto a skid -> (2, 7) straighten (pushes the front box forward)
#   -> then the same with the opposite twist: (2, 4) (7, 4) (7, 0) (2, 0).
#   Alternating the twist direction cancels the yaw each half of the cycle adds.
# Robot C: joints (hip, knee) of the legs front-left, front-right, rear-left, rear-right; hip
#   + = foot forward, knee + = foot up (knee 0..3 press the foot down, 4..7 lift it).
#   A trot: each step one diagonal pair presses down and swings back (hip 1, knee 1) while
#   the other lifts and swings forward (hip 6, knee 4); the pairs swap every step.
#   Physics at 120 Hz (half the cost per step of 240 Hz) with contact ERP 0.5, which keeps
#   the pressed feet within 2.5 mm of the floor surface at that rate.
MODELS = {
    'a': RobotModel(
        'a', 'box body with a two-link arm (shoulder, elbow)', URDF_DIR / 'robot_a.urdf',
        ('joint1', 'joint2'),
        ServoConfig(low=(-0.5, -0.5), high=(0.5, 0.5), max_speed=2.5),
        ((0, 0), (5, 0), (5, 7), (0, 7))),
    'b': RobotModel(
        'b', 'two boxes joined by a bend joint and a twist joint', URDF_DIR / 'robot_b.urdf',
        ('joint1', 'joint2'),
        ServoConfig(low=(-0.2, -0.5), high=(0.8, 0.5), max_speed=2.5),
        ((2, 3), (7, 3), (7, 7), (2, 7), (2, 4), (7, 4), (7, 0), (2, 0))),
    'c': RobotModel(
        'c', 'quadruped crawler: a hip (fore and aft) and a knee (foot up) per leg',
        URDF_DIR / 'robot_c.urdf',
        ('fl_hip', 'fl_knee', 'fr_hip', 'fr_knee', 'rl_hip', 'rl_knee', 'rr_hip', 'rr_knee'),
        ServoConfig(low=(-0.5, -0.5) * 4, high=(0.5, 0.5) * 4, max_speed=2.5),
        ((1, 1, 6, 4, 6, 4, 1, 1), (6, 4, 1, 1, 1, 1, 6, 4)), physics_hz=120.0,
        contact_erp=0.5, tree_layout='factored'),
}

ROBOTS = tuple(MODELS)
"""The robot names, in order: ('a', 'b', 'c')."""


def check_robot(robot):
    """Return ``robot`` if it names a robot, else raise ValueError."""
    if robot not in MODELS:
        raise ValueError(f'robot must be one of {", ".join(map(repr, ROBOTS))}, '
                         f'got {robot!r}')
    return robot


def model(robot):
    """Return the :class:`RobotModel` of ``robot`` (ValueError for an unknown name)."""
    return MODELS[check_robot(robot)]
