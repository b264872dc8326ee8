"""A pretrained checkpoint in the learner: the transfer check, its reset, a mismatched robot."""
import dataclasses
import json
import subprocess

import numpy as np
import pytest

from btac_ros.control import pretrained
from btac_ros.control.checkpoint import save_checkpoint
from btac_ros.control.controller import LearningController
from btac_ros.control.learner_config import LearnerConfig
from btac_ros.control.learner_loop import LearnerLoop
from ros_helpers import child_env, fresh_domain, node_argv


def write_pretrained(path, cfg=None, record=None):
    """Write a pretrained checkpoint of ``cfg``'s layout with a non-zero actor."""
    cfg = cfg or LearnerConfig()
    ctl = LearningController(cfg)
    state = ctl.agent.state_dict()
    state['theta'] = np.random.default_rng(1).normal(size=state['theta'].shape)
    save_checkpoint(path, params=state, step=0, rng_state=ctl.rng.bit_generator.state,
                    config_hash=cfg.learner_hash(),
                    extra={pretrained.LAYOUT: json.dumps(cfg.layout()),
                           pretrained.PRETRAINED: json.dumps(record or {'summary': 'test'})})
    return state


class Log:
    def __init__(self):
        self.lines = []

    def __getattr__(self, level):
        return lambda msg, **kw: self.lines.append((level, msg))


def walk(loop, counts, start=0):
    """Drive a learner loop with lockstep observations whose encoder counts are ``counts``."""
    from btac_ros.control.lockstep import WHEEL_JOINT
    loop.ready = True
    for k, count in enumerate(counts, start):
        loop.joint_state(k * 0.2, int(k * 0.2e9), ['joint1', 'joint2', WHEEL_JOINT],
                         [0.0, 0.0, float(count)])
        loop.lockstep_step(k * 0.2 + 0.01)


@pytest.mark.parametrize('action', ['reset', 'warn'])
def test_a_policy_that_walks_backwards_is_reported_and_reset(tmp_path, action):
    path = tmp_path / 'pre.npz'
    theta = write_pretrained(path)['theta']
    cfg = LearnerConfig(checkpoint_path=str(path), transfer_check_steps=10,
                        on_bad_transfer=action, pretrained_exploration=1.0)
    log = Log()
    loop = LearnerLoop(cfg, send=lambda *a: None, learned=lambda *a: None, log=log)
    walk(loop, [-3 * k for k in range(10)])   # 9 learning steps, all backwards
    assert loop.ctl.transfer.verdict is None and loop.status().values['transfer'] == \
        'checking (9/10)'
    walk(loop, [-3 * k for k in range(10, 13)], start=10)
    assert loop.ctl.transfer.verdict == pretrained.BAD
    warnings = [m for level, m in log.lines if level == 'warning']
    assert len(warnings) == 1 and 'worse than chance' in warnings[0]
    status = loop.status()
    assert status.level == 'WARN' and 'worse than chance' in status.message
    actor = loop.ctl.checkpoint()['params']['theta']  # as learned: x the temperature
    if action == 'reset':
        assert loop.ctl.actor_resets == 1 and status.values['actor_resets'] == 1
        # Reset to zero at step 10; the two steps since moved only the visited rows a little.
        assert np.abs(actor).max() < 0.1 * np.abs(theta).max()
    else:
        assert loop.ctl.actor_resets == 0
        assert np.abs(actor - theta).max() < 0.1 * np.abs(theta).max()


def test_a_policy_that_walks_forwards_passes_the_check(tmp_path):
    path = tmp_path / 'pre.npz'
    write_pretrained(path)
    cfg = LearnerConfig(checkpoint_path=str(path), transfer_check_steps=5)
    log = Log()
    loop = LearnerLoop(cfg, send=lambda *a: None, learned=lambda *a: None, log=log)
    walk(loop, [4 * k for k in range(8)])
    assert loop.ctl.transfer.verdict == pretrained.OK and loop.ctl.actor_resets == 0
    assert loop.status().level == 'OK'
    assert any('better than chance' in m for _, m in log.lines)


