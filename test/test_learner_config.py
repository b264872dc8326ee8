"""Learner and simulator configs: the paper's settings, N joints, one-line errors."""
import pytest

from btac_ros.control.learner_config import (ConfigError, from_values, LEARNER_PARAMS,
                                             LearnerConfig, LIVE_PARAMS)
from btac_ros.core.settings import PAPER_ROBOT
from btac_ros.control.simulator_config import SimulatorConfig


def test_rates_default_to_the_paper_sec5_values():
    cfg = LearnerConfig()
    for name in ('gamma', 'alpha_v', 'alpha_pi', 'lambda_v', 'lambda_pi'):
        assert getattr(cfg, name) == getattr(PAPER_ROBOT, name)
        assert 'sec. 5' in next(p.description for p in LEARNER_PARAMS if p.name == name)
    assert set(LIVE_PARAMS) >= {'alpha_pi', 'max_step_change', 'stale_timeout'}
    assert not {'joints', 'positions', 'algorithm', 'tree_layout', 'state_coding',
                'checkpoint_path'} & set(LIVE_PARAMS)


@pytest.mark.parametrize('name, value, words', [
    ('alpha_v', -1.0, 'finite number > 0'),
    ('alpha_pi', float('nan'), 'finite number > 0'),
    ('gamma', 1.5, '[0, 1]'),
    ('lambda_pi', -0.1, '[0, 1]'),
    ('positions', 1, '>= 2'),
    ('positions', 8.0, 'integer'),
    ('positions', [8, 8, 8], 'one value per joint (2)'),
    ('joints', [], '1 to 32'),
    ('joints', [f'j{i}' for i in range(33)], '1 to 32'),
    ('joints', ['j', 'j'], 'distinct'),
    ('joints', ['j', ''], 'non-empty'),
    ('joint_low', [0.0, float('inf')], 'finite'),
    ('joint_low', [-0.5], 'one angle per joint (2)'),
    ('joint_high', [-1.0, 1.0], 'exceed joint_low'),
    ('mode', 'fast', "'lockstep'"),
    ('algorithm', 'sarsa', "'btac'"),
    ('tree_layout', 'random', "'alternating'"),
    ('state_coding', 'dense', "'tiles'"),
    ('state', 'index', "'commanded'"),
    ('encoder_bits', 8, '16'),
    ('reward_max', -200, 'exceed reward_min'),
    ('max_pulses_per_step', 0, '>= 1'),
    ('seed', -1, '>= 0'),
    ('checkpoint_interval', -5, '>= 0'),
    ('stale_timeout', 0.0, '> 0'),
    ('max_step_change', -0.1, '>= 0'),
    ('max_actor_mb', 0.0, '> 0'),
    ('control_period', True, '> 0'),
])
def test_learner_bad_value_names_the_parameter(name, value, words):
    with pytest.raises(ConfigError) as err:
        from_values(LearnerConfig, {name: value})
    msg = str(err.value)
    assert err.value.name == name
    assert msg.startswith(f"invalid parameter '{name}': ")
    assert words in msg
    assert '\n' not in msg


def test_n_joints_with_mixed_positions():
    names = [f'j{i}' for i in range(3)]
    cfg = from_values(LearnerConfig, {'joints': names, 'positions': [3, 8, 5],
                                      'joint_low': [-1, -1, -1], 'joint_high': [1, 1, 1]})
    assert cfg.n_joints == 3 and cfg.positions == (3, 8, 5)
    one = LearnerConfig(joints=tuple(names), positions=4, joint_low=(-1,) * 3,
                        joint_high=(1,) * 3)
    assert one.positions == (4, 4, 4)


def test_a_flat_actor_over_the_memory_limit_is_refused_naming_the_estimate():
    names = [f'j{i}' for i in range(8)]
    with pytest.raises(ConfigError) as err:
        from_values(LearnerConfig, {'joints': names, 'algorithm': 'flat',
                                    'joint_low': [-1.0] * 8, 'joint_high': [1.0] * 8})
    assert err.value.name == 'max_actor_mb'
    assert 'estimated' in str(err.value) and 'MB' in str(err.value)


@pytest.mark.parametrize('name, value', [('robot', 'z'), ('mode', 'x'), ('physics_hz', -1.0),
                                         ('control_period', 0.201), ('servo_speed', -1.0),
                                         ('encoder_bits', 64), ('publish_rate', float('inf')),
                                         ('seed', 1.5), ('variant_scale', 2.0),
                                         ('variant_scale', 0.0)])
def test_simulator_bad_value_names_the_parameter(name, value):
    with pytest.raises(ConfigError) as err:
        from_values(SimulatorConfig, {name: value})
    assert err.value.name == name


def test_from_values_takes_ints_for_floats_and_rejects_unknown_names():
    cfg = from_values(LearnerConfig, {'alpha_v': 1, 'joint_low': [-1, -1]})
    assert cfg.alpha_v == 1.0 and isinstance(cfg.alpha_v, float)
    assert cfg.joint_low == (-1.0, -1.0)
    with pytest.raises(ConfigError, match="'alpha'"):
        from_values(LearnerConfig, {'alpha': 0.1})


def test_learner_hash_covers_shape_fields_only():
    base = LearnerConfig().learner_hash()
    assert LearnerConfig(alpha_pi=0.5, checkpoint_path='x').learner_hash() == base
    assert LearnerConfig(algorithm='flat').learner_hash() != base
    assert LearnerConfig(positions=4).learner_hash() != base


def test_metres_per_pulse_is_the_paper_wheel():
    # 3 cm wheel, 200 pulses per revolution: 1000 pulses are about 47 cm (paper: "about 50").
    assert LearnerConfig().metres_per_pulse * 1000 == pytest.approx(0.4712, abs=1e-4)


def test_simulator_variant_scale_is_for_held_out_variants():
    assert from_values(SimulatorConfig, {'variant': 1000, 'variant_scale': 2}).variant_scale == 2
    with pytest.raises(ConfigError, match='held-out variants') as err:
        from_values(SimulatorConfig, {'variant': 999, 'variant_scale': 2.0})
    assert err.value.name == 'variant_scale'


def test_simulator_physics_rate_defaults_to_the_robots_own():
    assert SimulatorConfig(robot='a').physics_hz == 240.0
    assert SimulatorConfig(robot='c').physics_hz == 120.0
    assert SimulatorConfig(robot='c', physics_hz=240.0).physics_hz == 240.0
