"""ROS 2 nodes and tools; the only part of btac_ros that imports rclpy."""
