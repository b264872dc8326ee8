"""Flat Boltzmann policy (eq. 10): probabilities, stability, gradient, sampling."""
import math

import numpy as np
import pytest

from btac_ros.core.softmax_policy import FactoredSoftmaxPolicy, SoftmaxPolicy
from helpers import finite_difference_gradient


def test_probabilities_follow_eq_10():
    p = SoftmaxPolicy(3, 2)
    p.theta[:] = [[1.0, 0.0], [2.0, 1.0], [0.0, -1.0]]
    x = np.array([1.0, 0.5])
    pref = np.array([1.0, 2.5, -0.5])            # theta_k . x
    expected = np.exp(pref) / np.exp(pref).sum()
    np.testing.assert_allclose(p.probs(x), expected, rtol=1e-14)
    assert p.log_prob(x, 1) == pytest.approx(math.log(expected[1]))


def test_uniform_at_zero_and_stable_for_huge_preferences():
    p = SoftmaxPolicy(5, 1)
    np.testing.assert_allclose(p.probs([1.0]), [0.2] * 5)
    p.theta[:, 0] = [1000.0, 999.0, -1000.0, 0.0, 1000.0]
    pi = p.probs([1.0])
    assert np.all(np.isfinite(pi)) and pi.sum() == pytest.approx(1.0)
    assert pi[0] == pytest.approx(pi[4]) and pi[1] == pytest.approx(pi[0] / math.e)
    assert np.isfinite(p.log_prob([1.0], 2))


@pytest.mark.parametrize('m', [2, 4, 7, 64])
def test_eligibility_is_the_gradient_of_log_pi(m):
    p = SoftmaxPolicy(m, 3)
    rng = np.random.default_rng(m)
    p.theta[:] = rng.normal(size=p.theta.shape)
    x = rng.normal(size=3)
    h = 1e-6
    for a in rng.choice(m, size=2, replace=False):
        rows, coef = p.eligibility(x, a)
        analytic = np.zeros_like(p.theta)
        analytic[rows] = np.outer(coef, x)
        numeric = finite_difference_gradient(lambda: p.log_prob(x, a), p.theta, h)
        np.testing.assert_allclose(analytic, numeric, atol=1e-7)


def test_eligibility_formula_by_hand():
    p = SoftmaxPolicy(3, 2)
    # theta = 0: Pr = 1/3 each; chosen k = 1: coef = (-1/3, 2/3, -1/3).
    rows, coef = p.eligibility(np.array([2.0, 0.0]), 1)
    assert rows.tolist() == [0, 1, 2]
    np.testing.assert_allclose(coef, [-1 / 3, 2 / 3, -1 / 3])


def test_sampling_frequencies_match_pi():
    p = SoftmaxPolicy(6, 2)
    rng = np.random.default_rng(1)
    p.theta[:] = rng.normal(size=p.theta.shape)
    x = np.array([0.7, -0.4])
    pi = p.probs(x)
    n = 8000
    counts = np.bincount([p.sample(x, rng)[0] for _ in range(n)], minlength=6)
    chi2 = ((counts - n * pi) ** 2 / (n * pi)).sum()
    assert chi2 < 5 + 5 * math.sqrt(10), chi2


class FixedUniform:
    """Stands in for a Generator whose random() returns one given value."""

    def __init__(self, u):
        self.u = u

    def random(self):
        return self.u


def test_inverse_cdf_sampling_convention():
    # theta = 0, m = 4: cumulative sums (0.25, 0.5, 0.75, 1) are exact; action k is drawn
    # for u in [c_(k-1), c_k), so a u on a boundary goes to the upper action.
    p = SoftmaxPolicy(4, 1)
    x = (np.array([0]), np.array([1.0]))
    draws = [p.sample_sparse(*x, FixedUniform(u))[0]
             for u in (0.0, 0.2, 0.25, 0.5, 0.7499, 0.75)]
    assert draws == [0, 0, 1, 2, 2, 3]


