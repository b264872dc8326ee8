"""QoS profiles of the btac_ros topics."""
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

# Learner's sensor subscriptions: best effort, so both reliable and best-effort publishers
# (drivers, the simulator) match.
SENSOR_QOS = qos_profile_sensor_data
# Commands and the simulator's sensor publishers: reliable, a short queue.
RELIABLE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                          reliability=ReliabilityPolicy.RELIABLE)
# The learner's own /clock subscription (realtime under sim time): best effort, so reliable
# and best-effort clock publishers match; a few deep, since each message may start a step.
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                       reliability=ReliabilityPolicy.BEST_EFFORT)
