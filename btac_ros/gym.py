"""Gymnasium environments over the ROS 2 robot contract: ``RosRobotEnv``, ``make_vector``.

``import btac_ros.gym`` registers ``btac_ros/RosRobot-v0``; the env itself (rclpy) is
imported only when used. See :mod:`btac_ros.ros.gym_env` and docs/gymnasium.md.
"""
import gymnasium

ENV_ID = 'btac_ros/RosRobot-v0'
gymnasium.register(ENV_ID, entry_point='btac_ros.ros.gym_env:RosRobotEnv')


def __getattr__(name):
    if name in ('RosRobotEnv', 'make_vector'):
        from btac_ros.ros import gym_env
        return getattr(gym_env, name)
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
