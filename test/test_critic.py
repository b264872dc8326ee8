"""Linear critic (eq. 7) and the TD(lambda) update rules of Fig. 3 / sec. 3.3."""
import numpy as np
import pytest

from btac_ros.core.critic import accumulate_trace, apply_update, decay_trace, LinearCritic, \
    td_error


def test_td_error_eq_3():
    assert td_error(-1.0, 2.0, 3.0, 0.9) == pytest.approx(-1.0 + 0.9 * 3.0 - 2.0)
    assert td_error(5.0, 1.0, 0.0, 1.0) == 4.0


def test_trace_rules():
    e = np.array([1.0, 2.0, 3.0])
    accumulate_trace(e, np.array([0, 2]), np.array([0.5, 0.25]))
    np.testing.assert_allclose(e, [1.5, 2.0, 3.25])
    decay_trace(e, 0.5, 0.8)
    np.testing.assert_allclose(e, [0.6, 0.8, 1.3])
    w = np.ones(3)
    apply_update(w, 0.1, -2.0, e)
    np.testing.assert_allclose(w, [1 - 0.12, 1 - 0.16, 1 - 0.26])
    # With a scratch buffer the result is bit-identical and only w changes.
    w2, scratch = np.ones(3), np.empty(3)
    apply_update(w2, 0.1, -2.0, e, scratch)
    np.testing.assert_array_equal(w2, w)
    np.testing.assert_allclose(e, [0.6, 0.8, 1.3])


def test_hand_computed_td_lambda_updates():
    c = LinearCritic(3)                       # gamma 1, alpha_v 0.1, lambda_v 0.9
    idx, val = np.array([0, 2]), np.array([0.5, 0.25])
    c.update(2.0, idx, val)
    # e_v = (0.5, 0, 0.25); w = 0.1 * 2 * e_v; then e_v *= 0.9.
    np.testing.assert_allclose(c.w, [0.1, 0.0, 0.05])
    np.testing.assert_allclose(c.e_v, [0.45, 0.0, 0.225])
    c.update(-1.0, np.array([1]), np.array([1.0]))
    # e_v = (0.45, 1, 0.225); w += 0.1 * -1 * e_v.
    np.testing.assert_allclose(c.w, [0.055, -0.1, 0.0275])
    assert c.value(np.array([1.0, 1.0, 0.0])) == pytest.approx(-0.045)
    assert c.value((np.array([0, 2]), np.array([2.0, 4.0]))) == pytest.approx(0.22)
    c.reset_trace()
    assert not c.e_v.any()


def test_learns_the_values_of_a_chain():
    # A -> B -> terminal with reward -1 per step: V(A) = -2, V(B) = -1.
    c = LinearCritic(2, alpha_v=0.2, lambda_v=0.5)
    a, b = (np.array([0]), np.array([1.0])), (np.array([1]), np.array([1.0]))
    for _ in range(200):
        c.reset_trace()
        c.update(td_error(-1.0, c.value(a), c.value(b), 1.0), *a)
        c.update(td_error(-1.0, c.value(b), 0.0, 1.0), *b)
    np.testing.assert_allclose(c.w, [-2.0, -1.0], atol=1e-6)


@pytest.mark.parametrize('kwargs', [{'gamma': 1.5}, {'alpha_v': -0.1}, {'lambda_v': np.nan},
                                    {'gamma': 'a'}])
def test_bad_parameters(kwargs):
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        LinearCritic(3, **kwargs)


@pytest.mark.parametrize('x', [np.ones(2), [np.inf, 0, 0]])
def test_bad_features(x):
    with pytest.raises(ValueError, match='x'):
        LinearCritic(3).value(x)
