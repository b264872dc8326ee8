"""Checks of incoming messages' contents, as plain data: joint states and commands.

Each check returns ``(value, problem)``: ``problem`` is None or a short code that the node
counts, logs (throttled) and shows on /diagnostics; ``value`` is None when the message must
be skipped.
"""
import math

import numpy as np

# Problem codes, also the counter names on /diagnostics; one code per kind of fault, for
# joint states and commands alike.
EMPTY = 'empty_joint_state'
WRONG_LENGTH = 'wrong_length'        # names vs positions, or a command's value count
DUPLICATE_JOINT = 'duplicate_joint'  # a joint name twice in one joint state
MISSING_JOINT = 'missing_joint'
UNKNOWN_JOINTS = 'unknown_joints'
NON_FINITE = 'non_finite'
OUT_OF_LIMITS = 'out_of_limits'      # an angle or target outside the joint's range


def joint_angles(names, positions, joints, low, high, tolerance):
    """Return the angles of ``joints`` from a JointState's ``names`` and ``positions``.

    Joints are matched by name, not order. Extra joints are allowed (returned with the
    problem UNKNOWN_JOINTS, so they are counted but the message is used). Skipped (None):
    empty message, names and positions of different lengths, a name twice, a wanted joint
    missing,
    a non-finite angle, an angle more than ``tolerance`` outside [low, high].
    """
    names = list(names)
    positions = list(positions)
    if not names and not positions:
        return None, EMPTY
    if len(names) != len(positions):
        return None, WRONG_LENGTH
    where = {n: i for i, n in enumerate(names)}
    if len(where) != len(names):
        return None, DUPLICATE_JOINT
    try:
        angles = [float(positions[where[j]]) for j in joints]
    except KeyError:
        return None, MISSING_JOINT
    if not all(map(math.isfinite, angles)):
        return None, NON_FINITE
    for a, lo, hi in zip(angles, low, high):
        if a < lo - tolerance or a > hi + tolerance:
            return None, OUT_OF_LIMITS
    problem = UNKNOWN_JOINTS if len(names) > len(joints) else None
    return np.array(angles), problem


def command_angles(data, low, high):
    """Return a command's target angles, or None with WRONG_LENGTH, NON_FINITE or OUT_OF_LIMITS.

    Targets within 1e-9 rad of a limit count as inside (and are clipped onto it). Plain
    Python on purpose: numpy costs more than it saves on two numbers, once per step.
    """
    values = [float(v) for v in data]
    if len(values) != len(low):
        return None, WRONG_LENGTH
    if not all(map(math.isfinite, values)):
        return None, NON_FINITE
    out = []
    for v, lo, hi in zip(values, low, high):
        lo, hi = float(lo), float(hi)
        if v < lo - 1e-9 or v > hi + 1e-9:
            return None, OUT_OF_LIMITS
        out.append(min(max(v, lo), hi))
    return np.array(out), None
