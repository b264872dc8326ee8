"""``btac robot``: golden 2-joint rows, state coding, tree layout, speed metric, bad options."""
import csv
import dataclasses
import hashlib

import numpy as np
import pytest

from btac_ros.cli import main
from btac_ros.core.settings import PAPER_ROBOT, ROBOT_PROFILES
from btac_ros.core.state_coding import state_point
from btac_ros.core.tile_coding import TileCoder
from btac_ros.cli import robot_cli

# SHA-256 of distance.csv of `btac robot --robots a,b --algorithms btac,flat,random --runs 2
# --steps 300 --jobs 1 --no-plot`, taken from the code before the N-joint and settings changes.
GOLDEN_DISTANCE_SHA256 = '161393d1990d7b3d282dbd44e9017e9a6a5764aa3ed63dcd35644f9b075a120c'


def test_two_joint_distance_csv_is_unchanged(tmp_path, capsys):
    argv = ['robot', '--robots', 'a,b', '--algorithms', 'btac,flat,random', '--runs', '2',
            '--steps', '300', '--jobs', '1', '--no-plot', '--out', str(tmp_path)]
    assert main(argv) == 0
    assert 'robot b random' in capsys.readouterr().out
    digest = hashlib.sha256((tmp_path / 'distance.csv').read_bytes()).hexdigest()
    assert digest == GOLDEN_DISTANCE_SHA256
    assert not (tmp_path / 'distance.png').exists()


def test_64_joint_states_get_independent_features():
    coder = TileCoder()
    points = [state_point((i, j), 8) for i in range(8) for j in range(8)]
    x = np.array([coder.features(p) for p in points])
    assert np.linalg.matrix_rank(x) == 64
    # Only indices 3 and 4 share a cell of the 7 x 7 grid; the 2 x 2 grid splits them.
    cells7 = [coder.tile_coords(state_point((i, 0), 8))[-1][0] for i in range(8)]
    assert cells7 == [0, 1, 2, 3, 3, 4, 5, 6]
    assert coder.tile_coords(state_point((3, 0), 8))[1][0] == 0
    assert coder.tile_coords(state_point((4, 0), 8))[1][0] == 1


def test_btac_tree_alternates_joint1_joint2():
    agent, _ = robot_cli.make_learner('btac', np.random.default_rng(0))
    policy = agent.policy
    i1, i2 = np.divmod(np.arange(64), 8)
    # Layer d of the path decides the upper or lower half of the remaining values of joint
    # 1 (d even) or joint 2 (d odd): the branch bits spell i1 and i2 interleaved.
    assert np.all(policy.path_len == 6)
    bits = 1 - policy.path_y.astype(int)  # branch 1 = lower half
    np.testing.assert_array_equal(bits[:, 0] * 4 + bits[:, 2] * 2 + bits[:, 4], i1)
    np.testing.assert_array_equal(bits[:, 1] * 4 + bits[:, 3] * 2 + bits[:, 5], i2)
    flat, _ = robot_cli.make_learner('flat', np.random.default_rng(0))
    assert flat.policy.n_actions == 64
    assert agent.gamma == 0.9 and agent.alpha_pi == 0.1


