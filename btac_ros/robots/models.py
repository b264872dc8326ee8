"""Where every command gets its robot: a shipped name ('a', 'b', 'c') or a robot file path.

``ROBOTS`` is the list of the shipped robots' names; ``model(robot)`` returns the
:class:`~btac_ros.robots.robot_file.RobotModel` of a name, of a robot file path
(:mod:`btac_ros.robots.robot_file`) or of a model itself.

* Robot A (sec. 5, Fig. 13): a box body with a two-link arm (shoulder, elbow).
* Robot B (sec. 5, Fig. 13): two boxes joined by a bend joint and a twist joint.
* Robot C (not in the paper): a four-legged crawler with 8 servos, a hip (fore and aft) and a
  knee (foot up and down) per leg: the paper's task with an 8-d action space (sec. 6).

Each is a robot file in ``btac_ros/robots/urdf`` (``robot_<name>.yaml``), beside its URDF.
A gait is a cycle of joint-target index tuples, one per 0.2 s control step, held open-loop
(the servos often do not finish a move inside one step; each gait is tuned with that lag).
"""
import functools
import os
import pathlib

from btac_ros.robots.robot_file import load_robot_file, RobotFileError, RobotModel

URDF_DIR = pathlib.Path(__file__).resolve().parent / 'urdf'
ROBOTS = ('a', 'b', 'c')
"""The shipped robots' names, in order."""
SUFFIXES = ('.yaml', '.yml')


def robot_file(robot):
    """Return the robot file of ``robot``: a shipped name or a path (ValueError if neither)."""
    if robot in ROBOTS:
        return URDF_DIR / f'robot_{robot}.yaml'
    if isinstance(robot, (str, os.PathLike)) and pathlib.Path(robot).suffix in SUFFIXES:
        path = pathlib.Path(robot).expanduser().resolve()
        if not path.is_file():
            raise RobotFileError(f'robot file not found: {robot}')
        return path
    raise ValueError(f'robot must be one of {", ".join(map(repr, ROBOTS))} or a robot file '
                     f'(.yaml), got {robot!r}')


@functools.lru_cache(maxsize=None)
def _load(path, mtime):
    return load_robot_file(path)


def model(robot):
    """Return the :class:`RobotModel` of ``robot``: a name, a robot file path or a model.

    A file is read once per process and again when it changes (ValueError if it is bad);
    the shipped robots are read once, at import.
    """
    if isinstance(robot, RobotModel):
        return robot
    if isinstance(robot, str) and robot in _SHIPPED:  # no stat: a gait looks it up each step
        return _SHIPPED[robot]
    path = robot_file(robot)
    return _load(path, path.stat().st_mtime_ns)


def check_robot(robot):
    """Return ``robot`` if it names a robot or a usable robot file, else raise ValueError."""
    model(robot)
    return robot


def label(robot):
    """Return the name a robot is shown and tabled by: its robot file's ``name``."""
    return model(robot).name


def spec(robot):
    """Return ``robot`` as another process can take it: a name, or an absolute file path."""
    return robot if robot in ROBOTS or isinstance(robot, RobotModel) else str(robot_file(robot))


_SHIPPED = {}
MODELS = {name: model(name) for name in ROBOTS}
"""The shipped robots' models, by name."""
_SHIPPED.update(MODELS)
