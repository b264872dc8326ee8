"""The learner's windows: progress, temperature, an entropy and a policy-change estimate."""
import math

import numpy as np
import pytest

from btac_ros.control.learner_config import LearnerConfig
from btac_ros.control.learner_loop import LearnerLoop
from btac_ros.control.policy_watch import CHANGING, PolicyWatch
from btac_ros.core.tree_policy import BinaryTreePolicy
from test_control_pretrained import Log, walk


def test_a_uniform_policy_has_entropy_ln_m_and_does_not_change():
    policy = BinaryTreePolicy.ordered(64, 5)  # theta = 0: every action 1/64
    watch, rng = PolicyWatch(window=50), np.random.default_rng(0)
    x = (np.array([1, 3]), np.array([1.0, 0.5]))
    for step in range(1, 50):
        assert watch.add(policy, x, int(rng.integers(64)), 2, 1.0, step) is None
    window = watch.add(policy, x, 7, 2, 1.0, 50)
    assert window == watch.last and window.step == 50 and window.units == 100
    assert window.entropy == pytest.approx(math.log(64)) and window.change == 0.0
    assert not window.changing


def test_a_policy_that_moves_during_the_window_is_changing():
    policy = BinaryTreePolicy.ordered(64, 5)
    watch, rng = PolicyWatch(window=200), np.random.default_rng(1)
    x = (np.array([0, 2]), np.array([1.0, 1.0]))
    for step in range(1, 200):
        a, _, _ = policy.sample_sparse(*x, rng)
        watch.add(policy, x, a, 0, 1.0, step)
    policy.theta[:] = rng.normal(scale=2.0, size=policy.theta.shape)
    window = watch.add(policy, x, 0, 0, 1.0, 200)
    # E over uniform a of ln(1/64) - ln pi_end(a) = KL(uniform || pi_end) > 0.
    assert window.change > 0.1 > CHANGING and window.changing


def test_diagnostics_and_summary_report_the_windows():
    loop = LearnerLoop(LearnerConfig(), send=lambda *a: None, learned=lambda *a: None,
                       log=Log())
    assert 'policy_changing' not in loop.status().values
    assert loop.status().values['temperature'] == '1.000'
    walk(loop, [3 * k for k in range(402)])  # 401 learning steps: two windows
    values = loop.status().values
    assert values['distance_200_steps_m'] == f'{600 * 3e-2 * math.pi / 200:.4f}'
    assert float(values['policy_entropy_nats']) > 0 and values['policy_changing'] in ('yes', 'no')
    windows = loop.summary()['windows']
    assert [w['step'] for w in windows] == [200, 400]
    assert windows[1]['distance_m'] == windows[0]['distance_m'] > 0
    assert all(w['temperature'] == 1.0 for w in windows)
