"""Command safety: joint limits and a maximum change per step."""
import numpy as np


class SafetyFilter:
    """Clamp every command into [low, high] and, optionally, limit its change per step.

    ``max_step`` (rad, 0 = off) bounds ``|command - previous command|`` per joint. The first
    command after :meth:`reset` is limited against ``reference`` if given (the measured
    angles), else only clamped.
    """

    def __init__(self, low, high, max_step=0.0):
        self.low = np.asarray(low, dtype=np.float64)
        self.high = np.asarray(high, dtype=np.float64)
        if self.low.shape != self.high.shape or not np.all(self.low < self.high):
            raise ValueError(f'need low < high of equal shape, got {self.low}, {self.high}')
        if not (np.isfinite(max_step) and max_step >= 0):
            raise ValueError(f'max_step must be a finite number >= 0, got {max_step!r}')
        self.max_step = float(max_step)
        self.limited = 0
        self.previous = None

    def reset(self):
        """Forget the previous command."""
        self.previous = None

    def __call__(self, target, reference=None):
        """Return the safe command for ``target`` (float64, same shape as the limits)."""
        cmd = np.clip(np.asarray(target, dtype=np.float64), self.low, self.high)
        base = self.previous if self.previous is not None else reference
        if self.max_step > 0 and base is not None:
            base = np.clip(np.asarray(base, dtype=np.float64), self.low, self.high)
            limited = np.clip(cmd, base - self.max_step, base + self.max_step)
            if np.any(limited != cmd):
                self.limited += 1
            cmd = limited
        self.previous = cmd
        return cmd
