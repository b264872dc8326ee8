"""The robot, the learner and the camera in Rerun: one logger for a live graph and a bag.

:class:`LiveView` takes messages as the ROS types have them (rclpy's, or rosbags' for a bag:
the same field names) and logs them on the timelines ``step`` (the learner's step) and
``wall_time`` to the entity paths of :mod:`btac_ros.view.paths`: the URDF under
``/robot/model`` with each joint's transform from ``joint_states`` (``UrdfTree``), the base
pose from odometry or the marker tracker, scalars per joint and for the learner, the camera
image, and WARN / ERROR lines of ``/diagnostics``. :func:`blueprint` is the default layout.
"""
import math

import numpy as np

from btac_ros.control.contract import DIAGNOSTICS, ODOM_FRAME
from btac_ros.view import step_message
from btac_ros.view import paths

BASE = 'base'  # the buffered rows of the base pose
LEVELS = {1: 'WARN', 2: 'ERROR', 3: 'ERROR'}  # diagnostic_msgs/DiagnosticStatus levels
ENCODINGS = {'rgb8': 3, 'bgr8': 3, 'mono8': 1}
CAMERA_HZ = 2.0     # at most this many camera frames a second of message time are shown
JPEG_QUALITY = 80   # ... as JPEG: a 320 x 240 frame is about 15 KB instead of 230 KB


def blueprint(joints, camera: bool):
    """Return the default layout: the 3D robot, the camera, reward and distance, the joints."""
    import rerun.blueprint as rrb
    plots = [rrb.TimeSeriesView(name='reward and distance',
                                contents=[paths.REWARD, paths.DISTANCE]),
             rrb.TimeSeriesView(name='measured and commanded', origin='/robot/joints'),
             rrb.TimeSeriesView(name='TD error, V(s) and the policy',
                                contents=[paths.TD_ERROR, paths.VALUE, '/learner/policy/**'])]
    left = [rrb.Spatial3DView(name='robot', origin='/robot', contents=[f'{paths.MODEL}/**'])]
    if camera:
        left.append(rrb.Spatial2DView(name='camera', origin=paths.CAMERA))
    left.append(rrb.TextLogView(name='WARN and ERROR', origin=DIAGNOSTICS.name))
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*left), rrb.Vertical(*plots)),
                         rrb.TimePanel(timeline=paths.STEP), collapse_panels=True)


