"""The robots' reward (sec. 5): pulses of one step clipped to a signed byte, [-128, 127]."""
from btac_ros.core.reward import clip_reward
from btac_ros.core.settings import PAPER_TASK


def test_clipping_to_a_signed_byte():
    assert (PAPER_TASK.reward_min, PAPER_TASK.reward_max) == (-128, 127)
    assert clip_reward(5) == 5
    assert clip_reward(127) == 127
    assert clip_reward(128) == 127
    assert clip_reward(10 ** 6) == 127
    assert clip_reward(-128) == -128
    assert clip_reward(-129) == -128
    assert clip_reward(0) == 0
    assert isinstance(clip_reward(3.7), int) and clip_reward(3.7) == 3


def test_other_range():
    assert clip_reward(50, -10, 20) == 20
    assert clip_reward(-50, -10, 20) == -10
