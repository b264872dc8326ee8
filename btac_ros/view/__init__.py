"""What the live view shows (Rerun only, no rclpy): entity paths, layout, the robot's URDF."""
