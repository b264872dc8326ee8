"""``btac robot``: state coding, tree layout, speed metric, bad options, a short end-to-end run."""
import csv

import numpy as np
import pytest

from btac_ros.cli import main
from btac_ros.core.tile_coding import TileCoder
from btac_ros.experiments import robot_cli


def test_64_joint_states_get_independent_features():
    coder = TileCoder()
    points = [robot_cli.state_point((i, j)) for i in range(8) for j in range(8)]
    x = np.array([coder.features(p) for p in points])
    assert np.linalg.matrix_rank(x) == 64
    # Only indices 3 and 4 share a cell of the 7 x 7 grid; the 2 x 2 grid splits them.
    cells7 = [coder.tile_coords(robot_cli.state_point((i, 0)))[-1][0] for i in range(8)]
    assert cells7 == [0, 1, 2, 3, 3, 4, 5, 6]
    assert coder.tile_coords(robot_cli.state_point((3, 0)))[1][0] == 0
    assert coder.tile_coords(robot_cli.state_point((4, 0)))[1][0] == 1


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


def test_sweep_starts_the_longest_tasks_first():
    tasks = [('a', 'gait', 0, 100), ('a', 'btac', 0, 100), ('b', 'btac', 0, 100),
             ('b', 'flat', 0, 100), ('a', 'btac', 0, 300)]
    ranked = sorted(tasks, key=robot_cli.task_cost, reverse=True)
    assert ranked[:2] == [('a', 'btac', 0, 300), ('b', 'flat', 0, 100)]
    assert ranked[-1] == ('a', 'gait', 0, 100)


def test_trailing_speed_and_first_crossing():
    curve = np.concatenate([np.zeros(300), np.arange(1, 301) * 2.0])  # 0, then 2 per step
    speed = robot_cli.trailing_speed(curve, window=200)
    assert speed[0] == 0.0 and speed[-1] == 2.0
    # Speed >= 1 once 100 of the last 200 steps moved: step 300 + 100.
    assert robot_cli.first_step_above(curve, 1.0, window=200) == 400
    assert robot_cli.first_step_above(curve, 3.0, window=200) is None
    assert robot_cli.first_step_above(curve[:100], 0.0, window=200) is None


@pytest.mark.parametrize('argv, what', [
    (['--steps', '0'], '--steps'),
    (['--runs', '-1'], '--runs'),
    (['--jobs', '0'], '--jobs'),
    (['--seed', '-3'], '--seed'),
    (['--robots', 'a,c'], '--robots'),
    (['--algorithms', 'btac,btac'], '--algorithms'),
])
def test_bad_options_one_line_exit_2(capsys, tmp_path, argv, what):
    assert main(['robot', '--out', str(tmp_path / 'o')] + argv) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('btac robot: error: ') and what in err


def test_short_end_to_end_run(capsys, tmp_path):
    out = tmp_path / 'out'
    argv = ['robot', '--steps', '12', '--runs', '2', '--jobs', '1', '--seed', '4',
            '--out', str(out)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert 'robot a btac' in text and 'robot b flat' in text and 'half' in text
    with open(out / 'distance.csv') as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ['robot', 'algorithm', 'seed', 'step', 'distance_cm']
    assert len(rows) == 2 * (2 * 2 + 1) * 12
    assert {r['algorithm'] for r in rows} == {'btac', 'flat', 'gait'}
    assert {r['seed'] for r in rows if r['algorithm'] == 'btac'} == {'4', '5'}
    assert (out / 'distance.png').stat().st_size > 10_000
    # Same seed, other process layout: identical distances.
    again = robot_cli.run_sweep(('a',), ('btac',), [4], 12, jobs=2)
    btac_a4 = [float(r['distance_cm']) for r in rows
               if (r['robot'], r['algorithm'], r['seed']) == ('a', 'btac', '4')]
    cm = again[('a', 'btac', 4, 12)] * robot_cli.CM_PER_PULSE
    np.testing.assert_allclose(cm, btac_a4, atol=1e-4)


def test_random_reference_is_available():
    results = robot_cli.run_sweep(('b',), ('random',), [0], 5, jobs=1)
    assert results[('b', 'random', 0, 5)].shape == (5,)
    assert results[('b', 'gait', 0, 5)].shape == (5,)
