"""QoS profiles of the btac_ros topics."""
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

# Learner's sensor subscriptions: best effort, so both reliable and best-effort publishers
# (drivers, the simulator) match.
SENSOR_QOS = qos_profile_sensor_data
# Commands and the simulator's sensor publishers: reliable, a short queue.
RELIABLE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                          reliability=ReliabilityPolicy.RELIABLE)
