"""PyBullet simulation of the crawling robots: the paper's A and B (sec. 5, Fig. 13) and C.

``CrawlerSim`` loads a robot of :mod:`btac_ros.robots.models` (Robot A: a box body with a
two-link arm; Robot B: two boxes joined by a bend and a twist joint; Robot C: a quadruped with
8 servos; or any robot file's URDF, :mod:`btac_ros.robots.robot_file`), drives its N joints as
hobby servos (:mod:`btac_ros.robots.servo_model`) and counts the pulses of the 3 cm measuring wheel
(:mod:`btac_ros.robots.wheel`). One physics client per instance, DIRECT by default
(``gui=True`` opens a window for a person to watch).
"""
import contextlib
import dataclasses
import math
import os
import pathlib
import tempfile
import time

import numpy as np

from btac_ros.robots.models import check_robot, model, ROBOTS
from btac_ros.robots.servo_model import ServoConfig
from btac_ros.robots.variants import draw_variant, variant_urdf
from btac_ros.robots.wheel import MeasuringWheel

__all__ = ['ServoConfig', 'CrawlerSim', 'ROBOTS', 'default_servo', 'default_urdf']

FLOOR_FRICTION = 1.0  # Bullet multiplies the two bodies' frictions: the link's value counts.
SETTLE_TIME = 0.5  # s of physics after reset so the robot rests on the floor at time 0
# Solver settings: pyramid friction and 10 iterations cost about a third of PyBullet's
# defaults (cone friction, 50 iterations); contacts still penetrate the floor < 1 mm
# (measured over gait and random runs of both robots).
SOLVER_ITERATIONS = 10
CONE_FRICTION = 0
# The wheel integrates the base's motion every 8 physics steps (6 times per 0.2 s period);
# the heading turns little in 33 ms, so this is as good as every step and cheaper.
# One stepSimulation call runs these 8 steps (PyBullet's numSubSteps), which saves 7 of 8
# Python-to-server round trips; each internal step is still 1 / physics_hz.
WHEEL_SUBSTEPS = 8


def default_servo(robot):
    """Return the default :class:`ServoConfig` of ``robot`` (a name or a robot file)."""
    return model(robot).servo


def default_urdf(robot):
    """Return the path of the URDF file PyBullet loads for ``robot`` (a name or a robot file)."""
    return model(robot).urdf


