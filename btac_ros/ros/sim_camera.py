"""The simulator node's camera: ``camera/image_raw`` and ``camera/camera_info`` of a FloorCamera.

Frames are rendered only while someone subscribes to the image, once per published
observation (lockstep: once per step), stamped as the joint state. With ``carry_back`` the
robot is carried back to the marked area's centre between two control periods when it has
left the area (:class:`btac_ros.robots.camera.FloorCamera`). ``truth_csv`` logs the body's
true floor position per observation (``stamp_ns,x,y``), for the tracker's error.
"""
import array

from btac_ros.control import contract as c


class SimCamera:
    """The camera of one simulator node (module docstring)."""

    def __init__(self, node, sim, cfg):
        from sensor_msgs.msg import CameraInfo, Image
        from btac_ros.robots.camera import FloorCamera
        from btac_ros.ros.qos import RELIABLE_QOS
        self.cfg, self.sim = cfg, sim
        self.camera = FloorCamera(sim, cfg.camera_area)
        self.carried = 0
        self._image = Image(height=self.camera.height, width=self.camera.width,
                            encoding='rgb8', is_bigendian=0, step=3 * self.camera.width)
        self._image.header.frame_id = 'camera'
        k = self.camera.K
        self._info = CameraInfo(height=self.camera.height, width=self.camera.width,
                                distortion_model='plumb_bob', d=[0.0] * 5,
                                k=k.ravel().tolist(),
                                r=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                                p=[k[0, 0], 0.0, k[0, 2], 0.0, 0.0, k[1, 1], k[1, 2], 0.0,
                                   0.0, 0.0, 1.0, 0.0])
        self._info.header.frame_id = 'camera'
        # Reliable, as the lockstep joint states: a lost frame would cost the step its pose.
        self.pub_image = node.create_publisher(Image, c.CAMERA_IMAGE.name, RELIABLE_QOS)
        self.pub_info = node.create_publisher(CameraInfo, c.CAMERA_INFO.name, RELIABLE_QOS)
        self._truth = open(cfg.truth_csv, 'w') if cfg.truth_csv else None
        if self._truth is not None:
            self._truth.write('stamp_ns,x,y\n')

    def after_step(self):
        """Carry the robot back into the area if it has left it (``carry_back``)."""
        if self.cfg.carry_back and self.camera.outside():
            self.camera.carry_back()
            self.carried += 1

    def publish(self, stamp, stamp_ns):
        """Render and publish the frame of the observation stamped ``stamp``, if wanted."""
        if self._truth is not None:
            (x, y, _), _ = self.sim.base_pose()
            self._truth.write(f'{stamp_ns},{x:.6f},{y:.6f}\n')
        if not self.pub_image.get_subscription_count():
            return
        rgb = self.camera.render()
        self._image.header.stamp = self._info.header.stamp = stamp
        self._image.data = array.array('B', rgb.tobytes())
        self.pub_info.publish(self._info)
        self.pub_image.publish(self._image)

    def close(self):
        if self._truth is not None:
            self._truth.close()
