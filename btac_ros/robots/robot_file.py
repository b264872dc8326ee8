"""The robot file: the one YAML description of a simulated robot (docs/your_robot.md).

::

    name: hexapod
    urdf: hexapod_description/urdf/hexapod.urdf.xacro   # .urdf, or .xacro (expanded)
    packages: {hexapod_description: hexapod_description}   # roots of package:// URIs
    joints: [l1_hip, l1_knee, ...]    # the servo joints, in command order (URDF names)
    joint_low: [-0.5, ...]            # rad; default: each joint's URDF <limit lower>
    joint_high: [0.5, ...]            # default: <limit upper>
    positions: 8
    max_speed: 2.5                    # servo rad/s; default: URDF <limit velocity>
    max_torque: 1.2                   # servo N m; default: URDF <limit effort>
    physics_hz: 240
    tree_layout: factored             # default: alternating up to 2 joints, factored above
    gait: [[1, 1, 6, 4, ...], ...]    # optional hand-written reference gait
    self_collision: false

Relative paths are taken from the robot file's folder. Two keys are optional extras: ``title``
(one line) and ``contact_erp`` (Bullet's contact error reduction, Robot C's 0.5). Robots A, B
and C ship as three robot files (``btac_ros/robots/urdf/robot_<name>.yaml``).
"""
from dataclasses import dataclass
import difflib
import math
import pathlib
import sys

from btac_ros.core.nd_tree_policy import LAYOUTS as TREE_LAYOUTS
from btac_ros.core import settings
from btac_ros.core.settings import MAX_JOINTS
from btac_ros.robots.servo_model import ServoConfig
from btac_ros.robots.urdf_file import read_urdf, SERVO_TYPES, UrdfError

# Limits that exporters write when the CAD has none: a value from the URDF is a guess.
PLACEHOLDERS = 'fusion2urdf writes effort 100 and velocity 100, the SO-101 URDF 10 and 10'
KEYS = ('name', 'title', 'urdf', 'packages', 'joints', 'joint_low', 'joint_high', 'positions',
        'max_speed', 'max_torque', 'physics_hz', 'tree_layout', 'gait', 'self_collision',
        'contact_erp')
REQUIRED = ('name', 'urdf', 'joints')


class RobotFileError(ValueError):
    """A robot file that cannot be used: one line naming the file and the field."""


@dataclass(frozen=True)
class RobotModel:
    """One simulated robot, as its robot file describes it.

    Attributes
    ----------
    name : str
        The robot's name ('a', 'b', 'c' for the shipped ones).
    title : str
        One-line description.
    urdf : pathlib.Path
        The URDF file PyBullet loads (mesh URIs resolved, xacro expanded).
    joint_names : tuple of str
        The URDF names of the N servo joints, in action and observation order.
    servo : ServoConfig
        Servo settings (N joint ranges, positions, speed, torque).
    gait : tuple of tuples of int
        The hand-written reference gait (one N-tuple of target indices per control step);
        empty: the robot has none.
    physics_hz : float
        Physics rate of the simulation in Hz.
    contact_erp : float or None
        Bullet's contact error reduction per physics step (None: Bullet's default, 0.2).
    tree_layout : str
        The learner's tree layout: the paper's 'alternating', or 'factored' (docs/robots.md).
    self_collision : bool
        Links of the robot collide with each other.
    source : pathlib.Path or None
        The robot file.

    """

    name: str
    title: str
    urdf: pathlib.Path
    joint_names: tuple
    servo: ServoConfig
    gait: tuple = ()
    physics_hz: float = 240.0
    contact_erp: float = None
    tree_layout: str = 'alternating'
    self_collision: bool = False
    source: pathlib.Path = None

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

    def learner_values(self):
        """Return the learner node's parameters for this robot (joints, limits, layout).

        The one place they are derived: ``btac robot``, ``btac pretrain``, ``btac graph``,
        the gym envs, ``config/robot_<name>.yaml`` and ``btac robot-file params``.
        """
        return {'joints': list(self.joint_names), 'positions': self.servo.positions,
                'joint_low': list(self.servo.low), 'joint_high': list(self.servo.high),
                'tree_layout': self.tree_layout}