def test_sample_returns_the_eligibility_of_its_action():
    p = SoftmaxPolicy(4, 2)
    p.theta[:] = np.random.default_rng(2).normal(size=p.theta.shape)
    a, rows, coef = p.sample((np.array([1]), np.array([0.5])), np.random.default_rng(0))
    np.testing.assert_allclose(coef, p.eligibility(np.array([0.0, 0.5]), a)[1])


@pytest.mark.parametrize('m', [1, 0, 3.5])
def test_bad_number_of_actions(m):
    with pytest.raises(ValueError, match='n_actions'):
        SoftmaxPolicy(m, 2)


@pytest.mark.parametrize('x', [np.ones(3), [np.nan, 1.0], (np.array([2]), np.array([1.0]))])
def test_bad_features(x):
    with pytest.raises(ValueError, match='x'):
        SoftmaxPolicy(3, 2).probs(x)


@pytest.mark.parametrize('a', [3, -1, 0.5])
def test_bad_action(a):
    with pytest.raises(ValueError, match='action'):
        SoftmaxPolicy(3, 2).eligibility(np.ones(2), a)


def _factored(shape=(3, 4, 2), seed=0):
    p = FactoredSoftmaxPolicy(shape, 3)
    rng = np.random.default_rng(seed)
    p.theta[:] = rng.normal(size=p.theta.shape)
    return p, rng.normal(size=3)


def test_flat_factored_is_the_product_of_per_joint_softmaxes():
    p, x = _factored()
    assert p.theta.shape == (9, 3) and p.offsets == (0, 3, 7)
    per_joint = []
    for o, n in zip(p.offsets, p.shape):
        joint = SoftmaxPolicy(n, 3)
        joint.theta[:] = p.theta[o:o + n]
        per_joint.append(joint.probs(x))
    expected = np.multiply.outer(np.multiply.outer(*per_joint[:2]), per_joint[2]).ravel()
    np.testing.assert_allclose(p.probs(x), expected, rtol=1e-13)
    assert p.probs(x).sum() == pytest.approx(1.0)
    np.testing.assert_allclose([math.exp(p.log_prob(x, a)) for a in range(24)], expected,
                               rtol=1e-12)


def test_flat_factored_eligibility_is_the_gradient_of_log_pi():
    p, x = _factored(seed=1)
    h = 1e-6
    for a in (0, 17, 23):
        rows, coef = p.eligibility(x, a)
        analytic = np.zeros_like(p.theta)
        analytic[rows] = np.outer(coef, x)
        numeric = finite_difference_gradient(lambda: p.log_prob(x, a), p.theta, h)
        np.testing.assert_allclose(analytic, numeric, atol=1e-7)


def test_flat_factored_sampling_frequencies_and_draws():
    p, x = _factored(seed=2)
    pi = p.probs(x)
    rng = np.random.default_rng(5)
    n = 8000
    draws = [p.sample(x, rng) for _ in range(n)]
    counts = np.bincount([d[0] for d in draws], minlength=24)
    chi2 = ((counts - n * pi) ** 2 / (n * pi)).sum()
    assert chi2 < 23 + 5 * math.sqrt(46), chi2
    a, rows, coef = draws[0]
    np.testing.assert_allclose(coef, p.eligibility(x, a)[1])

    class Uniforms:
        def __init__(self):
            self.u = [0.0, 0.99, 0.5]

        def random(self):
            return self.u.pop(0)

    q = FactoredSoftmaxPolicy((3, 1, 4), 1)
    # theta = 0: joint 0 -> 0 (u = 0); joint 1 has one value (no draw); joint 2 -> 3 (0.99).
    assert q.sample_sparse(np.array([0]), np.array([1.0]), Uniforms())[0] == 3


@pytest.mark.parametrize('shape', [(1,), (2, 0), (2.5, 2)])
def test_flat_factored_bad_shape(shape):
    with pytest.raises(ValueError, match='shape'):
        FactoredSoftmaxPolicy(shape, 2)
