"""The robot's floor position from one camera frame: OpenCV ArUco markers, no ROS.

A fixed camera sees four (or more) floor markers at known floor points and the marker on
the robot's back. Per frame :meth:`FloorTracker.track`

1. detects the markers with ``cv2.aruco.ArucoDetector`` (sub-pixel corner refinement);
2. estimates the camera's pose over the floor from the floor markers' centres
   (``cv2.solvePnP``, the floor as the plane z = 0, the camera matrix of ``camera_info``);
   the last good pose is kept while a floor marker is hidden;
3. casts the ray through the robot marker's centre and meets the plane z =
   ``marker_height`` (the marker's height on the robot): the robot's floor point (x, y);
   its heading is the direction of the marker's top edge on that plane.

It returns ``(x, y, yaw, side)`` in the floor frame (m, rad; side: the marker's side as
seen on the plane), or None with :attr:`problem` set:
``no_marker`` (the robot's marker is not in the frame) or ``no_floor`` (fewer than four
floor markers seen and no earlier pose of the camera).
"""
import math

import numpy as np

NO_MARKER, NO_FLOOR = 'no_marker', 'no_floor'


class FloorTracker:
    """Track marker ``marker_id`` over floor markers {id: (x, y)} seen by camera ``K``."""

    def __init__(self, K, floor_markers, marker_id, marker_height=0.0,
                 dictionary='DICT_4X4_50', distortion=None):
        import cv2
        if len(floor_markers) < 4:
            raise ValueError(f'floor_markers: need at least 4 markers, got {len(floor_markers)}')
        self.K = np.asarray(K, dtype=np.float64).reshape(3, 3)
        self.dist = None if distortion is None else np.asarray(distortion, dtype=np.float64)
        self.floor = {int(k): (float(x), float(y)) for k, (x, y) in floor_markers.items()}
        self.marker_id, self.height = int(marker_id), float(marker_height)
        if int(marker_id) in self.floor:
            raise ValueError(f'marker_id {marker_id} is also a floor marker')
        try:
            d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
        except AttributeError:
            raise ValueError(f'dictionary: no ArUco dictionary {dictionary!r}') from None
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        self.detector = cv2.aruco.ArucoDetector(d, params)
        self.camera = None  # (R, t) of the floor in the camera frame, once seen
        self.problem = None
        self.frames = self.found = 0

    def _undistorted(self, points):
        import cv2
        if self.dist is None:
            return points
        return cv2.undistortPoints(points.reshape(-1, 1, 2), self.K, self.dist,
                                   P=self.K).reshape(-1, 2)

    def _floor_pose(self, seen):
        import cv2
        ids = [i for i in self.floor if i in seen]
        if len(ids) < 4:
            return
        image = np.array([seen[i].mean(axis=0) for i in ids], dtype=np.float64)
        world = np.array([[*self.floor[i], 0.0] for i in ids], dtype=np.float64)
        ok, rvec, tvec = cv2.solvePnP(world, self._undistorted(image), self.K, None,
                                      flags=cv2.SOLVEPNP_IPPE if len(ids) == 4
                                      else cv2.SOLVEPNP_ITERATIVE)
        if ok:
            self.camera = (cv2.Rodrigues(rvec)[0], tvec.reshape(3))

    def _on_plane(self, pixel):
        """Return the point (x, y) where the ray through ``pixel`` meets z = height."""
        R, t = self.camera
        ray = R.T @ (np.linalg.inv(self.K) @ np.array([pixel[0], pixel[1], 1.0]))
        eye = -R.T @ t
        s = (self.height - eye[2]) / ray[2]
        return eye[:2] + s * ray[:2]

    def track(self, image):
        """Return (x, y, yaw, side) of the robot's marker on the floor, or None (``problem``).

        ``side``: the marker's mean side on the plane (m), to tell it from a look-alike.
        """
        import cv2
        self.frames += 1
        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
        corners, ids, _ = self.detector.detectMarkers(gray)
        seen = {} if ids is None else {int(i): c.reshape(4, 2)
                                       for i, c in zip(ids.ravel(), corners)}
        self._floor_pose(seen)
        if self.camera is None:
            self.problem = NO_FLOOR
            return None
        if self.marker_id not in seen:
            self.problem = NO_MARKER
            return None
        c = self._undistorted(seen[self.marker_id])
        x, y = self._on_plane(c.mean(axis=0))
        # ArUco corners run top-left, top-right, bottom-right, bottom-left: the top edge
        # points along the marker's +x.
        on_plane = [self._on_plane(corner) for corner in c]
        (ax, ay), (bx, by) = on_plane[0], on_plane[1]
        side = float(np.mean([np.hypot(*(on_plane[i] - on_plane[i - 1])) for i in range(4)]))
        self.problem = None
        self.found += 1
        return float(x), float(y), math.atan2(by - ay, bx - ax), side

    @property
    def detection_rate(self):
        """Return the share of frames with a position, 0..1 (None before the first)."""
        return self.found / self.frames if self.frames else None
