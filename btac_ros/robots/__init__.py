"""Simulated hobby-servo crawling robots A, B and C (PyBullet), without ROS.

The robot list and each robot's definition are in :mod:`btac_ros.robots.models`.
"""