@pytest.mark.parametrize('per_step, verdict', [(-3, pretrained.OK), (-6, pretrained.BAD)])
def test_the_check_compares_with_the_recorded_chance(tmp_path, per_step, verdict):
    # Chance -100 pulses over 20 steps, as btac pretrain records it (m): -50 over the 10 here.
    metres = LearnerConfig().metres_per_pulse
    chance = {'runs': 20, 'steps': 20, 'distance_m': -100 * metres}
    path = tmp_path / 'pre.npz'
    write_pretrained(path, record={'summary': 'test', pretrained.CHANCE: chance})
    cfg = LearnerConfig(checkpoint_path=str(path), transfer_check_steps=10)
    log = Log()
    loop = LearnerLoop(cfg, send=lambda *a: None, learned=lambda *a: None, log=log)
    assert loop.ctl.transfer.chance == pytest.approx(-50)
    assert loop.status().values['transfer_chance_m'] == f'{-50 * metres:.4f}'
    walk(loop, [per_step * k for k in range(12)])   # 10 learning steps and one more
    assert loop.ctl.transfer.verdict == verdict
    assert loop.ctl.actor_resets == (verdict == pretrained.BAD)
    assert any(f'chance ({-50 * metres:.3f} m)' in m or f'(chance {-50 * metres:.3f} m)' in m
               for _, m in log.lines)


def test_chance_units_scale_with_the_steps_and_default_to_zero():
    record = {pretrained.CHANCE: {'runs': 4, 'steps': 200, 'distance_m': -0.1}}
    assert pretrained.chance_units(record, 100, 0.01) == pytest.approx(-5.0)
    assert pretrained.chance_units({'summary': 'old'}, 100, 0.01) == 0.0
    assert pretrained.chance_units(None, 100, 0.01) == 0.0
    check = pretrained.TransferCheck(2, chance=3.0)
    assert check.add(1) is None and check.add(1) == pretrained.BAD   # 2 < 3
    check = pretrained.TransferCheck(1, chance=-3.0)
    assert check.add(0) == pretrained.NO_PROGRESS   # exactly zero: no progress, not chance


def test_an_ordinary_checkpoint_is_no_transfer(tmp_path):
    cfg = LearnerConfig(checkpoint_path=str(tmp_path / 'own.npz'))
    loop = LearnerLoop(cfg, send=lambda *a: None, learned=lambda *a: None, log=Log())
    walk(loop, range(5))
    loop.save()
    again = LearnerLoop(cfg, send=lambda *a: None, learned=lambda *a: None, log=Log())
    assert again.ctl.pretrained is None and again.ctl.transfer is None
    assert again.resume_note.startswith('resumed from')