class LiveView:
    """Log a robot's graph to Rerun recording ``rec``; ``urdf`` is the robot's URDF file.

    Rows are buffered per entity and sent as columns (``send_columns``) every ``flush_s``
    seconds of message time or ``batch`` rows, which costs a fraction of one ``log`` call a
    row; images (``CAMERA_HZ``, JPEG) and text lines go at once. Rows before the learner's
    first step are on step 0.
    """

    def __init__(self, rec, urdf, joints, *, flush_s: float = 0.1, batch: int = 256):
        from rerun.urdf import UrdfTree
        self.rec = rec
        self.joints = tuple(joints)
        tree = UrdfTree.from_file_path(str(urdf), entity_path_prefix=paths.MODEL)
        self._tree = {j.name: j for j in tree.joints()}
        missing = [j for j in self.joints if j not in self._tree]
        if missing:
            raise ValueError(f'{urdf} has no joint {", ".join(missing)}')
        self.root = tree.root_link().name
        rec.log_file_from_path(str(urdf), entity_path_prefix=paths.MODEL, static=True)
        rec.send_blueprint(blueprint(self.joints, camera=False))
        self.camera = False  # the layout gets its camera view with the first image
        self.step = 0
        self.logged = 0
        self.flush_s, self.batch = flush_s, batch
        self._rows = {}  # path -> (kind, steps, walls, values)
        self._flushed = None
        self._pending = 0
        self._last_image = None

    def _add(self, path, kind, wall, value):
        rows = self._rows.get(path)
        if rows is None:
            rows = self._rows[path] = (kind, [], [], [])
        rows[1].append(self.step)
        rows[2].append(wall)
        rows[3].append(value)
        self._pending += 1

    def _done(self, wall):
        self.logged += 1
        if self._flushed is None:
            self._flushed = wall
        if self._pending >= self.batch or wall - self._flushed >= self.flush_s:
            self.flush()
            self._flushed = wall

    def flush(self) -> None:
        """Send every buffered row."""
        import rerun as rr
        for path, (kind, steps, walls, values) in self._rows.items():
            if not steps:
                continue
            times = [rr.TimeColumn(paths.STEP, sequence=steps),
                     rr.TimeColumn(paths.WALL, timestamp=walls)]
            if kind == 'scalar':
                columns = rr.Scalars.columns(scalars=values)
            elif kind == BASE:
                columns = rr.Transform3D.columns(
                    translation=[v[0] for v in values], quaternion=[v[1] for v in values],
                    parent_frame=[ODOM_FRAME] * len(values),
                    child_frame=[self.root] * len(values))
            else:  # a joint's angles: its URDF transforms
                columns = self._tree[kind].compute_transform_columns(values, clamp=False)
            self.rec.send_columns(path, indexes=times, columns=columns)
            steps.clear()
            walls.clear()
            values.clear()
        self._pending = 0

    def close(self) -> None:
        """Send what is buffered and flush the recording's sinks."""
        self.flush()
        self.rec.flush()

    def _now(self, wall):
        self.rec.set_time(paths.WALL, timestamp=wall)
        self.rec.set_time(paths.STEP, sequence=self.step)

    def measured_joints(self, wall: float, msg) -> None:
        """Measured angles as scalars, and each URDF joint's transform."""
        for name, q in zip(msg.name, msg.position):
            if name in self.joints and math.isfinite(q):
                self._add(paths.measured(name), 'scalar', wall, float(q))
                self._add(paths.joint_transform(name), name, wall, float(q))
        self._done(wall)

    def commands(self, wall: float, msg) -> None:
        """Log the learner's targets, per joint."""
        for name, q in zip(self.joints, msg.data):
            self._add(paths.commanded(name), 'scalar', wall, float(q))
        self._done(wall)

    def learner_step(self, wall: float, msg) -> None:
        """One ``learner/step``: the step timeline, reward, TD error, V(s), distance, policy."""
        values = step_message.unpack([(d.label, d.size) for d in msg.layout.dim], msg.data)
        self.step = int(values['step'])
        for path, name in ((paths.REWARD, 'reward'), (paths.TD_ERROR, 'td_error'),
                           (paths.VALUE, 'value'), (paths.DISTANCE, 'distance_cm')):
            self._add(path, 'scalar', wall, values[name])
        for name, p in zip(self.joints, values['policy']):
            self._add(paths.policy(name), 'scalar', wall, p)
        if 'measured' in values:
            for name, q, target in zip(self.joints, values['measured'], values['commanded']):
                self._add(paths.measured(name), 'scalar', wall, q)
                self._add(paths.joint_transform(name), name, wall, q)
                self._add(paths.commanded(name), 'scalar', wall, target)
        self._done(wall)

    def base_pose(self, wall: float, pose) -> None:
        """Log the base pose (a geometry_msgs/Pose: odometry's or the marker tracker's)."""
        p, q = pose.position, pose.orientation
        self._add(paths.base_pose(), BASE, wall, ([p.x, p.y, p.z], [q.x, q.y, q.z, q.w]))
        self._done(wall)

    def image(self, wall: float, msg) -> None:
        """Log a sensor_msgs/Image (rgb8, bgr8 or mono8); ValueError for anything else."""
        import rerun as rr
        channels = ENCODINGS.get(msg.encoding)
        if channels is None or msg.step != msg.width * channels or \
                len(msg.data) != msg.height * msg.step:
            raise ValueError(f'an image of {msg.width}x{msg.height} {msg.encoding!r}, '
                             f'{len(msg.data)} bytes')
        pixels = np.frombuffer(bytes(msg.data), dtype=np.uint8).reshape(
            msg.height, msg.width, channels)
        if msg.encoding == 'bgr8':
            pixels = pixels[:, :, ::-1]
        if not self.camera:
            self.camera = True
            self.rec.send_blueprint(blueprint(self.joints, camera=True))
        if self._last_image is not None and wall - self._last_image < 1.0 / CAMERA_HZ:
            return
        self._last_image = wall
        self._now(wall)
        image = rr.Image(pixels[:, :, 0] if channels == 1 else np.ascontiguousarray(pixels))
        self.rec.log(paths.CAMERA, image.compress(jpeg_quality=JPEG_QUALITY))
        self._done(wall)

    def statuses(self, wall: float, msg) -> None:
        """Log WARN and ERROR statuses of a DiagnosticArray as text lines, per node."""
        import rerun as rr
        self._now(wall)
        for status in msg.status:
            level = status.level[0] if isinstance(status.level, bytes) else int(status.level)
            if level in LEVELS:
                self.rec.log(paths.diagnostics(status.name),
                             rr.TextLog(status.message, level=LEVELS[level]))
        self._done(wall)
