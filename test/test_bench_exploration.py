"""benchmarks/bench_exploration.py: its arm syntax, the decay mechanism and --reseed."""
import argparse
import importlib.util
import pathlib

import numpy as np
import pytest

from btac_ros.cli.robot_life import live, make_controller
from btac_ros.control import pretrained
from btac_ros.control.checkpoint import save_checkpoint

PATH = pathlib.Path(__file__).resolve().parents[1] / 'benchmarks' / 'bench_exploration.py'
spec = importlib.util.spec_from_file_location('bench_exploration', PATH)
bench = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bench)


def test_an_arm_is_a_schedule_and_mechanisms():
    text, sched, extra = bench.arm('3:2000+decay=0.001+fade=1:0:1500')
    assert (text, sched) == ('3:2000+decay=0.001+fade=1:0:1500', (3.0, 2000, 1.0))
    assert extra == {'decay': (0.001,), 'fade': (1.0, 0.0, 1500.0)}


@pytest.mark.parametrize('text', ['3', '3:2000+decay=1:2', '3:2000+nothing=1', '3:x'])
def test_a_bad_arm_is_refused_naming_the_syntax(text):
    with pytest.raises(argparse.ArgumentTypeError, match='an arm is T0:N'):
        bench.arm(text)


@pytest.fixture(scope='module')
def checkpoint(tmp_path_factory):
    """Return a pretrained checkpoint of Robot A: a short life from scratch, so marked."""
    ctl = make_controller('a', 3)
    live(ctl, 'a', 500, 3, 50)
    path = tmp_path_factory.mktemp('ckpt') / 'checkpoint.npz'
    kwargs = ctl.checkpoint()
    kwargs['extra'][pretrained.PRETRAINED] = '{"robot": "a"}'
    save_checkpoint(path, **{**kwargs, 'step': 0})
    return path


def test_decay_shrinks_every_actor_weight_after_each_step(checkpoint):
    ctl = make_controller('a', 0, checkpoint=checkpoint, pretrained_exploration=1.0,
                          pretrained_exploration_steps=0)
    ctl.learning = False  # only the decay moves the weights
    before = pretrained.actor_weights(ctl.agent).copy()
    assert np.abs(before).max() > 0
    bench.prepare(ctl, (1.0, 0, 1.0), {'decay': (0.25,)})
    ctl.act(0, np.zeros(2))
    ctl.act(0, np.zeros(2))
    np.testing.assert_allclose(pretrained.actor_weights(ctl.agent), before * 0.75 ** 2)


def test_reseed_keeps_the_start_pose_and_changes_the_learner_seed():
    arm = ('scratch', None, None)
    same = bench.run_arm(('a', None, arm, 500, 1, 30, 0))
    reseeded = bench.run_arm(('a', None, arm, 500, 1, 30, 7))
    expected = live(make_controller('a', 8), 'a', 500, 1, 30)  # learner seed 1 + 7, pose 1
    np.testing.assert_array_equal(reseeded, expected)
    assert not np.array_equal(same, reseeded)
