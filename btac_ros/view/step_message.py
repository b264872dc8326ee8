"""The learner's ``learner/step`` message, ROS-free: one learning step as labelled numbers.

A ``std_msgs/Float64MultiArray`` whose ``layout.dim`` labels the segments of ``data`` in
order (``size`` values each, ``stride`` the same), so any reader can take it apart by name:

=================  =====  ==========================================================
label              size   value
=================  =====  ==========================================================
``step``           1      the learning step t
``reward``         1      r_t (clipped pulses, sec. 5)
``td_error``       1      delta = r_t + gamma V(s_{t+1}) - V(s_t) (Fig. 3, step (4))
``value``          1      V(s_{t+1}) of the new state
``distance_cm``    1      the distance since the start
``action``         N      the chosen target index of each joint
``policy``         N      per joint, the probability of its chosen target given the other
                          joints' (pi(a) normalised over that joint's P_j targets)
``measured``       N      the joint angles (rad) the step was taken on
``commanded``      N      the targets (rad) it sent
=================  =====  ==========================================================

A viewer of a learning graph takes the angles from here, and needs no reader of its own on
``joint_states`` and the commands (each reader costs their publishers a delivery).
"""
SCALARS = ('step', 'reward', 'td_error', 'value', 'distance_cm')
ARRAYS = ('action', 'policy', 'measured', 'commanded')


def layout(n_joints: int) -> list:
    """Return the (label, size) segments of a step message for ``n_joints`` joints."""
    return [(name, 1) for name in SCALARS] + [(name, n_joints) for name in ARRAYS]


def pack(values: dict, n_joints: int) -> list:
    """Return the data of a step message from {label: value (a list for arrays)}."""
    data = [float(values[name]) for name in SCALARS]
    for name in ARRAYS:
        data += [float(v) for v in values[name]]
    if len(data) != len(SCALARS) + len(ARRAYS) * n_joints:
        raise ValueError(f'a step message for {n_joints} joints, got {len(data)} values')
    return data


def unpack(dims, data) -> dict:
    """Return {label: float or list} of a step message's ``layout.dim`` (label, size) and data.

    ValueError when the sizes do not add up to the data.
    """
    out, at = {}, 0
    for label, size in dims:
        part = [float(v) for v in data[at:at + size]]
        if len(part) != size:
            raise ValueError(f'segment {label!r} runs past the {len(data)} values')
        out[label] = part[0] if label in SCALARS else part
        at += size
    if at != len(data):
        raise ValueError(f'{len(data) - at} values after the last segment')
    return out
