"""The joint spaces both Gymnasium envs share: the flat action coding and its checks."""
import numpy as np
import pytest

from btac_ros.robots.spaces import JointSpaces


def test_flat_actions_are_row_major_and_round_trip():
    s = JointSpaces(3, 8, [-0.5] * 3, [0.5] * 3)
    assert s.n_actions == 512 and s.action_space.n == 512
    assert s.decode(8 * 8 * 2 + 8 * 3 + 7).tolist() == [2, 3, 7]
    for a in (0, 1, 77, 511):
        assert s.encode(s.decode(a)) == a


@pytest.mark.parametrize('action, bad', [('discrete', 512), ('discrete', -1),
                                         ('discrete', True), ('discrete', 1.0),
                                         ('multi', [0, 0]), ('multi', [0, 0, 8]),
                                         ('multi', [0.0, 0.0, 0.0])])
def test_a_bad_action_is_a_value_error(action, bad):
    with pytest.raises(ValueError, match='action must be'):
        JointSpaces(3, 8, [-0.5] * 3, [0.5] * 3, action=action).decode(bad)


def test_angle_observations_are_a_box_over_the_ranges():
    s = JointSpaces(2, 8, [-0.2, -0.5], [0.8, 0.5], obs='angle', action='multi')
    assert np.allclose(s.observation_space.low, [-0.2, -0.5])
    assert s.decode([7, 0]).tolist() == [7, 0]
    with pytest.raises(ValueError, match="obs must be 'index' or 'angle'"):
        JointSpaces(2, 8, [0, 0], [1, 1], obs='angles')
