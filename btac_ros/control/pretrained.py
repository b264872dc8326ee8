"""A pretrained policy on a new robot: its exploration at load and the transfer check.

``btac pretrain`` writes an ordinary learner checkpoint (:mod:`btac_ros.control.checkpoint`)
at step 0 with ``extra/pretrained`` (JSON: how it was made). A learner that loads one

* divides the actor weights by ``pretrained_exploration`` (a temperature: every node's
  preference theta . x shrinks, so the policy explores more), once, at load;
* keeps its own ``seed`` for the sampling (the pretraining's generator state is not
  restored);
* watches the distance over its first ``transfer_check_steps`` steps: below zero, the policy
  is worse than chance on this robot (random joint targets travel about nothing on
  average), and no progress at all is no better than chance (and often a progress sensor
  that does not reach the learner). :class:`TransferCheck` says so once; with
  ``on_bad_transfer: reset`` :func:`reset_actor` sets the actor's weights to zero (the
  uniform policy), the critic stays.

Not in the paper (sec. 5 learns every robot from scratch).
"""
import json

import numpy as np

PRETRAINED = 'pretrained'
"""Key of the ``extra/`` entry that marks a checkpoint written by ``btac pretrain``."""
LAYOUT = 'layout'
"""Key of the ``extra/`` entry with the learner layout (JSON) a checkpoint was made for."""
OK, BAD, NO_PROGRESS = 'ok', 'worse than chance', 'no progress'
FAILED = (BAD, NO_PROGRESS)
"""The verdicts of a transfer that did not beat chance (``on_bad_transfer`` applies)."""


def pretrained_info(extra):
    """Return the ``btac pretrain`` record (dict) of a checkpoint's extras, or None."""
    value = extra.get(PRETRAINED)
    return None if value is None else json.loads(str(value))


def scale_actor(agent, temperature):
    """Divide the actor weights theta by ``temperature`` (the policy's temperature at load)."""
    state = agent.state_dict()
    state['theta'] = state['theta'] / float(temperature)
    agent.load_state_dict(state)


def reset_actor(agent):
    """Set every actor weight to zero (the uniform policy); the critic's weights stay."""
    state = agent.state_dict()
    if 'theta_nodes' in state:  # sparse store: no stored entry is a zero weight
        empty = np.zeros(0, dtype=np.int64)
        state.update(theta_nodes=empty, theta_features=empty, theta=np.zeros(0))
    else:
        state['theta'] = np.zeros_like(state['theta'])
    agent.load_state_dict(state)


class TransferCheck:
    """Distance of the first ``steps`` learning steps after a pretrained load; a verdict once.

    ``add(units)`` after each learning step returns None until the check ends, then once OK,
    BAD (the distance was below zero) or NO_PROGRESS (exactly zero).
    """

    def __init__(self, steps):
        self.steps = int(steps)
        self.done = 0
        self.units = 0
        self.verdict = None

    def add(self, units):
        """Count one learning step's progress; return the verdict when it is reached now."""
        if self.verdict is not None:
            return None
        self.done += 1
        self.units += units
        if self.done < self.steps:
            return None
        self.verdict = BAD if self.units < 0 else NO_PROGRESS if self.units == 0 else OK
        return self.verdict
