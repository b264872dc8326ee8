"""ROS messages to and from plain values (shared by the nodes)."""
from btac_ros.control.lockstep import stamp_ns
from btac_ros.control.progress import Pose, yaw_of


def pose_of(header, pose):
    """Return the :class:`~btac_ros.control.progress.Pose` of a stamped ROS pose."""
    p, q = pose.position, pose.orientation
    return Pose(stamp_ns(header.stamp.sec, header.stamp.nanosec), header.frame_id, p.x, p.y,
                yaw_of(q.x, q.y, q.z, q.w))


def fill_odometry(msg, stamp, position, orientation, linear, angular):
    """Return ``msg`` (nav_msgs/Odometry) with ``stamp``, the pose and the twist (REP-105)."""
    msg.header.stamp = stamp
    pose, twist = msg.pose.pose, msg.twist.twist
    pose.position.x, pose.position.y, pose.position.z = map(float, position)
    o = pose.orientation
    o.x, o.y, o.z, o.w = map(float, orientation)
    twist.linear.x, twist.linear.y, twist.linear.z = map(float, linear)
    twist.angular.x, twist.angular.y, twist.angular.z = map(float, angular)
    return msg
