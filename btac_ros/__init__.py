"""btac_ros: binary-tree actor-critic for robot-in-the-loop reinforcement learning."""

__version__ = '0.1.0'
