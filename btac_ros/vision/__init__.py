"""ROS-free vision: marker tracking on a floor seen by a fixed camera."""
