"""The robots' reward (sec. 5): the wheel pulses of one control step, clipped to a signed byte.

"The reward signal also takes discrete value from -128 to 127. When the body does not move,
the reward is 0." The range is ``PAPER_TASK.reward_min`` .. ``PAPER_TASK.reward_max``.
"""
from btac_ros.core.settings import PAPER_TASK


def clip_reward(pulses, low=PAPER_TASK.reward_min, high=PAPER_TASK.reward_max):
    """Return the reward of one step: the pulse count clipped to [low, high] (sec. 5), an int."""
    return max(low, min(high, int(pulses)))
