"""Paper experiments run from the command line (no ROS)."""
