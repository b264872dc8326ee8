"""Validated, frozen configuration of the ``marker_tracker`` node (ROS-free).

``TRACKER_PARAMS`` (the node's parameters, ``--help``) is derived from the dataclass, and
``config/marker_tracker.yaml`` is checked against it in a test. The defaults are the
simulator's camera set-up (:mod:`btac_ros.robots.camera`).
"""
from dataclasses import dataclass

from btac_ros.core.settings import check, is_finite_number, param_table, setting
from btac_ros.robots import camera_layout as camera


def _default_floor():
    area = camera.default_area()
    corners = ((area[0], area[1]), (area[2], area[1]), (area[2], area[3]), (area[0], area[3]))
    return tuple(float(v) for i, (x, y) in zip(camera.FLOOR_IDS, corners) for v in (i, x, y))


@dataclass(frozen=True)
class TrackerConfig:
    """marker_tracker node settings; each field's metadata holds its meaning."""

    marker_id: int = setting(camera.MARKER_ID, "the ArUco id of the robot's marker")
    marker_size: float = setting(camera.MARKER_SIZE, "the robot marker's side (m); a detection "
                                                     'whose side on the floor is off by half '
                                                     'is refused')
    marker_height: float = setting(0.0, "the marker's height above the floor on the robot (m)")
    floor_markers: tuple = setting(_default_floor(), 'the floor markers as id, x, y (m) per '
                                                     'marker, at least four')
    dictionary: str = setting(camera.DICTIONARY, "OpenCV's ArUco dictionary of the markers")
    device: str = setting('', "a V4L2 camera to open with OpenCV (e.g. /dev/video0); '' = "
                              'subscribe camera/image_raw and camera/camera_info')
    camera_matrix: tuple = setting((), 'device: the camera matrix K, 9 values row by row '
                                       '(from a calibration)')
    rate: float = setting(10.0, 'device: frames per s')
    csv_path: str = setting('', "log each estimate as stamp_ns,x,y; '' = none")

    def __post_init__(self):
        check(isinstance(self.marker_id, int) and self.marker_id >= 0, 'marker_id',
              f'must be an integer >= 0, got {self.marker_id!r}')
        for name in ('marker_size', 'rate'):
            value = getattr(self, name)
            check(is_finite_number(value) and value > 0, name,
                  f'must be a finite number > 0, got {value!r}')
        check(is_finite_number(self.marker_height), 'marker_height', 'must be a finite number')
        flat = tuple(self.floor_markers or ())
        check(len(flat) >= 12 and len(flat) % 3 == 0 and all(map(is_finite_number, flat))
              and all(float(v).is_integer() for v in flat[::3]), 'floor_markers',
              f'must be id, x, y per marker for at least four markers, got {list(flat)}')
        ids = [int(v) for v in flat[::3]]
        check(len(set(ids)) == len(ids) and self.marker_id not in ids, 'floor_markers',
              f'ids must be distinct and not the robot marker {self.marker_id}, got {ids}')
        object.__setattr__(self, 'floor_markers', tuple(float(v) for v in flat))
        matrix = tuple(self.camera_matrix or ())
        check(len(matrix) in (0, 9) and all(map(is_finite_number, matrix)), 'camera_matrix',
              f'must be 9 numbers (K, row by row), got {list(matrix)}')
        check(not self.device or len(matrix) == 9, 'camera_matrix',
              'is needed with device (there is no camera_info)')
        object.__setattr__(self, 'camera_matrix', tuple(float(v) for v in matrix))
        for name in ('dictionary', 'device', 'csv_path'):
            check(isinstance(getattr(self, name), str), name, 'must be a string')

    @property
    def floor(self):
        """Return the floor markers as {id: (x, y)}."""
        f = self.floor_markers
        return {int(f[i]): (f[i + 1], f[i + 2]) for i in range(0, len(f), 3)}


TRACKER_PARAMS = param_table(TrackerConfig)
