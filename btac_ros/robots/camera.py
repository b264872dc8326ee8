"""A fixed camera above a marked floor area, watching an ArUco marker on the robot's back.

The simulated stand-in for a cheap camera over a real floor (docs/camera_progress.md): four
floor markers (ids ``FLOOR_IDS``) lie at the corners of ``area`` = (x0, y0, x1, y1), the
robot carries marker ``marker_id`` on its back, and PyBullet's CPU renderer draws the view of
a pinhole camera above the area's centre, set back towards -y and tilted to look at it. The
markers are visual only (no collision shape), so the physics is the same with or without the
camera. Marker images come from OpenCV's ``cv2.aruco`` (the tracker's own dictionary), each
with a one-cell white quiet zone; the floor is drawn a uniform grey so that the zone shows.

:meth:`FloorCamera.render` returns an RGB frame; :attr:`FloorCamera.K` is its camera matrix
(what ``camera_info`` carries). :meth:`FloorCamera.outside` tells when the robot has left
the area, and ``hidden=True`` renders a frame with the robot's marker out of view (the robot
in the hands of the person who carries it back).
"""
import math
import os
import tempfile

import numpy as np

from btac_ros.robots.camera_layout import CAMERA_BACK, CAMERA_HEIGHT, default_area, FLOOR_GREY, \
    FLOOR_IDS, FLOOR_MARKER_SIZE, FOV, HEIGHT, MARKER_ID, MARKER_LIFT, MARKER_SIZE, \
    marker_image, plate_size, QUAD_OBJ, WIDTH