@contextlib.contextmanager
def _quiet_stderr():
    """Silence fd 2 (pybullet prints its banner from C, past sys.stderr)."""
    try:
        saved = os.dup(2)
    except OSError:
        yield
        return
    try:
        with open(os.devnull, 'w') as null:
            os.dup2(null.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


with _quiet_stderr():
    import pybullet as pb


class CrawlerSim:
    """One simulated crawler: PyBullet physics, N hobby servos, a measuring wheel.

    Parameters
    ----------
    robot : str, path or RobotModel
        Robot A (two-link arm), Robot B (bend + twist body), Robot C (quadruped, 8 joints)
        (:data:`ROBOTS`), or a robot file (:func:`btac_ros.robots.models.model`).
    control_period : float
        Length of one control step in s (paper: about 0.2 s).
    physics_hz : float or None
        Physics rate; ``control_period * physics_hz`` must be a whole number of substeps.
        None takes the robot's default (``RobotModel.physics_hz``: 240 Hz for A and B,
        120 Hz for C).
    servo : ServoConfig or None
        Servo settings; None takes the robot's default (:func:`default_servo`).
    seed : int
        Seed of the start pose drawn at each :meth:`reset` without a seed.
    gui : bool
        Open a PyBullet GUI window instead of DIRECT mode; the simulation then runs in real
        time so a person can watch.
    urdf_path : path or None
        Robot model; None takes the shipped ``robot_<robot>.urdf``. It must have the
        robot's joints (:attr:`joint_names`).
    variant : int
        Randomized robot (:mod:`btac_ros.robots.variants`): 0 is the robot as built; any other
        seed scales friction, masses, servo speed and lengths, adds a servo lag and joint
        offsets.
    variant_scale : float
        K != 1 widens every range of a held-out variant K times (out of distribution).

    """

    def __init__(self, robot='a', *, control_period=0.2, physics_hz=None, servo=None, seed=0,
                 gui=False, urdf_path=None, variant=0, variant_scale=1.0):
        self.robot = check_robot(robot)
        self.model = model(robot)
        if physics_hz is None:
            physics_hz = self.model.physics_hz
        for name, value in (('control_period', control_period), ('physics_hz', physics_hz)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a finite number > 0, got {value!r}')
        n_sub = control_period * physics_hz
        if abs(n_sub - round(n_sub)) > 1e-6 or round(n_sub) < 1:
            raise ValueError(
                f'control_period * physics_hz must be a whole number >= 1, got {n_sub}')
        if servo is None:
            servo = default_servo(robot)
        if not isinstance(servo, ServoConfig):
            raise ValueError(f'servo must be a ServoConfig or None, got {type(servo).__name__}')
        if servo.n_joints != self.model.n_joints:
            raise ValueError(f'servo has {servo.n_joints} joint range(s); robot {robot} has '
                             f'{self.model.n_joints} joints')
        path = pathlib.Path(urdf_path) if urdf_path is not None else default_urdf(robot)
        if not path.is_file():
            raise FileNotFoundError(f'URDF file not found: {path}')
        self.variant = draw_variant(variant, path, servo.n_joints, variant_scale)
        if self.variant.speed != 1.0:
            servo = dataclasses.replace(servo, max_speed=servo.max_speed * self.variant.speed)
        self.control_period = float(control_period)
        self.physics_hz = float(physics_hz)
        self.substeps_per_period = int(round(n_sub))
        self.servo = servo
        self.urdf_path = path
        self._load_path = path
        self._offsets = np.array(self.variant.offsets or (0.0,) * servo.n_joints)
        self._lag_steps = int(round(self.variant.lag * self.physics_hz))
        self._pending = None  # targets still inside the servo lag, and the steps left
        self._lag_left = 0
        self.limp = False  # relaxed (an e-stop) until the next set_targets
        self.wheel = MeasuringWheel()
        self._rng = np.random.default_rng(seed)
        self.gui = bool(gui)
        self._flags = pb.URDF_USE_INERTIA_FROM_FILE | (
            pb.URDF_USE_SELF_COLLISION | pb.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
            if self.model.self_collision else 0)
        self._wall0 = None
        self._angles = servo.position_angles()
        self._rows = np.arange(servo.n_joints)
        self._targets = self._angles[:, 0].copy()
        with _quiet_stderr():
            self._cid = pb.connect(pb.GUI if gui else pb.DIRECT)
        if self._cid < 0:
            raise RuntimeError('could not connect to a PyBullet physics server')
        self._body = None
        self.world = 0
        try:
            if not self.variant.identity:
                fd, name = tempfile.mkstemp(prefix=f'robot_{self.model.name}_v{variant}.',
                                            suffix='.urdf')
                with os.fdopen(fd, 'w') as f:
                    f.write(variant_urdf(path, self.variant))
                self._load_path = pathlib.Path(name)
            self._build_world()
            self._check_model()
        except Exception:
            self.close()
            raise
        self.sim_time = 0.0
        self._index = np.zeros(self.model.n_joints, dtype=np.int64)
        self.reset()

    # -- model --------------------------------------------------------------------------
    def _build_world(self):
        """Reload the floor and the robot from scratch (PyBullet state fully reset)."""
        cid = self._cid
        pb.resetSimulation(physicsClientId=cid)
        self._body = None
        self.world += 1  # a camera rebuilds its markers when the world is rebuilt
        pb.setGravity(0, 0, -9.81, physicsClientId=cid)
        pb.setPhysicsEngineParameter(numSolverIterations=SOLVER_ITERATIONS,
                                     enableConeFriction=CONE_FRICTION, physicsClientId=cid)
        if self.model.contact_erp is not None:
            pb.setPhysicsEngineParameter(contactERP=self.model.contact_erp, physicsClientId=cid)
        self._chunk = None
        self._set_chunk(WHEEL_SUBSTEPS)
        plane = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=cid)
        # The floor as a static rigid body, not a zero-link multibody: same contacts, about
        # 10 % less solver work per step (identical trajectories, measured).
        self._floor = pb.createMultiBody(0, plane, useMaximalCoordinates=True,
                                         physicsClientId=cid)
        pb.changeDynamics(self._floor, -1, lateralFriction=FLOOR_FRICTION * self.variant.friction,
                          physicsClientId=cid)
        try:
            with _quiet_stderr():
                self._body = pb.loadURDF(str(self._load_path), [0, 0, 0.2],
                                         flags=self._flags, physicsClientId=cid)
        except pb.error as exc:
            raise ValueError(f'cannot load URDF {self.urdf_path}: {exc}') from None
        names = {}
        for j in range(pb.getNumJoints(self._body, physicsClientId=cid)):
            info = pb.getJointInfo(self._body, j, physicsClientId=cid)
            names[info[1].decode()] = (j, info[8], info[9])
            # Turn off PyBullet's default velocity motors (they act as joint friction).
            pb.setJointMotorControl2(self._body, j, pb.VELOCITY_CONTROL, force=0,
                                     physicsClientId=cid)
        wanted = self.model.joint_names
        missing = [n for n in wanted if n not in names]
        if missing:
            raise ValueError(f'URDF {self.urdf_path} lacks joint(s) {missing}')
        self._joints = [names[n][0] for n in wanted]
        self._urdf_limits = (np.array([names[n][1] for n in wanted]),
                             np.array([names[n][2] for n in wanted]))

    def _check_model(self):
        low, high = self._urdf_limits
        s_low, s_high = np.asarray(self.servo.low), np.asarray(self.servo.high)
        if np.any(s_low < low - 1e-9) or np.any(s_high > high + 1e-9):
            raise ValueError(
                f'servo range [{self.servo.low}, {self.servo.high}] exceeds the URDF joint '
                f'limits [{tuple(low)}, {tuple(high)}] of {self.urdf_path}')

    # -- contract API -------------------------------------------------------------------
    @property
    def joint_names(self):
        """Return the URDF names of the N servo joints (tuple of str, the robot's order)."""
        return self.model.joint_names

    @property
    def n_joints(self):
        """Return the number of servo joints N."""
        return self.model.n_joints

    @property
    def joint_limits(self):
        """Return (low float64[N], high float64[N]): the servo range in rad."""
        return np.array(self.servo.low), np.array(self.servo.high)

    @property
    def position_angles(self):
        """Return the target angles, float64[N, positions] (rad)."""
        return self._angles.copy()

    def index_angles(self, index):
        """Return the target angles, float64[N], of the N joint indices ``index``."""
        return self._angles[self._rows, index]

    @property
    def start_index(self):
        """Return the joint indices (int64[N]) of the start pose of the last reset."""
        return self._index.copy()

    def reset(self, seed=None, start_index=None):
        """Put the robot at the start pose, at rest on the floor, wheel and clock at zero.

        The start pose is the N joint indices ``start_index`` or, if None, drawn uniformly
        (each joint independently) with the generator (re-seeded by ``seed`` when given). The
        world is rebuilt from the URDF each time, so runs with the same seed are identical.
        """
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        if start_index is None:
            index = self._rng.integers(0, self.servo.positions, size=self.n_joints)
        else:
            index = np.asarray(start_index)
            self.servo.index_to_angle(index)  # validates
        self._index = np.asarray(index, dtype=np.int64)
        self._build_world()
        cid, body = self._cid, self._body
        start = self.index_angles(self._index)
        self._pending = None
        self.limp = False
        for j, q in zip(self._joints, start + self._offsets):
            pb.resetJointState(body, j, q, 0.0, physicsClientId=cid)
        # Lift the body until its lowest point is 1 mm above the floor, then let it settle.
        low_z = min(pb.getAABB(body, link, physicsClientId=cid)[0][2]
                    for link in range(-1, pb.getNumJoints(body, physicsClientId=cid)))
        pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=cid)
        pb.resetBasePositionAndOrientation(body, [0, 0, pos[2] - low_z + 0.001], orn,
                                           physicsClientId=cid)
        self._targets = start.copy()
        self._command()
        self._physics(int(round(SETTLE_TIME * self.physics_hz)), roll=False)
        self.wheel.reset()
        self._last_xy, self._last_heading = self._pose2d()
        self.sim_time = 0.0
        self._wall0 = None

    def set_targets(self, angles_rad):
        """Command the servos to ``angles_rad`` (float64[N], within :attr:`joint_limits`)."""
        # Plain floats: numpy's checks on a short vector cost more than the motor commands.
        a = np.asarray(angles_rad, dtype=np.float64)
        if a.shape != (self.n_joints,):
            raise ValueError(f'angles_rad must have shape ({self.n_joints},), got {a.shape}')
        q = a.tolist()
        if not all(map(math.isfinite, q)):
            raise ValueError(f'angles_rad must be finite, got {a}')
        low, high = self.servo.low, self.servo.high
        if not all(lo - 1e-9 <= x <= hi + 1e-9 for x, lo, hi in zip(q, low, high)):
            raise ValueError(f'angles_rad {a} outside the joint limits '
                             f'[{self.servo.low}, {self.servo.high}]')
        targets = tuple(min(max(x, lo), hi) for x, lo, hi in zip(q, low, high))
        self.limp = False
        if self._lag_steps:
            self._pending, self._lag_left = targets, self._lag_steps
        else:
            self._targets = targets
            self._command()

    def advance(self, n_substeps=1):
        """Run ``n_substeps`` physics steps, rolling the wheel along the body's heading."""
        if int(n_substeps) != n_substeps or n_substeps < 0:
            raise ValueError(f'n_substeps must be an int >= 0, got {n_substeps!r}')
        n = int(n_substeps)
        if self._pending is not None:  # the servo lag: the old targets hold a while longer
            k = min(self._lag_left, n)
            self._physics(k, roll=True)
            self._lag_left -= k
            n -= k
            if not self._lag_left:
                self._targets, self._pending = self._pending, None
                self._command()
        self._physics(n, roll=True)
        self.sim_time += n_substeps / self.physics_hz
        if self.gui:
            # Real time for a person watching: wait until the wall clock catches up.
            if self._wall0 is None:
                self._wall0 = time.monotonic() - self.sim_time
            time.sleep(max(0.0, self._wall0 + self.sim_time - time.monotonic()))

    def relax(self):
        """Let the servos go limp (an e-stop): no motor holds a joint until ``set_targets``."""
        self.limp = True
        for j in self._joints:
            pb.setJointMotorControl2(self._body, j, pb.VELOCITY_CONTROL, force=0,
                                     physicsClientId=self._cid)

    def step_period(self, angles_rad):
        """Command ``angles_rad`` and run one control period; return the wheel's count."""
        self.set_targets(angles_rad)
        self.advance(self.substeps_per_period)
        return self.wheel.count

    def joint_positions(self):
        """Return the measured joint angles, float64[N] (rad), in the servos' own frame."""
        states = pb.getJointStates(self._body, self._joints, physicsClientId=self._cid)
        return np.array([s[0] for s in states]) - self._offsets

    def joint_velocities(self):
        """Return the measured joint speeds, float64[N] (rad/s)."""
        states = pb.getJointStates(self._body, self._joints, physicsClientId=self._cid)
        return np.array([s[1] for s in states])

    def encoder_count(self):
        """Return the cumulative wheel pulse count (unbounded int)."""
        return self.wheel.count

    def base_pose(self):
        """Return (position float64[3] m, quaternion float64[4] xyzw) of the base link."""
        pos, orn = pb.getBasePositionAndOrientation(self._body, physicsClientId=self._cid)
        return np.array(pos), np.array(orn)

    @property
    def floor(self):
        """Return the floor's body id."""
        return self._floor

    @property
    def client(self):
        """Return the PyBullet client id and the robot's body id (for a camera's markers)."""
        return self._cid, self._body

    def carry_to(self, x, y):
        """Carry the robot to floor point (x, y), heading and joints kept, at rest.

        As a person would lift it back into a camera's view: the wheel does not turn.
        """
        cid, body = self._cid, self._body
        pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=cid)
        pb.resetBasePositionAndOrientation(body, [x, y, pos[2]], orn, physicsClientId=cid)
        pb.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=cid)
        self._last_xy, self._last_heading = self._pose2d()

    def odometry(self):
        """Return the base's true (position m, quaternion xyzw, linear m/s, angular rad/s).

        The pose is in the world (odom) frame, the twist in the base frame (REP-105).
        """
        pos, orn = pb.getBasePositionAndOrientation(self._body, physicsClientId=self._cid)
        linear, angular = pb.getBaseVelocity(self._body, physicsClientId=self._cid)
        rotation = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)  # base -> world
        return (np.array(pos), np.array(orn), rotation.T @ np.array(linear),
                rotation.T @ np.array(angular))

    def camera_image(self, *, width=320, height=240, yaw=35.0, pitch=-25.0, distance=0.35):
        """Return an RGB image, uint8[height, width, 3], of the robot seen from the left.

        PyBullet's CPU renderer, so it works in DIRECT mode without a display.
        """
        pos, _ = self.base_pose()
        view = pb.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=[pos[0] + 0.04, pos[1], 0.02], distance=distance, yaw=yaw,
            pitch=pitch, roll=0.0, upAxisIndex=2)
        proj = pb.computeProjectionMatrixFOV(fov=50.0, aspect=width / height, nearVal=0.01,
                                             farVal=2.0)
        _, _, rgba, _, _ = pb.getCameraImage(width, height, view, proj,
                                             renderer=pb.ER_TINY_RENDERER,
                                             physicsClientId=self._cid)
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]

    def close(self):
        """Disconnect the physics client (idempotent)."""
        if getattr(self, '_cid', -1) >= 0:
            try:
                pb.disconnect(physicsClientId=self._cid)
            except Exception:  # already gone, or pybullet torn down at interpreter exit
                pass
            self._cid = -1
        if getattr(self, '_load_path', None) not in (None, getattr(self, 'urdf_path', None)):
            self._load_path.unlink(missing_ok=True)
            self._load_path = self.urdf_path

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        self.close()

    # -- internals ----------------------------------------------------------------------
    def _command(self):
        """Send the position targets to the N servo motors (speed and torque limited)."""
        # PyBullet caps a motor's impulse per internal step at force * (the time step set by
        # setTimeStep), here chunk / physics_hz: dividing by the chunk keeps the cap at
        # max_torque / physics_hz, i.e. the torque limit at max_torque (tested against one
        # stepSimulation per physics step).
        if self.limp:
            return  # relaxed: the next set_targets takes the motors back
        force = self.servo.max_torque / self._chunk
        targets = self._targets if self.variant.identity else \
            np.add(self._targets, self._offsets).tolist()
        for j, q in zip(self._joints, targets):
            pb.setJointMotorControl2(self._body, j, pb.POSITION_CONTROL, targetPosition=q,
                                     force=force, maxVelocity=self.servo.max_speed,
                                     physicsClientId=self._cid)

    def _set_chunk(self, n):
        """Make one stepSimulation call run ``n`` internal steps of 1 / physics_hz each."""
        if n != self._chunk:
            self._chunk = n
            pb.setTimeStep(n / self.physics_hz, physicsClientId=self._cid)
            pb.setPhysicsEngineParameter(numSubSteps=n, physicsClientId=self._cid)
            if self._body is not None:
                self._command()

    def _physics(self, n, roll):
        """Run ``n`` physics steps in chunks of WHEEL_SUBSTEPS, rolling the wheel after each."""
        cid = self._cid
        while n > 0:
            chunk = min(n, WHEEL_SUBSTEPS)
            self._set_chunk(chunk)
            pb.stepSimulation(physicsClientId=cid)
            n -= chunk
            if roll:
                self._roll_wheel()

    def _roll_wheel(self):
        """Roll the wheel by the base's displacement along its mean heading since last call."""
        (x0, y0), (hx0, hy0) = self._last_xy, self._last_heading
        (x1, y1), (hx1, hy1) = self._last_xy, self._last_heading = self._pose2d()
        hx, hy = hx0 + hx1, hy0 + hy1
        norm = math.hypot(hx, hy) or 1.0
        self.wheel.roll(((x1 - x0) * hx + (y1 - y0) * hy) / norm)

    def _pose2d(self):
        """Return the base's (x, y) position and unit horizontal heading (plain floats)."""
        pos, (x, y, z, w) = pb.getBasePositionAndOrientation(self._body,
                                                             physicsClientId=self._cid)
        # First column of the rotation matrix: the body's x axis in the world frame.
        hx, hy = 1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z)
        norm = math.hypot(hx, hy) or 1.0
        return (pos[0], pos[1]), (hx / norm, hy / norm)
