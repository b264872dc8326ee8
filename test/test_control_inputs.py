"""Message content checks: joint states by name, commands by length, finiteness, limits."""
import numpy as np
import pytest

from btac_ros.control import inputs

J = ('joint1', 'joint2')
LOW, HIGH = (-0.5, -0.5), (0.5, 0.5)


def angles(names, positions):
    return inputs.joint_angles(names, positions, J, LOW, HIGH, 0.2)


def test_matched_by_name_not_order():
    a, problem = angles(['joint2', 'joint1'], [0.3, -0.1])
    np.testing.assert_array_equal(a, [-0.1, 0.3])
    assert problem is None


def test_extra_joints_are_used_but_counted():
    a, problem = angles(['wheel', 'joint1', 'joint2'], [9.0, 0.1, 0.2])
    np.testing.assert_array_equal(a, [0.1, 0.2])
    assert problem == inputs.UNKNOWN_JOINTS


@pytest.mark.parametrize('names, positions, problem', [
    ([], [], inputs.EMPTY),
    (['joint1', 'joint2'], [0.1], inputs.WRONG_LENGTH),
    (['joint1', 'joint1'], [0.1, 0.2], inputs.DUPLICATE_JOINT),
    (['joint1'], [0.1], inputs.MISSING_JOINT),
    (['joint1', 'joint2'], [float('nan'), 0.0], inputs.NON_FINITE),
    (['joint1', 'joint2'], [0.0, float('-inf')], inputs.NON_FINITE),
    (['joint1', 'joint2'], [0.0, 0.71], inputs.OUT_OF_LIMITS),
    (['joint1', 'joint2'], [-3.0, 0.0], inputs.OUT_OF_LIMITS),
])
def test_bad_joint_states_are_skipped(names, positions, problem):
    assert angles(names, positions) == (None, problem)


def test_slightly_outside_the_limits_is_within_tolerance():
    a, problem = angles(J, [0.65, -0.65])
    assert problem is None and a is not None


@pytest.mark.parametrize('data, problem', [([0.1], inputs.WRONG_LENGTH),
                                           ([0.1, 0.2, 0.3], inputs.WRONG_LENGTH),
                                           ([], inputs.WRONG_LENGTH),
                                           ([float('nan'), 0.0], inputs.NON_FINITE),
                                           ([0.6, 0.0], inputs.OUT_OF_LIMITS)])
def test_bad_commands(data, problem):
    assert inputs.command_angles(data, LOW, HIGH) == (None, problem)


def test_good_command_clipped_onto_limit():
    a, problem = inputs.command_angles([0.5 + 1e-12, -0.2], LOW, HIGH)
    assert problem is None
    np.testing.assert_array_equal(a, [0.5, -0.2])
