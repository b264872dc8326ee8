"""marker_tracker node: one-line start-up errors; the pose it publishes from the camera."""
import subprocess

import pytest

from ros_helpers import child_env, fresh_domain, node_argv

FAULTS = {
    'no device': ({'device': '/dev/btac-no-camera', 'camera_matrix':
                   '[300.0, 0.0, 160.0, 0.0, 300.0, 120.0, 0.0, 0.0, 1.0]'},
                  "invalid parameter 'device': cannot open the camera /dev/btac-no-camera"),
    'no matrix': ({'device': '/dev/video0'},
                  "invalid parameter 'camera_matrix': is needed with device"),
    'few markers': ({'floor_markers': '[10.0, 0.0, 0.0, 11.0, 1.0, 0.0]'},
                    "invalid parameter 'floor_markers': must be id, x, y per marker"),
    'robot id on the floor': ({'marker_id': 10},
                              "invalid parameter 'floor_markers': ids must be distinct"),
}


@pytest.mark.parametrize('fault', FAULTS)
def test_a_bad_start_is_one_line_and_exit_2(tmp_path, fault):
    params, line = FAULTS[fault]
    out = subprocess.run(node_argv('marker_tracker_node', **params),
                         env=child_env(fresh_domain(), tmp_path), capture_output=True,
                         text=True, timeout=60)
    lines = (out.stdout + out.stderr).strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1, out.stdout + out.stderr
    assert lines[0].startswith(f'marker_tracker: {line}'), lines


def test_the_published_pose_is_where_the_simulated_robot_is(tmp_path):
    """A realtime simulator with its camera; the tracker's pose against the true odometry."""
    import math
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Odometry
    from btac_ros.control import contract as c
    from btac_ros.robots.camera import marker_height
    from btac_ros.ros.qos import topic_qos
    from ros_helpers import Children, InProcess, wait_for
    domain = fresh_domain()
    kids = Children(child_env(domain, tmp_path), tmp_path)
    g = InProcess(domain)
    try:
        node = g.node('probe')
        poses, odoms = [], []
        node.create_subscription(PoseStamped, c.POSE.name, poses.append, topic_qos(c.POSE))
        node.create_subscription(Odometry, c.ODOM.name, odoms.append, topic_qos(c.ODOM))
        kids.start('simulator', node_argv('simulator_node', mode='realtime', camera='true',
                                          seed=3, publish_rate=10.0))
        kids.start('tracker', node_argv('marker_tracker_node',
                                        marker_height=f'{marker_height("a", 3):.6f}'))
        wait_for(lambda: len(poses) >= 5 and odoms, 60, g.spin, 'poses from the tracker')
        pose, odom = poses[-1], odoms[-1].pose.pose
        assert pose.header.frame_id == c.FLOOR_FRAME
        error = math.hypot(pose.pose.position.x - odom.position.x,
                           pose.pose.position.y - odom.position.y)
        assert error < 0.01, (pose.pose.position, odom.position)
        q = pose.pose.orientation
        assert abs(2 * math.atan2(q.z, q.w)) < 0.2   # the robot faces +x, as it started
    finally:
        g.close()
        kids.close()
