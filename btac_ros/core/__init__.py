"""ROS-free numpy core: features, policies, learners and environments."""
