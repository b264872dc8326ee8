"""Node configs: defaults, YAML files, one-line errors naming the parameter."""
import dataclasses
import pathlib

import pytest
import yaml

from btac_ros.control.config import (ConfigError, from_values, LEARNER_PARAMS, LearnerConfig,
                                     SIMULATOR_PARAMS, SimulatorConfig)

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _plain(v):
    return list(v) if isinstance(v, tuple) else v


@pytest.mark.parametrize('name, params, cls', [('learner', LEARNER_PARAMS, LearnerConfig),
                                               ('simulator', SIMULATOR_PARAMS, SimulatorConfig)])
def test_yaml_table_and_dataclass_agree(name, params, cls):
    data = yaml.safe_load((ROOT / 'config' / f'{name}.yaml').read_text())
    ros = data[name]['ros__parameters']
    table = {p.name: p.default for p in params}
    fields = {f.name: _plain(f.default) for f in dataclasses.fields(cls)}
    assert ros == table == fields
    assert all(p.description for p in params)
    cls()  # the defaults are valid


@pytest.mark.parametrize('name, value, words', [
    ('alpha_v', -1.0, 'finite number > 0'),
    ('alpha_pi', float('nan'), 'finite number > 0'),
    ('gamma', 1.5, '[0, 1]'),
    ('lambda_pi', -0.1, '[0, 1]'),
    ('positions', 1, '>= 2'),
    ('positions', 8.0, 'integer'),
    ('joints', ['joint1'], '2 joint names'),
    ('joints', ['j', 'j'], 'distinct'),
    ('joint_low', [0.0, float('inf')], 'finite'),
    ('joint_high', [-1.0, 1.0], 'exceed joint_low'),
    ('mode', 'fast', "'lockstep'"),
    ('algorithm', 'sarsa', "'btac'"),
    ('tree_layout', 'random', "'alternating'"),
    ('state', 'index', "'commanded'"),
    ('encoder_bits', 8, '16'),
    ('reward_max', -200, 'exceed reward_min'),
    ('max_pulses_per_step', 0, '>= 1'),
    ('seed', -1, '>= 0'),
    ('checkpoint_interval', -5, '>= 0'),
    ('stale_timeout', 0.0, '> 0'),
    ('max_step_change', -0.1, '>= 0'),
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


@pytest.mark.parametrize('name, value', [('robot', 'c'), ('mode', 'x'), ('physics_hz', 0.0),
                                         ('control_period', 0.201), ('servo_speed', -1.0),
                                         ('encoder_bits', 64), ('publish_rate', float('inf')),
                                         ('seed', 1.5)])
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
