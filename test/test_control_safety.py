"""Safety filter: joint limits and maximum change per step."""
import numpy as np
import pytest

from btac_ros.control.safety import SafetyFilter


def test_clamps_into_the_limits():
    f = SafetyFilter([-0.5, -0.5], [0.5, 0.5])
    np.testing.assert_array_equal(f([1.0, -2.0]), [0.5, -0.5])


def test_limits_the_change_per_step_from_previous_and_reference():
    f = SafetyFilter([-1, -1], [1, 1], max_step=0.1)
    np.testing.assert_allclose(f([1.0, -1.0], reference=[0.0, 0.0]), [0.1, -0.1])
    np.testing.assert_allclose(f([1.0, -1.0]), [0.2, -0.2])
    np.testing.assert_allclose(f([0.25, -0.2]), [0.25, -0.2])
    assert f.limited == 2
    rng = np.random.default_rng(0)
    prev = f.previous
    for _ in range(200):
        cmd = f(rng.uniform(-3, 3, 2))
        assert np.all(np.abs(cmd - prev) <= 0.1 + 1e-12)
        assert np.all(cmd >= -1) and np.all(cmd <= 1)
        prev = cmd


def test_first_command_without_reference_is_only_clamped():
    f = SafetyFilter([-1, -1], [1, 1], max_step=0.1)
    np.testing.assert_allclose(f([0.9, 2.0]), [0.9, 1.0])


@pytest.mark.parametrize('kw', [{'low': [1, 1], 'high': [0, 0]},
                                {'low': [0, 0], 'high': [1, 1], 'max_step': -1.0}])
def test_bad_settings(kw):
    with pytest.raises(ValueError):
        SafetyFilter(**kw)
