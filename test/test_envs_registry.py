"""The core's envs are reachable through gymnasium.make."""
import gymnasium
import numpy as np

import btac_ros.core.envs  # noqa: F401  (registers the envs)


def test_make_puddle_world_matches_direct_construction():
    from btac_ros.core.envs.puddle_world import PuddleWorldEnv
    made = gymnasium.make('btac_ros/PuddleWorld-v0', n_actions=16)
    direct = PuddleWorldEnv(n_actions=16)
    assert made.action_space.n == 16
    obs_made, _ = made.reset(seed=3)
    obs_direct, _ = direct.reset(seed=3)
    np.testing.assert_array_equal(obs_made, obs_direct)
    step_made = made.step(5)
    step_direct = direct.step(5)
    np.testing.assert_array_equal(step_made[0], step_direct[0])
    assert step_made[1:4] == step_direct[1:4]