class FloorCamera:
    """The camera, floor markers and robot marker of one :class:`CrawlerSim` (module doc)."""

    def __init__(self, sim, area=None, marker_id=MARKER_ID, marker_size=MARKER_SIZE,
                 width=WIDTH, height=HEIGHT):
        x0, y0, x1, y1 = area if area is not None else default_area()
        if not (x1 > x0 and y1 > y0):
            raise ValueError(f'camera area must be (x0, y0, x1, y1) with x1 > x0 and y1 > y0, '
                             f'got {area!r}')
        self.sim, self.area = sim, (float(x0), float(y0), float(x1), float(y1))
        self.marker_id, self.marker_size = int(marker_id), float(marker_size)
        self.width, self.height = int(width), int(height)
        self.floor_markers = dict(zip(FLOOR_IDS, ((x0, y0), (x1, y0), (x1, y1), (x0, y1))))
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        self.eye = (cx, cy - CAMERA_BACK * CAMERA_HEIGHT, CAMERA_HEIGHT)
        self.target = (cx, cy, 0.0)
        self.start = (cx, cy)   # where the robot is put back: the centre
        f = self.height / 2 / math.tan(math.radians(FOV) / 2)
        self.K = np.array([[f, 0.0, self.width / 2], [0.0, f, self.height / 2],
                           [0.0, 0.0, 1.0]])
        self._dir = tempfile.mkdtemp(prefix='btac_camera_')
        self._world = None
        self._marker = None
        self._top = 0.0

    # -- the scene -----------------------------------------------------------------------
    def _file(self, name, write):
        path = os.path.join(self._dir, name)
        if not os.path.exists(path):
            write(path)
        return path

    def _plate(self, pb, cid, marker_id, size, position):
        import cv2
        quad = self._file('quad.obj', lambda p: open(p, 'w').write(QUAD_OBJ))
        png = self._file(f'marker{marker_id}.png', lambda p: cv2.imwrite(
            p, marker_image(marker_id, 240)))
        shape = pb.createVisualShape(pb.GEOM_MESH, fileName=quad,
                                     meshScale=[plate_size(size)] * 2 + [1.0],
                                     physicsClientId=cid)
        body = pb.createMultiBody(0, -1, shape, position, physicsClientId=cid)
        texture = pb.loadTexture(png, physicsClientId=cid)
        pb.changeVisualShape(body, -1, textureUniqueId=texture, physicsClientId=cid)
        return body

    def _build(self):
        """Lay the floor markers and make the robot's marker (again after a world rebuild)."""
        import pybullet as pb
        cid, robot = self.sim.client
        pb.changeVisualShape(self.sim.floor, -1, rgbaColor=FLOOR_GREY, textureUniqueId=-1,
                             physicsClientId=cid)
        for marker_id, (x, y) in self.floor_markers.items():
            self._plate(pb, cid, marker_id, FLOOR_MARKER_SIZE, [x, y, 0.0005])
        self._marker = self._plate(pb, cid, self.marker_id, self.marker_size, [0, 0, -1])
        # The marker lies on the top of the base's drawn boxes: the lower it sits, the less
        # the body's rocking moves it (a base without boxes: above its collision shapes),
        # and above the collision shapes of any link fixed on the base (a battery on a user's
        # robot) that would hide it.
        pos, _ = pb.getBasePositionAndOrientation(robot, physicsClientId=cid)
        tops = [shape[5][2] + shape[3][2] / 2
                for shape in pb.getVisualShapeData(robot, physicsClientId=cid)
                if shape[1] == -1 and shape[2] == pb.GEOM_BOX]
        top = max(tops) if tops else pb.getAABB(robot, -1, physicsClientId=cid)[1][2] - pos[2]
        for j in range(pb.getNumJoints(robot, physicsClientId=cid)):
            info = pb.getJointInfo(robot, j, physicsClientId=cid)
            if info[2] == pb.JOINT_FIXED and info[16] == -1:
                top = max(top, pb.getAABB(robot, j, physicsClientId=cid)[1][2] - pos[2])
        self._top = top + MARKER_LIFT
        self._world = self.sim.world

    def marker_pose(self):
        """Return the robot marker's world position float64[3] and orientation (xyzw)."""
        import pybullet as pb
        cid, robot = self.sim.client
        pos, orn = pb.getBasePositionAndOrientation(robot, physicsClientId=cid)
        rot = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
        return np.array(pos) + rot @ np.array([0.0, 0.0, self._top]), orn

    def render(self, hidden=False):
        """Return the camera's RGB frame, uint8[height, width, 3] (ER_TINY_RENDERER)."""
        import pybullet as pb
        if self._world != self.sim.world:
            self._build()
        cid, _ = self.sim.client
        pos, orn = self.marker_pose()
        if hidden:
            pos = np.array([pos[0], pos[1], -1.0])  # under the floor: out of view
        pb.resetBasePositionAndOrientation(self._marker, pos, orn, physicsClientId=cid)
        view = pb.computeViewMatrix(self.eye, self.target, [0, 1, 0])
        proj = pb.computeProjectionMatrixFOV(FOV, self.width / self.height, 0.05, 5.0)
        rgba = pb.getCameraImage(self.width, self.height, view, proj,
                                 renderer=pb.ER_TINY_RENDERER, physicsClientId=cid)[2]
        return np.reshape(np.asarray(rgba, dtype=np.uint8),
                          (self.height, self.width, 4))[:, :, :3].copy()

    def outside(self, margin=0.0):
        """Return True when the robot's base has left the area (by more than ``margin`` m)."""
        (x, y, _), _ = self.sim.base_pose()
        x0, y0, x1, y1 = self.area
        return not (x0 - margin <= x <= x1 + margin and y0 - margin <= y <= y1 + margin)

    def carry_back(self):
        """Put the robot back at the area's start, heading and joints kept."""
        self.sim.carry_to(*self.start)


def marker_height(robot, seed=0):
    """Return the height (m) of the robot's marker above the floor at its start pose."""
    from btac_ros.robots.crawler import CrawlerSim
    sim = CrawlerSim(robot, seed=seed)
    try:
        camera = FloorCamera(sim)
        camera._build()
        return float(camera.marker_pose()[0][2])
    finally:
        sim.close()
