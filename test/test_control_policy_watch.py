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
    watch = PolicyWatch(window=50, probes=10)
    x = (np.array([1, 3]), np.array([1.0, 0.5]))
    for step in range(1, 50):
        assert watch.add(policy, x, 2, 1.0, step) is None
    window = watch.add(policy, x, 2, 1.0, 50)
    assert window == watch.last and window.step == 50 and window.units == 100
    assert window.entropy == pytest.approx(math.log(64))
    assert window.change is None and window.changing is None  # nothing to compare yet
    for step in range(51, 101):
        window = watch.add(policy, x, 0, 1.0, step)
    assert window.step == 100 and window.change == 0.0 and window.changing is False


def test_a_policy_that_moves_is_changing_and_a_sure_one_has_no_entropy():
    policy = BinaryTreePolicy.ordered(64, 5)
    watch, rng = PolicyWatch(window=200), np.random.default_rng(1)
    x = (np.array([2]), np.array([1.0]))
    for step in range(1, 201):
        watch.add(policy, x, 0, 1.0, step)
    policy.theta[:] = rng.normal(scale=2.0, size=policy.theta.shape)
    for step in range(201, 401):
        window = watch.add(policy, x, 0, 1.0, step)
    # Probe actions a ~ uniform: E[ln(1/64) - ln pi_end(a)] = KL(uniform || pi_end) > 0.
    assert window.change > 0.1 > CHANGING and window.changing
    policy.theta[:] = 50.0 * np.sign(policy.theta)  # every node sure of its branch
    for step in range(401, 601):
        window = watch.add(policy, x, 0, 1.0, step)
    assert window.entropy < 1e-9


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
