"""A pretrained policy on a new robot: its exploration at load and the transfer check.

``btac pretrain`` writes an ordinary learner checkpoint (:mod:`btac_ros.control.checkpoint`)
at step 0 with ``extra/pretrained`` (JSON: how it was made). A learner that loads one

* samples its policy at a temperature T(t) >= 1 (:class:`Temperature`): ``pretrained_exploration``
  at load, back to 1 (the policy as learned) after ``pretrained_exploration_steps`` learning
  steps, so the robot explores, and keeps learning, where the policy is unsure of itself;
* keeps its own ``seed`` for the sampling (the pretraining's generator state is not
  restored);
* watches the distance over its first ``transfer_check_steps`` steps: below chance, the
  policy is worse than chance on this robot, and no progress at all is no better than chance
  (and often a progress sensor that does not reach the learner). Chance is the mean distance
  of a learner from scratch over the same first steps, which ``btac pretrain`` measures on
  validation variants (:data:`CHANCE` in the record; zero for a checkpoint without it).
  :class:`TransferCheck` says so once; with ``on_bad_transfer: reset`` :func:`reset_actor`
  sets the actor's weights to zero (the uniform policy), the critic stays.

Not in the paper (sec. 5 learns every robot from scratch).
"""
from dataclasses import dataclass
import json
import math

import numpy as np

PRETRAINED = 'pretrained'
"""Key of the ``extra/`` entry that marks a checkpoint written by ``btac pretrain``."""
LAYOUT = 'layout'
"""Key of the ``extra/`` entry with the learner layout (JSON) a checkpoint was made for."""
EXPLORED = 'explored'
"""Key of the ``extra/`` entry with the learning steps since a pretrained load (its schedule)."""
CHANCE = 'chance'
"""Key of the record's chance: {'runs', 'steps', 'distance_m'} of learners from scratch."""
OK, BAD, NO_PROGRESS = 'ok', 'worse than chance', 'no progress'
FAILED = (BAD, NO_PROGRESS)
"""The verdicts of a transfer that did not beat chance (``on_bad_transfer`` applies)."""


def pretrained_info(extra):
    """Return the ``btac pretrain`` record (dict) of a checkpoint's extras, or None."""
    value = extra.get(PRETRAINED)
    return None if value is None else json.loads(str(value))


def chance_units(record, steps: int, metres_per_unit: float) -> float:
    """Return chance over ``steps`` learning steps in progress units (0 when not recorded).

    The record's mean distance of learners from scratch over their first ``steps`` steps
    (m), scaled to ``steps`` when the check runs for another number of steps.
    """
    chance = (record or {}).get(CHANCE)
    if not chance:
        return 0.0
    return chance['distance_m'] * steps / chance['steps'] / metres_per_unit


def half_cosine(t: float, steps: int) -> float:
    """Return the share left at step t of a fall from 1 to 0 over ``steps`` > 0 steps.

    (1 + cos(pi t / N)) / 2 for t < N, and 0 from t = N on.
    """
    if t >= steps:
        return 0.0
    return 0.5 * (1.0 + math.cos(math.pi * t / steps))


@dataclass(frozen=True)
class Temperature:
    """The temperature T(t) of a loaded pretrained policy, t learning steps after the load.

    T(t) = 1 + (T0 - 1) (1 + cos(pi t / N)) / 2 for t < N, and 1 from t = N on: T0 =
    ``start`` at load, falling smoothly to the policy as learned at N = ``steps``, never below
    1. ``steps`` = 0 keeps T0 for good.
    """

    start: float
    steps: int

    def at(self, t: int) -> float:
        """Return T(t) (>= 1)."""
        if self.steps == 0:
            return float(self.start)
        return 1.0 + (self.start - 1.0) * half_cosine(t, self.steps)


def actor_weights(agent) -> np.ndarray:
    """Return the actor's weight array theta itself (dense, or a node store's slots)."""
    store = getattr(agent.policy, 'store', None)
    return agent.policy.theta if store is None else store.theta


def learned_weights(state: dict, temperature: float) -> dict:
    """Return ``state`` with theta as learned: the actor at ``temperature`` T holds theta / T."""
    return {**state, 'theta': state['theta'] * float(temperature)}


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

    ``add(units)`` after each learning step returns None until the check ends, then once
    NO_PROGRESS (the distance was exactly zero), BAD (below ``chance``, in progress units) or
    OK.
    """

    def __init__(self, steps, chance=0.0):
        self.steps = int(steps)
        self.chance = float(chance)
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
        self.verdict = NO_PROGRESS if self.units == 0 else BAD if self.units < self.chance \
            else OK
        return self.verdict
