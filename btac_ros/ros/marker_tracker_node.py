"""marker_tracker node: the robot's floor position from a camera, for ``progress_source: pose``.

Subscribes ``camera/image_raw`` (sensor_msgs/Image: rgb8, bgr8 or mono8) and
``camera/camera_info`` (the camera matrix), or with ``device`` opens a V4L2 camera with
OpenCV and reads ``rate`` frames a second (``camera_matrix`` from a calibration). Each frame
goes to :class:`btac_ros.vision.floor_tracker.FloorTracker` (OpenCV ArUco: the floor
markers give the camera's pose over the floor, the robot's marker its floor point) and, when
the robot's marker is found, ``pose`` (geometry_msgs/PoseStamped, frame ``floor``, the
image's stamp) is published. A frame without the marker publishes nothing and is counted;
/diagnostics shows the detection rate. docs/camera_progress.md: markers, camera, set-up.
"""
import math
import sys

import numpy as np

from btac_ros.control import contract as c
from btac_ros.control.status import Counters, Status
from btac_ros.control.tracker_config import TRACKER_PARAMS, TrackerConfig

NAME = c.TRACKER_NODE
SUMMARY = 'ArUco marker tracker: the robot on the floor as a pose (btac_ros).'
COUNTERS = ('frames', 'poses', 'no_marker', 'no_floor', 'wrong_size', 'bad_images')
CHANNELS = {'rgb8': 3, 'bgr8': 3, 'mono8': 1}


class MarkerTrackerNode:
    """The tracker: a thin ROS shell around FloorTracker."""

    def __init__(self, node, cfg):
        from geometry_msgs.msg import PoseStamped
        from btac_ros.ros.diagnostics import DiagnosticsPublisher
        from btac_ros.ros.qos import topic_qos
        self.node, self.cfg, self.done = node, cfg, False
        self.log = node.get_logger()
        self.counters = Counters(COUNTERS)
        self.tracker = None
        self.capture = None
        self._pose = PoseStamped()
        self._pose.header.frame_id = c.FLOOR_FRAME
        self.pub_pose = node.create_publisher(PoseStamped, c.POSE.name, topic_qos(c.POSE))
        self.diagnostics = DiagnosticsPublisher(node, NAME, self.status)
        self._csv = open(cfg.csv_path, 'w') if cfg.csv_path else None
        if self._csv is not None:
            self._csv.write('stamp_ns,x,y\n')
        if cfg.device:
            self._open_device()
        else:
            from sensor_msgs.msg import CameraInfo, Image
            node.create_subscription(CameraInfo, c.CAMERA_INFO.name, self._on_info,
                                     topic_qos(c.CAMERA_INFO))
            node.create_subscription(Image, c.CAMERA_IMAGE.name, self._on_image,
                                     topic_qos(c.CAMERA_IMAGE))
        self.log.info(f'tracking marker {cfg.marker_id} over floor markers '
                      f'{sorted(cfg.floor)} ({cfg.dictionary}) from '
                      f'{cfg.device or node.resolve_topic_name(c.CAMERA_IMAGE.name)}')

    def _make_tracker(self, K):
        from btac_ros.vision.floor_tracker import FloorTracker
        self.tracker = FloorTracker(K, self.cfg.floor, self.cfg.marker_id,
                                    self.cfg.marker_height, self.cfg.dictionary)

    def _open_device(self):
        import cv2
        from btac_ros.core.settings import ConfigError
        self.capture = cv2.VideoCapture(self.cfg.device)
        if not self.capture.isOpened():
            raise ConfigError('device', f'cannot open the camera {self.cfg.device}')
        self._make_tracker(np.array(self.cfg.camera_matrix).reshape(3, 3))
        from rclpy.clock import Clock, ClockType
        self.node.create_timer(1.0 / self.cfg.rate, self._on_frame,
                               clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _on_info(self, msg):
        if self.tracker is None and len(msg.k) == 9 and msg.k[0] > 0:
            self._make_tracker(np.array(msg.k).reshape(3, 3))

    def _on_frame(self):
        ok, bgr = self.capture.read()
        if not ok:
            self.counters.add('bad_images')
            return
        self._track(bgr[:, :, ::-1], self.node.get_clock().now().to_msg())

    def _on_image(self, msg):
        channels = CHANNELS.get(msg.encoding)
        if self.tracker is None or channels is None or msg.step != msg.width * channels \
                or len(msg.data) != msg.height * msg.step:
            self.counters.add('bad_images' if self.tracker is not None else 'frames')
            return
        image = np.frombuffer(msg.data, dtype=np.uint8).reshape(msg.height, msg.width,
                                                                channels)
        if msg.encoding == 'bgr8':
            image = image[:, :, ::-1]
        self._track(image[:, :, 0] if channels == 1 else image, msg.header.stamp)

    def _track(self, image, stamp):
        self.counters.add('frames')
        found = self.tracker.track(image)
        if found is None:
            self.counters.add(self.tracker.problem)
            return
        x, y, yaw, side = found
        if abs(side - self.cfg.marker_size) > self.cfg.marker_size / 2:
            self.counters.add('wrong_size')  # not the robot's marker, or the wrong height
            return
        self.counters.add('poses')
        msg = self._pose
        msg.header.stamp = stamp
        p, q = msg.pose.position, msg.pose.orientation
        p.x, p.y, p.z = x, y, self.cfg.marker_height
        q.z, q.w = math.sin(yaw / 2), math.cos(yaw / 2)
        self.pub_pose.publish(msg)
        if self._csv is not None:
            self._csv.write(f'{stamp.sec * 1_000_000_000 + stamp.nanosec},{x:.6f},{y:.6f}\n')

    def status(self):
        """Return the tracker's Status for /diagnostics: the detection rate."""
        frames = self.counters['frames']
        rate = self.counters['poses'] / frames if frames else None
        if self.tracker is None:
            level, message = 'WARN', 'waiting for camera_info'
        elif rate is not None and rate < 0.5:
            level, message = 'WARN', f'marker found in {rate:.0%} of the frames'
        else:
            level, message = 'OK', 'tracking'
        return Status(level, message, {'detection_rate': '' if rate is None else f'{rate:.3f}',
                                       **self.counters})

    def waiting(self):
        """Return what the tracker waits for: a camera image (from a topic) or its info."""
        if self.cfg.device or self.counters['frames'] or self.counters['bad_images']:
            return []
        return [f'a camera on {c.CAMERA_IMAGE.name} and {c.CAMERA_INFO.name}']

    def close(self):
        if self._csv is not None:
            self._csv.close()
        if self.capture is not None:
            self.capture.release()
        self.log.info(f'{self.counters["poses"]} poses from {self.counters["frames"]} frames')


def make(node, cfg):
    """Return the tracker node's shell on ``node``."""
    return MarkerTrackerNode(node, cfg)


def main(argv=None):
    from btac_ros.ros.runner import run_node
    argv = sys.argv if argv is None else argv
    return run_node(argv, NAME, TRACKER_PARAMS, TrackerConfig, make, NAME, SUMMARY)


if __name__ == '__main__':
    sys.exit(main())
