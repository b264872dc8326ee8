"""rclpy QoS profiles of the contract's plain-data ones (:mod:`btac_ros.control.contract`)."""
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

from btac_ros.control import contract


def profile(qos):
    """Return the rclpy QoSProfile of a :class:`btac_ros.control.contract.Qos`."""
    if qos == contract.SENSOR:
        return qos_profile_sensor_data
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=qos.depth,
                      reliability=ReliabilityPolicy.RELIABLE if qos.reliable
                      else ReliabilityPolicy.BEST_EFFORT)


def topic_qos(topic):
    """Return the rclpy QoSProfile of a contract topic: its ``Topic.qos``."""
    return profile(topic.qos)


SENSOR_QOS = profile(contract.SENSOR)
RELIABLE_QOS = profile(contract.RELIABLE)
CLOCK_QOS = profile(contract.CLOCK_READER)
DEFAULT_QOS = profile(contract.DEFAULT)
BEST_EFFORT_QOS = profile(contract.BEST_EFFORT)
VIEWER_QOS = profile(contract.VIEWER_READER)