def test_layouts_and_settings_reach_the_learner():
    seq, _ = robot_cli.make_learner('btac-sequential', np.random.default_rng(0))
    bits = 1 - seq.policy.path_y.astype(int)
    np.testing.assert_array_equal(bits[:, 0] * 4 + bits[:, 1] * 2 + bits[:, 2],
                                  np.arange(64) // 8)
    fac, _ = robot_cli.make_learner('btac-factored', np.random.default_rng(0))
    assert fac.policy.n_nodes == 14 and len(fac.policy.structure.roots) == 2
    tuned = dataclasses.replace(PAPER_ROBOT, alpha_pi=0.3, lambda_v=0.5)
    agent, _ = robot_cli.make_learner('flat', np.random.default_rng(0), tuned)
    assert agent.alpha_pi == 0.3 and agent.critic.lambda_v == 0.5


def test_sweep_starts_the_longest_tasks_first():
    steps = {'a': 100, 'b': 100}
    tasks = robot_cli.make_tasks(('a', 'b'), ('btac', 'flat'), [0], steps)
    assert tasks[0][:2] == ('b', 'flat') and tasks[-1][:2] == ('a', 'gait')
    costs = [robot_cli.task_cost(t) for t in tasks]
    assert costs == sorted(costs, reverse=True)


def test_trailing_speed_and_first_crossing():
    curve = np.concatenate([np.zeros(300), np.arange(1, 301) * 2.0])  # 0, then 2 per step
    speed = robot_cli.trailing_speed(curve, window=200)
    assert speed[0] == 0.0 and speed[-1] == 2.0
    # Speed >= 1 once 100 of the last 200 steps moved: step 300 + 100.
    assert robot_cli.first_step_above(curve, 1.0, window=200) == 400
    assert robot_cli.first_step_above(curve, 3.0, window=200) is None
    assert robot_cli.first_step_above(curve[:100], 0.0, window=200) is None
    assert robot_cli.last_distance(curve, last=100) == 200.0
    assert robot_cli.last_distance(curve[:50], last=100) == 0.0


@pytest.mark.parametrize('argv, what', [
    (['--steps', '0'], '--steps'),
    (['--runs', '-1'], '--runs'),
    (['--jobs', '0'], '--jobs'),
    (['--seed', '-3'], '--seed'),
    (['--robots', 'a,x'], '--robots'),
    (['--robots', ''], '--robots'),
    (['--algorithms', 'btac,btac'], '--algorithms'),
    (['--settings', 'best'], '--settings'),
    (['--executor', 'dask'], '--executor'),
    (['--variant-scale', '0'], '--variant-scale'),
])
def test_bad_options_one_line_exit_2(capsys, tmp_path, argv, what):
    with pytest.raises(SystemExit) as exc:
        main(['robot', '--out', str(tmp_path / 'o')] + argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('btac robot: error: ') and what in err


@pytest.mark.parametrize('seed, first', [([], 0), (['--variant-seed', '999'], 999)])
def test_a_variant_scale_without_held_out_variants_is_one_line_exit_2(capsys, tmp_path, seed,
                                                                       first):
    assert main(['robot', '--out', str(tmp_path / 'o'), '--variant-scale', '2'] + seed) == 2
    err = capsys.readouterr().err
    assert err == 'btac robot: error: --variant-scale: variant scale 2 is for held-out ' \
        f'variants (1000 and up) only, not variant {first}\n'


def test_out_is_a_file_one_line_exit_2(capsys, tmp_path):
    (tmp_path / 'f').write_text('x')
    assert main(['robot', '--out', str(tmp_path / 'f')]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and '--out' in err


def test_short_end_to_end_run_with_a_profile(capsys, tmp_path):
    out = tmp_path / 'out'
    profile = sorted(ROBOT_PROFILES)[-1]
    argv = ['robot', '--steps', '12', '--runs', '2', '--jobs', '1', '--seed', '4',
            '--settings', profile, '--out', str(out)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert 'robot a btac' in text and 'robot b flat' in text and 'half' in text
    assert f'{profile} settings' in text
    with open(out / 'distance.csv') as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ['robot', 'algorithm', 'seed', 'step', 'distance_cm']
    assert len(rows) == 2 * (2 * 2 + 1) * 12
    assert {r['algorithm'] for r in rows} == {'btac', 'flat', 'gait'}
    assert {r['seed'] for r in rows if r['algorithm'] == 'btac'} == {'4', '5'}
    assert (out / 'distance.png').stat().st_size > 10_000
    # Same seed, other process layout: identical distances.
    again = robot_cli.run_sweep(('a',), ('btac',), [4], 12, jobs=2,
                                settings=ROBOT_PROFILES[profile])
    btac_a4 = [float(r['distance_cm']) for r in rows
               if (r['robot'], r['algorithm'], r['seed']) == ('a', 'btac', '4')]
    cm = again[('a', 'btac', 4, 12)] * robot_cli.CM_PER_PULSE
    np.testing.assert_allclose(cm, btac_a4, atol=1e-4)


def test_random_reference_and_layouts_run():
    results = robot_cli.run_sweep(('b',), ('random', 'btac-factored'), [0], 5, jobs=1)
    assert results[('b', 'random', 0, 5)].shape == (5,)
    assert results[('b', 'btac-factored', 0, 5)].shape == (5,)
    assert results[('b', 'gait', 0, 5)].shape == (5,)


def test_robot_c_runs_n_joint_learners(capsys, tmp_path):
    argv = ['robot', '--robots', 'c', '--algorithms', 'btac-factored,flat-factored,random',
            '--runs', '1', '--steps', '10', '--jobs', '1', '--no-plot', '--out', str(tmp_path)]
    assert main(argv) == 0
    assert 'robot c flat-factored' in capsys.readouterr().out
    with open(tmp_path / 'distance.csv') as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == (3 + 1) * 10
    assert {r['algorithm'] for r in rows} == {'gait', 'btac-factored', 'flat-factored', 'random'}
    assert robot_cli.robot_shape('c') == (8,) * 8 and robot_cli.DEFAULT_STEPS['c'] == 5000


# Robot C, seed 0, 400 steps: SHA-256 prefix of the accumulated pulses of the two layouts
# that keep the actor in the sparse node store (16.7 million nodes), and their end.
SPARSE_GOLDEN = {'btac': ('1bfc29cbac392b7f', 105), 'btac-sequential': ('a773af014da18b60', 18)}


@pytest.mark.parametrize('algorithm', sorted(SPARSE_GOLDEN))
def test_sparse_store_runs_on_robot_c_are_pinned(algorithm):
    out = robot_cli.run_learner(robot_cli._env('c'), algorithm, 0, 400)
    assert (hashlib.sha256(out.tobytes()).hexdigest()[:16], int(out[-1])) \
        == SPARSE_GOLDEN[algorithm]


def test_flat_over_robot_c_is_refused_in_one_line(capsys, tmp_path):
    argv = ['robot', '--robots', 'c', '--algorithms', 'flat', '--runs', '1', '--steps', '10',
            '--out', str(tmp_path)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'max_actor_mb' in err and 'robot c' in err
    assert not (tmp_path / 'distance.csv').exists()


def test_every_algorithm_has_a_colour_in_the_figure():
    assert set(robot_cli.COLOURS) == set(robot_cli.ALGORITHMS)


def test_checkpoint_arms_on_variants_are_paired_and_a_wrong_robot_is_one_line(tmp_path,
                                                                                capsys):
    from test_control_pretrained import write_pretrained
    path = tmp_path / 'pre.npz'
    write_pretrained(path)   # Robot A's layout
    argv = ['robot', '--robots', 'a', '--runs', '2', '--steps', '30', '--variant-seed', '1000',
            '--checkpoint', str(path), '--no-plot', '--jobs', '1', '--out', str(tmp_path)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert 'robot a: pretrained vs scratch, paired over 2 seeds' in out
    rows = np.genfromtxt(tmp_path / 'distance.csv', delimiter=',', names=True, dtype=None,
                         encoding='ascii')
    assert set(rows['algorithm']) == {'gait', 'scratch', 'pretrained'}
    gaits = rows[rows['algorithm'] == 'gait']
    assert set(gaits['seed']) == {0, 1}          # one gait per variant (1000, 1001)
    assert not np.array_equal(gaits[gaits['seed'] == 0]['distance_cm'],
                              gaits[gaits['seed'] == 1]['distance_cm'])
    argv[argv.index('a')] = 'b'
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('btac robot: error: --checkpoint on robot b')
