"""ROS-free parts of the learner and simulator nodes: config, checkpoints, safety, timing.

Nothing here imports rclpy, so every rule the nodes follow is testable without ROS.
"""