def test_a_checkpoint_for_another_robot_is_one_line_exit_2(tmp_path):
    path = tmp_path / 'pre.npz'
    write_pretrained(path)   # two joints in [-0.5, 0.5]
    env = child_env(fresh_domain(), tmp_path)
    out = subprocess.run(node_argv('learner_node', checkpoint_path=path,
                                   joint_low='[-0.2, -0.5]', joint_high='[0.8, 0.5]'),
                         env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert 'made for another learner set-up' in lines[0]
    assert 'joint_low [-0.5, -0.5] there, [-0.2, -0.5] here' in lines[0]


def test_a_policy_that_never_moves_is_no_better_than_chance(tmp_path):
    path = tmp_path / 'pre.npz'
    write_pretrained(path)
    cfg = LearnerConfig(checkpoint_path=str(path), transfer_check_steps=5)
    log = Log()
    loop = LearnerLoop(cfg, send=lambda *a: None, learned=lambda *a: None, log=log)
    walk(loop, [0] * 8)   # 0.000 m: the wheel never turned
    assert loop.ctl.transfer.verdict == pretrained.NO_PROGRESS and loop.ctl.actor_resets == 1
    assert not any('better than chance' in m and 'no better' not in m for _, m in log.lines)
    (warning,) = [m for level, m in log.lines if level == 'warning']
    assert 'no progress (0.000 m)' in warning and 'wheel_encoder reach the learner' in warning
    assert loop.status().level == 'WARN' and 'made no progress' in loop.status().message


@pytest.mark.parametrize('t0, steps', [(3.0, 2000), (8.0, 7), (1.0, 50)])
def test_the_temperature_never_goes_below_1_and_falls_to_1(t0, steps):
    schedule = pretrained.Temperature(t0, steps)
    temps = np.array([schedule.at(t) for t in range(steps + 20)])
    assert temps[0] == t0 and np.all(temps >= 1.0) and np.all(np.diff(temps) <= 0)
    assert np.all(temps[steps:] == 1.0)
    # A half cosine: halfway at half the steps.
    assert schedule.at(steps / 2) == pytest.approx(1 + (t0 - 1) / 2)
    assert pretrained.Temperature(2.5, 0).at(10 ** 6) == 2.5  # 0 steps: T0 for good


def test_the_temperature_returns_to_the_policy_as_learned(tmp_path):
    """With nothing to learn (the wheel never turns: delta = 0), the actor ends as loaded."""
    path = tmp_path / 'pre.npz'
    theta = write_pretrained(path)['theta']
    cfg = LearnerConfig(checkpoint_path=str(path), pretrained_exploration=4.0,
                        pretrained_exploration_steps=10, transfer_check_steps=0)
    loop = LearnerLoop(cfg, send=lambda *a: None, learned=lambda *a: None, log=Log())
    ctl = loop.ctl
    np.testing.assert_allclose(ctl.agent.state_dict()['theta'], theta / 4.0)
    temps = []
    for k in range(16):
        walk(loop, [0], start=k)
        temps.append(ctl.temperature)
        # The checkpoint always holds theta as learned.
        np.testing.assert_allclose(ctl.checkpoint()['params']['theta'], theta)
    assert min(temps) >= 1.0 and np.all(np.diff(temps) <= 0) and temps[-1] == 1.0
    assert ctl.schedule is None and ctl.agent.alpha_pi == cfg.alpha_pi
    np.testing.assert_allclose(ctl.agent.state_dict()['theta'], theta, rtol=1e-12)


def test_a_loaded_checkpoints_first_commands_are_the_policy_at_its_temperature(tmp_path):
    path = tmp_path / 'pre.npz'
    theta = write_pretrained(path)['theta']

    def commands(cfg, temperature=None):
        ctl = LearningController(cfg)
        if temperature is None:
            from btac_ros.control.checkpoint import load_checkpoint
            ctl.restore(load_checkpoint(path, config_hash=cfg.learner_hash(),
                                        shapes=ctl.param_shapes(), layout=cfg.layout()))
        else:  # by hand: the policy with theta / T
            ctl.agent.load_state_dict({**ctl.agent.state_dict(), 'theta': theta / temperature})
        ctl.learning = False
        return [ctl.act(0, np.zeros(2))[0].tolist() for _ in range(40)]

    cfg = LearnerConfig(checkpoint_path=str(path), seed=3)
    loaded = commands(cfg)
    assert loaded == commands(cfg, cfg.pretrained_exploration)
    assert loaded != commands(cfg, 1.0)  # the test can tell the temperatures apart
    hotter = dataclasses.replace(cfg, pretrained_exploration=6.0)
    assert commands(hotter) == commands(cfg, 6.0)


def test_a_restart_during_the_schedule_resumes_it(tmp_path):
    path = tmp_path / 'pre.npz'
    write_pretrained(path)
    own = tmp_path / 'own.npz'
    cfg = LearnerConfig(checkpoint_path=str(path), pretrained_exploration_steps=20,
                        transfer_check_steps=0)
    loop = LearnerLoop(cfg, send=lambda *a: None, learned=lambda *a: None, log=Log())
    walk(loop, [2 * k for k in range(8)])
    learned = loop.ctl.checkpoint()['params']['theta']
    loop.cfg = dataclasses.replace(cfg, checkpoint_path=str(own))
    assert loop.save()[0]
    again = LearnerLoop(dataclasses.replace(cfg, checkpoint_path=str(own)), send=lambda *a: None,
                        learned=lambda *a: None, log=Log())
    assert again.ctl.pretrained is None and again.ctl.explored == loop.ctl.explored == 7
    assert again.ctl.temperature == loop.ctl.temperature > 1.0
    np.testing.assert_allclose(again.ctl.checkpoint()['params']['theta'], learned)


def test_bad_temperatures_name_the_field():
    from btac_ros.control.learner_config import ConfigError
    for bad in (0.5, 0.0, float('inf'), 'hot'):
        with pytest.raises(ConfigError, match='pretrained_exploration'):
            LearnerConfig(pretrained_exploration=bad)
    with pytest.raises(ConfigError, match='pretrained_exploration_steps'):
        LearnerConfig(pretrained_exploration_steps=-1)
