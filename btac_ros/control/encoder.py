"""Wheel encoder differences across counter wrap-around, and the wrapping itself."""


def wrap_count(count, bits):
    """Return the unbounded ``count`` as a ``bits``-bit two's-complement counter reads it.

    ``wrap_count(2**31, 32) == -2**31``: what a 32-bit counter (or a std_msgs/Int32 field)
    holds after 2**31 pulses.
    """
    span = 1 << bits
    half = span >> 1
    return (int(count) + half) % span - half


def wrap_difference(current, previous, bits):
    """Return the pulses between two readings of a ``bits``-bit counter.

    The difference is taken modulo 2**bits into [-2**(bits-1), 2**(bits-1)): the shortest
    way round, right as long as fewer than 2**(bits-1) pulses pass between readings.
    """
    return wrap_count(int(current) - int(previous), bits)


class EncoderTracker:
    """Pulses per step from cumulative readings: wrap-around handled, impossible jumps refused.

    ``update(count)`` returns the pulses since the last accepted reading, or None for the
    first reading after :meth:`reset` (no baseline yet). A change larger than ``max_jump``
    raises nothing: it returns None, counts in ``jumps`` and becomes the new baseline, so one
    glitch costs one transition and never reaches the learner as a reward.
    """

    def __init__(self, bits=32, max_jump=1000):
        if bits not in (16, 32, 64):
            raise ValueError(f'bits must be 16, 32 or 64, got {bits!r}')
        if not (isinstance(max_jump, int) and max_jump > 0):
            raise ValueError(f'max_jump must be a positive int, got {max_jump!r}')
        self.bits = bits
        self.max_jump = max_jump
        self.jumps = 0
        self.reset()

    def reset(self):
        """Forget the baseline; the next reading starts a fresh difference."""
        self.previous = None

    def update(self, count):
        """Return the pulses since the last reading, or None (no baseline or a jump)."""
        count = int(count)
        previous, self.previous = self.previous, count
        if previous is None:
            return None
        pulses = wrap_difference(count, previous, self.bits)
        if abs(pulses) > self.max_jump:
            self.jumps += 1
            return None
        return pulses


def clip_reward(pulses, low=-128, high=127):
    """Return the reward of one step: the pulses clipped to [low, high] (sec. 5)."""
    return max(low, min(high, int(pulses)))
