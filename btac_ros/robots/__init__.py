"""Simulated hobby-servo crawling robots (PyBullet), without ROS: A, B, C and your own.

Where a command gets its robot: :mod:`btac_ros.robots.models` (a name or a robot file,
:mod:`btac_ros.robots.robot_file`).
"""
