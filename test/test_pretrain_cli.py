"""btac pretrain: the held-out rule, the checkpoint the learner loads, resume, local == ray."""
import hashlib
import json

import numpy as np
import pytest

from btac_ros.cli import main
from btac_ros.control.checkpoint import load_checkpoint
from btac_ros.control.learner_loop import LearnerLoop
from btac_ros.cli import pretrain_cli
from btac_ros.cli.robot_life import robot_config
from btac_ros.robots import crawler
from btac_ros.robots.variants import HELD_OUT

SMALL = ['--learners', '2', '--variants', '2', '--steps', '40', '--validation-runs', '2',
         '--validation-steps', '30', '--chance-runs', '2', '--no-progress']


def pretrain(out, *extra):
    assert main(['pretrain', '--robot', 'a', '--out', str(out), *SMALL, *extra]) == 0
    return hashlib.sha256((out / 'checkpoint.npz').read_bytes()).hexdigest()


@pytest.fixture(scope='module')
def reference(tmp_path_factory):
    """One small in-process pretraining; every robot built records its variant seed."""
    out = tmp_path_factory.mktemp('pretrain')
    seen = []
    init = crawler.CrawlerSim.__init__

    def recording(self, *args, variant=0, **kw):
        seen.append(variant)
        init(self, *args, variant=variant, **kw)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(crawler.CrawlerSim, '__init__', recording)
        digest = pretrain(out, '--jobs', '1')
    return out, digest, seen


def test_pretraining_never_builds_a_held_out_robot(reference):
    _, _, seen = reference
    # 2 learners x 2 variants, then 3 candidates x 2 validation variants, then 2 chance runs.
    assert len(seen) == 2 * 2 + 3 * 2 + 2
    assert all(0 < v < HELD_OUT for v in seen)
    assert sorted(set(seen)) == [1, 2, 3, 4, 500, 501]


def test_no_argument_reaches_the_held_out_robots(tmp_path, capsys):
    code = main(['pretrain', '--out', str(tmp_path), '--learners', '250', '--variants', '2',
                 '--no-progress'])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'held out' in err[0]
    assert main(['pretrain', '--out', str(tmp_path), '--validation-runs', '501',
                 '--no-progress']) == 2
    assert main(['pretrain', '--out', str(tmp_path), '--chance-runs', '501',
                 '--no-progress']) == 2


def test_chance_is_the_mean_of_learners_from_scratch_over_the_checks_steps(reference):
    out, _, _ = reference
    chance = json.loads((out / 'pretrain.json').read_text())['chance']
    steps = robot_config('a').transfer_check_steps
    assert (chance['runs'], chance['steps']) == (2, steps)
    runs = pretrain_cli.plan_chance('a', 2, 0)
    assert [r.params for r in runs] == [None, None]   # from scratch
    pulses = [pretrain_cli.run_one(r)[1][0] for r in runs]
    assert chance['distance_m'] == pytest.approx(np.mean(pulses)
                                                 * robot_config('a').metres_per_pulse)
    cfg = robot_config('a', checkpoint_path=str(out / 'checkpoint.npz'))
    loop = LearnerLoop(cfg, send=None, learned=None, log=None)
    assert loop.ctl.transfer.chance * cfg.metres_per_pulse == pytest.approx(chance['distance_m'])


def test_the_checkpoint_loads_in_the_learner_node_loop_at_step_zero(reference, tmp_path):
    out, _, _ = reference
    record = json.loads((out / 'pretrain.json').read_text())
    assert record['written'] in ('learner0', 'learner1', 'average')
    assert set(record['validation_pulses']) == {'learner0', 'learner1', 'average'}
    cfg = robot_config('a', checkpoint_path=str(out / 'checkpoint.npz'), steps_csv='')
    log = []

    class Log:
        def __getattr__(self, level):
            return lambda msg, **kw: log.append(msg)

    loop = LearnerLoop(cfg, send=lambda *a: None, learned=lambda *a: None, log=Log())
    assert loop.resume_note.startswith(f'pretrained policy from {out / "checkpoint.npz"}')
    assert loop.ctl.step_count == 0 and loop.ctl.transfer is not None
    ckpt = load_checkpoint(out / 'checkpoint.npz', config_hash=cfg.learner_hash(),
                           shapes=loop.ctl.param_shapes())
    t0 = cfg.pretrained_exploration
    assert t0 > 1 and loop.ctl.temperature == t0  # the default schedule starts hot
    np.testing.assert_allclose(loop.ctl.agent.state_dict()['theta'], ckpt['params']['theta'] / t0)


def test_pretrained_exploration_divides_the_actor_weights_at_load(reference):
    out, _, _ = reference
    path = str(out / 'checkpoint.npz')
    loops = [LearnerLoop(robot_config('a', checkpoint_path=path, pretrained_exploration=t),
                         send=None, learned=None, log=None) for t in (1.0, 4.0)]
    theta = [loop.ctl.agent.state_dict()['theta'] for loop in loops]
    assert np.abs(theta[0]).max() > 0
    np.testing.assert_allclose(theta[1], theta[0] / 4.0)


def test_resume_and_two_workers_write_the_same_bytes(reference, tmp_path):
    out, digest, _ = reference
    assert pretrain(tmp_path / 'two', '--jobs', '2') == digest
    # Resume: one finished training run stays, the rest is run again.
    parts = sorted((tmp_path / 'two' / 'parts').glob('*.npz'))
    for part in parts[1:]:
        part.unlink()
    (tmp_path / 'two' / 'checkpoint.npz').unlink()
    assert pretrain(tmp_path / 'two', '--jobs', '1') == digest


def test_ray_writes_the_same_bytes_as_local(reference, tmp_path, ray_instance):
    _, digest, _ = reference
    assert pretrain(tmp_path / 'ray', '--executor', 'ray', '--jobs', '2') == digest


def test_average_is_the_mean_of_dense_learners_and_none_for_sparse():
    a = {'w': np.array([1.0, 3.0]), 'theta': np.array([[2.0]])}
    b = {'w': np.array([3.0, 5.0]), 'theta': np.array([[4.0]])}
    mean = pretrain_cli.average([a, b])
    np.testing.assert_array_equal(mean['w'], [2.0, 4.0])
    assert pretrain_cli.average([{**a, 'theta_nodes': np.zeros(0)}, b]) is None


def test_default_training_is_more_variants_than_three_of_the_same_steps():
    # The steps per learner of 3 x 3000 and 3 x 5000; chosen on validation variants
    # (docs/pretraining.md).
    assert pretrain_cli.default_training('a') == (9, 1000)
    assert pretrain_cli.default_training('b') == (9, 1000)
    assert pretrain_cli.default_training('c') == (6, 2500)


def test_the_default_training_is_what_a_run_without_options_records(tmp_path, monkeypatch):
    monkeypatch.setattr(pretrain_cli, 'SHORT_STEPS', 20)  # a short run; the variants as shipped
    args = ['pretrain', '--robot', 'a', '--out', str(tmp_path), '--learners', '1',
            '--validation-runs', '1', '--validation-steps', '10', '--no-progress', '--jobs', '1']
    assert main(args) == 0
    record = json.loads((tmp_path / 'pretrain.json').read_text())
    assert (record['variants'], record['steps']) == (9, 20)
    assert len(record['training_variants'][0]) == 9
