"""How learning goes, per window of learning steps: progress, temperature, entropy, change.

Every ``window`` (200) learning steps, :class:`PolicyWatch` closes one :class:`Window`:

* ``units``: the progress over the window (pulses or pose units; the loop reports metres);
* ``temperature``: the policy's temperature at the window's end (1 = as learned;
  :class:`btac_ros.control.pretrained.Temperature`);
* ``entropy`` and ``change`` from probes: at each window's end, up to :data:`PROBES` of its
  states s_i (evenly spaced) get a fresh action a_i ~ pi_end(.|s_i), drawn from the watch's
  own generator and never executed or learned from. ``entropy`` is the mean of
  -ln pi_end(a_i|s_i), an unbiased estimate of the policy's entropy where it goes (nats; 0 =
  deterministic). ``change``, at the next window's end, is the mean of |ln pi_end(a_i|s_i) -
  ln pi_next(a_i|s_i)|: how far the policy moved during the window at the probes (nats; 0 =
  not at all, None in the first window). The learner's own actions would not do as probes:
  learning made them likelier. Below :data:`CHANGING` the policy has stopped changing: on a
  robot it no longer learns.

Not in the paper: a report for /diagnostics and the run summary (docs/pretraining.md).
"""
from typing import NamedTuple, Optional

import numpy as np

WINDOW = 200
"""Learning steps per window (the transfer check's 200 as well)."""
PROBES = 50
"""States per window whose fresh actions estimate the entropy and the change."""
CHANGING = 1e-3
"""Nats per window: a smaller change is a policy that stopped changing."""


class Window(NamedTuple):
    """One closed window: its last step, progress, temperature, entropy and change (nats)."""

    step: int
    units: float
    temperature: float
    entropy: float
    change: Optional[float]

    @property
    def changing(self) -> Optional[bool]:
        """Return True when the policy moved by at least :data:`CHANGING` nats (None: unknown)."""
        return None if self.change is None else self.change >= CHANGING


class PolicyWatch:
    """The windows of one learner: ``add`` after every learning step."""

    def __init__(self, window: int = WINDOW, probes: int = PROBES, seed: int = 0):
        self.window = int(window)
        self.probes = int(probes)
        self.windows: list = []
        self._states: list = []  # the open window's features x
        self._units = 0
        self._probes: list = []  # (x, a, ln pi_end(a|x)) of the last closed window
        self._rng = np.random.default_rng(seed)  # the probes' own: the learner's stays as is

    @property
    def last(self):
        """Return the last closed :class:`Window`, or None before the first."""
        return self.windows[-1] if self.windows else None

    def add(self, policy, x, units, temperature: float, step: int):
        """Count one learning step that reached features ``x`` with ``units`` of progress.

        ``policy``: the actor as it is now (its ``sample_sparse`` and ``log_prob``). Returns
        the :class:`Window` it closes, or None.
        """
        self._states.append(x)
        self._units += units
        if len(self._states) < self.window:
            return None
        change = None
        if self._probes:
            change = float(np.mean([abs(lp - policy.log_prob(px, a))
                                    for px, a, lp in self._probes]))
        every = max(1, len(self._states) // self.probes)
        self._probes = []
        for px in self._states[every - 1::every][:self.probes]:
            a = int(policy.sample_sparse(*px, self._rng)[0])
            self._probes.append((px, a, policy.log_prob(px, a)))
        entropy = -float(np.mean([lp for _, _, lp in self._probes]))
        closed = Window(int(step), self._units, float(temperature), entropy, change)
        self.windows.append(closed)
        self._states, self._units = [], 0
        return closed
