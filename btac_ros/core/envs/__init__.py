"""Gymnasium environments of the core, registered so ``gymnasium.make`` finds them.

``gymnasium.make('btac_ros/PuddleWorld-v0', n_actions=64)``; the step cap is the env's
own ``max_episode_steps`` argument, so no TimeLimit wrapper is added.
"""
from gymnasium.envs.registration import register, registry

if 'btac_ros/PuddleWorld-v0' not in registry:
    register(id='btac_ros/PuddleWorld-v0',
             entry_point='btac_ros.core.envs.puddle_world:PuddleWorldEnv')
