"""How learning goes, per window of learning steps: progress, temperature, entropy, change.

Every ``window`` (200) learning steps, :class:`PolicyWatch` closes one :class:`Window`:

* ``units``: the progress over the window (pulses or pose units; the loop reports metres);
* ``temperature``: the policy's temperature at the window's end (1 = as learned;
  :class:`btac_ros.control.pretrained.Temperature`);
* ``entropy``: the mean of -ln pi(a_t|s_t) over the window's sampled actions, an unbiased
  estimate of the policy's entropy at the states it visits (nats; 0 = deterministic);
* ``change``: the mean of ln pi_t(a_t|s_t) - ln pi_end(a_t|s_t) over the same steps, with
  pi_end the policy at the window's end: an estimate of KL(pi_t || pi_end), how far the
  policy moved during the window (nats). Below :data:`CHANGING` the policy has stopped
  changing: on a robot it no longer learns.

Not in the paper: a report for /diagnostics and the run summary (docs/pretraining.md).
"""
from typing import NamedTuple

import numpy as np

WINDOW = 200
"""Learning steps per window (the transfer check's 200 as well)."""
CHANGING = 1e-3
"""Nats per window: a smaller estimated KL(pi_t || pi_end) is a policy that stopped changing."""


class Window(NamedTuple):
    """One closed window: its last step, progress, temperature, entropy and change (nats)."""

    step: int
    units: float
    temperature: float
    entropy: float
    change: float

    @property
    def changing(self) -> bool:
        """Return True when the policy still moved by at least :data:`CHANGING` nats."""
        return self.change >= CHANGING


class PolicyWatch:
    """The windows of one learner: ``add`` after every learning step."""

    def __init__(self, window: int = WINDOW):
        self.window = int(window)
        self.windows: list = []
        self._pairs: list = []  # (x, a_t, ln pi_t(a_t|s_t)) of the open window
        self._units = 0

    @property
    def last(self):
        """Return the last closed :class:`Window`, or None before the first."""
        return self.windows[-1] if self.windows else None

    def add(self, policy, x, action: int, units, temperature: float, step: int):
        """Count one learning step: ``action`` just sampled from ``policy`` at features ``x``.

        Returns the :class:`Window` it closes, or None.
        """
        self._pairs.append((x, action, policy.log_prob(x, action)))
        self._units += units
        if len(self._pairs) < self.window:
            return None
        then = np.array([lp for _, _, lp in self._pairs])
        now = np.array([policy.log_prob(x, a) for x, a, _ in self._pairs])
        closed = Window(int(step), self._units, float(temperature), float(-then.mean()),
                        float((then - now).mean()))
        self.windows.append(closed)
        self._pairs, self._units = [], 0
        return closed
