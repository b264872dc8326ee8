"""Measuring wheel of the paper's robots (sec. 5): a 3 cm wheel, 200 pulses per revolution.

Model: an ideal wheel that always touches the floor and never slips. It rolls by the body's
displacement along the body's heading (the horizontal projection of the body's x axis), so it
turns by ``distance / (pi * diameter)`` revolutions; the count is the cumulative rotation
quantised to whole pulses (``floor``), like an incremental encoder. Sideways motion and
turning on the spot do not turn it.
"""
import math

from btac_ros.core.settings import metres_per_pulse, PAPER_TASK

CM_PER_PULSE = PAPER_TASK.metres_per_pulse * 100.0
"""The paper's wheel (sec. 5): cm of floor per pulse."""


class MeasuringWheel:
    """Cumulative pulse counter of an ideal measuring wheel."""

    def __init__(self, diameter=PAPER_TASK.wheel_diameter,
                 pulses_per_rev=PAPER_TASK.pulses_per_rev):
        if not (math.isfinite(diameter) and diameter > 0):
            raise ValueError(f'diameter must be > 0 m, got {diameter!r}')
        if int(pulses_per_rev) != pulses_per_rev or pulses_per_rev <= 0:
            raise ValueError(f'pulses_per_rev must be a positive int, got {pulses_per_rev!r}')
        self.diameter = float(diameter)
        self.pulses_per_rev = int(pulses_per_rev)
        self.reset()

    @property
    def metres_per_pulse(self):
        """Return the floor distance of one pulse, pi * diameter / pulses_per_rev (m)."""
        return metres_per_pulse(self.diameter, self.pulses_per_rev)

    def reset(self):
        """Zero the wheel's rotation and the count."""
        self.distance = 0.0

    def roll(self, distance):
        """Roll the wheel forward by ``distance`` metres (negative = backward)."""
        self.distance += distance

    def rotate(self, angle):
        """Turn the wheel by ``angle`` rad (positive = forward)."""
        self.roll(angle * self.diameter / 2.0)

    @property
    def revolutions(self):
        """Return the wheel's cumulative rotation in revolutions."""
        return self.distance / (math.pi * self.diameter)

    @property
    def count(self):
        """Return the cumulative pulse count (unbounded int), floor of revolutions * 200."""
        return math.floor(self.revolutions * self.pulses_per_rev + 1e-9)