def default_layout(n_joints):
    """Return the tree layout of a robot without one: alternating up to 2 joints, factored."""
    return 'alternating' if n_joints <= 2 else 'factored'


def _fail(path, key, message):
    raise RobotFileError(f'robot file {path}: {key}: {message}')


def _number(path, key, value, *, positive=True):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value) or (positive and value <= 0):
        _fail(path, key, f'must be a {"number > 0" if positive else "number"}, got {value!r}')
    return float(value)


def _numbers(path, key, value, n):
    if not isinstance(value, list) or len(value) != n:
        _fail(path, key, f'must be a list of {n} numbers (one per joint), got {value!r}')
    return tuple(_number(path, key, v, positive=False) for v in value)


def read_keys(path):
    """Return the mapping of robot file ``path`` (RobotFileError: missing, not YAML, a key)."""
    path = pathlib.Path(path)
    try:
        data = settings.read_yaml(path)
    except ValueError as exc:
        raise RobotFileError(f'robot file {path}: {exc}') from None
    if not isinstance(data, dict):
        raise RobotFileError(f'robot file {path}: must be a mapping of keys, got '
                             f'{type(data).__name__}')
    for key in data:
        if key not in KEYS:
            close = difflib.get_close_matches(str(key), KEYS, 1)
            hint = f"; did you mean '{close[0]}'?" if close else f' (keys: {", ".join(KEYS)})'
            _fail(path, key, f'not a robot file key{hint}')
    for key in REQUIRED:
        if key not in data:
            _fail(path, key, 'missing (required)')
    return data


def _from_urdf(path, joints, field, attr, what, warn):
    """Return one value for all joints from their URDF ``<limit attr>``, with a warning."""
    values = [getattr(j, attr) for j in joints]
    if any(v is None or v <= 0 for v in values):
        bad = next(j.name for j, v in zip(joints, values) if v is None or v <= 0)
        _fail(path, field, f"not set, and joint '{bad}' has no <limit {attr}> in the URDF: "
                           f'set {field} ({what})')
    value = min(values)
    warn(f'robot file {path}: {field} {value:g} comes from the URDF <limit {attr}> '
         f"(exporters write placeholders: {PLACEHOLDERS}); set {field} to your servo's "
         f'{what}')
    return value


