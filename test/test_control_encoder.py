"""Encoder differences across counter wrap-around; impossible jumps; reward clipping."""
import pytest

from btac_ros.control.encoder import clip_reward, EncoderTracker, wrap_count, wrap_difference


@pytest.mark.parametrize('bits', [16, 32, 64])
def test_wrap_count_is_twos_complement(bits):
    half = 1 << (bits - 1)
    assert wrap_count(half - 1, bits) == half - 1
    assert wrap_count(half, bits) == -half
    assert wrap_count(-half - 1, bits) == half - 1
    assert wrap_count(5, bits) == 5 and wrap_count(-5, bits) == -5


@pytest.mark.parametrize('bits', [16, 32, 64])
@pytest.mark.parametrize('start, pulses', [(0, 17), (-3, -40)])
def test_difference_across_the_wrap(bits, start, pulses):
    half = 1 << (bits - 1)
    for base in (start, half - 10 + start, -half + 5 + start):
        before = wrap_count(base, bits)
        after = wrap_count(base + pulses, bits)
        assert wrap_difference(after, before, bits) == pulses


def test_tracker_first_reading_then_differences_and_wrap_at_16_bits():
    t = EncoderTracker(bits=16, max_jump=1000)
    assert t.update(32760) is None
    assert t.update(wrap_count(32770, 16)) == 10  # 32767 -> -32768 crossed
    assert t.update(wrap_count(32770 - 25, 16)) == -25


def test_tracker_refuses_an_impossible_jump_and_rebases():
    t = EncoderTracker(bits=32, max_jump=100)
    t.update(0)
    assert t.update(5000) is None
    assert t.jumps == 1
    assert t.update(5010) == 10
    t.reset()
    assert t.update(0) is None


def test_tracker_rejects_bad_settings():
    with pytest.raises(ValueError, match='bits'):
        EncoderTracker(bits=8)
    with pytest.raises(ValueError, match='max_jump'):
        EncoderTracker(max_jump=0)


def test_clip_reward_is_the_papers_range():
    assert clip_reward(500) == 127 and clip_reward(-500) == -128 and clip_reward(3) == 3
