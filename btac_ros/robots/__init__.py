"""Simulated hobby-servo crawling robots (PyBullet), without ROS."""