def load_robot_file(path, warn=None):
    """Return the :class:`RobotModel` of robot file ``path`` (RobotFileError / UrdfError).

    ``warn`` takes each warning line (placeholder limits, links without ``<inertial>``);
    default: print it to stderr.
    """
    if warn is None:
        def warn(line):
            print(f'warning: {line}', file=sys.stderr)
    path = pathlib.Path(path).resolve()
    data = read_keys(path)
    folder = path.parent
    name = data['name']
    if not isinstance(name, str) or not name.strip():
        _fail(path, 'name', f'must be a non-empty string, got {name!r}')
    if not isinstance(data['urdf'], str):
        _fail(path, 'urdf', f'must be a path, got {data["urdf"]!r}')
    packages = data.get('packages', {})
    if not isinstance(packages, dict) or not all(isinstance(v, str) for v in packages.values()):
        _fail(path, 'packages', f'must map package names to folders, got {packages!r}')
    info = read_urdf(folder / data['urdf'], {k: folder / v for k, v in packages.items()})
    names = data['joints']
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        _fail(path, 'joints', f'must be a list of URDF joint names, got {names!r}')
    if len(names) > MAX_JOINTS:
        _fail(path, 'joints', f'{len(names)} joints: at most {MAX_JOINTS} servo joints')
    if len(set(names)) != len(names):
        _fail(path, 'joints', 'a joint is named twice')
    joints = []
    for joint_name in names:
        joint = info.joint(joint_name)
        if joint is None:
            servos = [j.name for j in info.joints if j.type in SERVO_TYPES]
            close = difflib.get_close_matches(joint_name, servos, 1)
            hint = f"; did you mean '{close[0]}'?" if close else ''
            _fail(path, 'joints', f"unknown joint '{joint_name}' (not in {info.source}){hint}")
        if joint.type not in SERVO_TYPES:
            _fail(path, 'joints', f"joint '{joint_name}' is {joint.type}: a servo joint is "
                                  'revolute or prismatic')
        joints.append(joint)
    n = len(joints)
    bounds = {}
    for key, attr in (('joint_low', 'lower'), ('joint_high', 'upper')):
        if key in data:
            bounds[key] = _numbers(path, key, data[key], n)
        else:
            bounds[key] = tuple(getattr(j, attr) or 0.0 for j in joints)
    for j, lo, hi in zip(joints, bounds['joint_low'], bounds['joint_high']):
        if not lo < hi:
            _fail(path, 'joint_low', f"joint '{j.name}': low {lo:g} is not below high {hi:g}"
                  + ('' if 'joint_low' in data else ' (URDF <limit lower upper>)'))
        if (j.lower is not None and lo < j.lower - 1e-9) or \
                (j.upper is not None and hi > j.upper + 1e-9):
            _fail(path, 'joint_low', f"joint '{j.name}': [{lo:g}, {hi:g}] exceeds the URDF "
                                     f'limits [{j.lower:g}, {j.upper:g}]')
    positions = data.get('positions', 8)
    if isinstance(positions, bool) or not isinstance(positions, int) or positions < 2:
        _fail(path, 'positions', f'must be an int >= 2, got {positions!r}')
    speed = _number(path, 'max_speed', data['max_speed']) if 'max_speed' in data else \
        _from_urdf(path, joints, 'max_speed', 'velocity', 'speed in rad/s', warn)
    torque = _number(path, 'max_torque', data['max_torque']) if 'max_torque' in data else \
        _from_urdf(path, joints, 'max_torque', 'effort', 'torque in N m', warn)
    physics_hz = _number(path, 'physics_hz', data.get('physics_hz', 240.0))
    layout = data.get('tree_layout', default_layout(n))
    if layout not in TREE_LAYOUTS:
        _fail(path, 'tree_layout', f'must be one of {", ".join(TREE_LAYOUTS)}, got {layout!r}')
    erp = data.get('contact_erp')
    if erp is not None and not 0 < _number(path, 'contact_erp', erp) <= 1:
        _fail(path, 'contact_erp', f'must lie in (0, 1], got {erp!r}')
    collide = data.get('self_collision', False)
    if not isinstance(collide, bool):
        _fail(path, 'self_collision', f'must be true or false, got {collide!r}')
    title = data.get('title', f'{name}: {n} servo joints ({info.source.name})')
    if not isinstance(title, str):
        _fail(path, 'title', f'must be a string, got {title!r}')
    servo = ServoConfig(positions=positions, low=bounds['joint_low'],
                        high=bounds['joint_high'], max_speed=speed, max_torque=torque)
    gait = data.get('gait') or []
    if not isinstance(gait, list) or not all(
            isinstance(p, list) and len(p) == n and all(
                isinstance(i, int) and not isinstance(i, bool) and 0 <= i < positions
                for i in p) for p in gait):
        _fail(path, 'gait', f'must be a list of poses, each {n} ints in 0..{positions - 1}')
    for link, mass in info.links.items():
        if mass is None:
            warn(f"URDF {info.source}: link '{link}' has no <inertial>: PyBullet gives it a "
                 'default mass and inertia')
    return RobotModel(name.strip(), title, info.path, tuple(names), servo,
                      tuple(tuple(p) for p in gait), physics_hz,
                      None if erp is None else float(erp), layout, collide, path)


__all__ = ['load_robot_file', 'RobotFileError', 'RobotModel', 'UrdfError', 'MAX_JOINTS']
