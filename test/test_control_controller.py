"""The learner's per-step rule without ROS: rewards, TD updates, safety, gaps, checkpoints."""
import numpy as np
import pytest

from btac_ros.control.checkpoint import load_checkpoint, save_checkpoint
from btac_ros.control.learner_config import LearnerConfig
from btac_ros.control.controller import LearningController
from btac_ros.core.actor_critic import ActorCritic
from btac_ros.core.node_store import SparseNodeStore
from btac_ros.core.tile_coding import TileCoder
from btac_ros.core.tree_policy import BinaryTreePolicy
from btac_ros.core.agents import make_agent, make_coder, state_point


def fake_world(ctl, steps, start=0, rng_seed=5):
    """Drive ``ctl`` with a toy plant: pulses depend on the command; return the commands."""
    rng = np.random.default_rng(rng_seed)
    count, measured, cmds = start, np.zeros(ctl.cfg.n_joints), []
    for _ in range(steps):
        cmd, _, _ = ctl.act(count, measured)
        cmds.append(cmd)
        count += int(40 * (cmd[0] - measured[0])) + int(rng.integers(-2, 3))
        measured = cmd
    return np.array(cmds)


def params(ctl):
    return {k: v.copy() for k, v in ctl.agent.state_dict().items()}


def test_state_coding_matches_btac_robot():
    ctl = LearningController(LearnerConfig())
    for i1 in range(8):
        for i2 in range(8):
            angles = ctl.action_angles(8 * i1 + i2)
            np.testing.assert_allclose(ctl.state_point(angles),
                                       state_point((i1, i2), 8), atol=1e-12)


def test_one_step_equals_the_core_learner():
    """Controller = TileCoder + ActorCritic(grid tree) on the commanded state (sec. 5)."""
    cfg = LearnerConfig(seed=3)
    ctl = LearningController(cfg)
    coder = TileCoder()
    policy = BinaryTreePolicy.grid((8, 8), coder.n_features, order='alternating')
    ref = ActorCritic(policy, coder.n_features, gamma=0.9, alpha_v=0.1, alpha_pi=0.1,
                      lambda_v=0.9, lambda_pi=0.9, rng=np.random.default_rng(3))
    measured = np.array([0.1, -0.2])
    cmd0, r0, _ = ctl.act(100, measured)
    a0 = ref.start(coder.active(ctl.state_point(measured)))
    np.testing.assert_allclose(cmd0, ctl.action_angles(a0))
    assert r0 is None
    cmd1, r1, p1 = ctl.act(100 + 300, measured)  # 300 pulses, clipped to 127
    assert (r1, p1) == (127, 300)
    a1 = ref.step(127, coder.active(ctl.state_point(cmd0)))
    np.testing.assert_allclose(cmd1, ctl.action_angles(a1))
    for k, v in ref.state_dict().items():
        np.testing.assert_array_equal(ctl.agent.state_dict()[k], v)
    assert ctl.step_count == 1 and ctl.distance_units == 300


def test_learning_changes_parameters_and_commands_stay_in_limits():
    cfg = LearnerConfig(max_step_change=0.2)
    ctl = LearningController(cfg)
    before = params(ctl)
    cmds = fake_world(ctl, 300)
    assert np.all(cmds >= np.array(cfg.joint_low)) and np.all(cmds <= np.array(cfg.joint_high))
    assert np.all(np.abs(np.diff(cmds, axis=0)) <= 0.2 + 1e-12)
    after = params(ctl)
    assert any(not np.array_equal(before[k], after[k]) for k in before)
    assert ctl.parameters_finite()


def test_paused_acts_but_does_not_learn():
    ctl = LearningController(LearnerConfig())
    fake_world(ctl, 20)
    ctl.learning = False
    before = params(ctl)
    fake_world(ctl, 50, start=10_000)
    after = params(ctl)
    assert all(np.array_equal(before[k], after[k]) for k in before)
    assert ctl.step_count > 20


def test_no_td_update_across_an_interruption():
    ctl = LearningController(LearnerConfig())
    fake_world(ctl, 30)
    ctl.interrupt()
    before = params(ctl)
    _, reward, _ = ctl.act(999_999, np.zeros(2))  # any count: no baseline, no reward
    assert reward is None
    assert all(np.array_equal(before[k], v) for k, v in params(ctl).items())
    assert ctl.fresh_starts == 2


def test_impossible_encoder_jump_gives_no_reward():
    ctl = LearningController(LearnerConfig(max_pulses_per_step=100))
    ctl.act(0, np.zeros(2))
    ctl.act(10, np.zeros(2))
    before = params(ctl)
    _, reward, pulses = ctl.act(10 + 5000, np.zeros(2))
    assert reward is None and pulses is None and ctl.progress.encoder.jumps == 1
    assert all(np.array_equal(before[k], v) for k, v in params(ctl).items())
    _, reward, _ = ctl.act(5015, np.zeros(2))
    assert reward == 5


def test_counter_wrap_at_16_bits_gives_the_true_pulses():
    ctl = LearningController(LearnerConfig(encoder_bits=16))
    ctl.act(32_760, np.zeros(2))
    _, reward, pulses = ctl.act(-32_766, np.zeros(2))  # 32760 + 10 wrapped
    assert pulses == 10 and reward == 10


def test_same_seed_same_commands_and_flat_algorithm():
    for algo in ('btac', 'flat'):
        a = fake_world(LearningController(LearnerConfig(seed=4, algorithm=algo)), 100)
        b = fake_world(LearningController(LearnerConfig(seed=4, algorithm=algo)), 100)
        np.testing.assert_array_equal(a, b)
    c = fake_world(LearningController(LearnerConfig(seed=5)), 100)
    assert not np.array_equal(a, c)


def n_joint_config(positions, **kw):
    n = len(positions)
    return LearnerConfig(joints=tuple(f'j{i}' for i in range(n)), positions=tuple(positions),
                         joint_low=(-0.5,) * n, joint_high=(0.5,) * n, **kw)


@pytest.mark.parametrize('positions, algorithm, layout', [
    ((8, 8), 'btac', 'sequential'), ((8, 8), 'btac', 'factored'),
    ((3, 8, 5), 'btac', 'alternating'), ((3, 8, 5), 'flat-factored', 'alternating'),
    ((8,) * 8, 'btac', 'alternating'), ((8,) * 8, 'btac', 'factored'),
])
def test_n_joint_controller_equals_the_core_agent_on_its_state(positions, algorithm, layout):
    """Controller = coder + make_agent on the commanded state point, for any N and layout."""
    cfg = n_joint_config(positions, algorithm=algorithm, tree_layout=layout, seed=6)
    ctl = LearningController(cfg)
    coder = make_coder(cfg.coding, positions)
    ref = make_agent(algorithm, layout, positions, coder.n_features, rates=cfg,
                     rng=np.random.default_rng(6))
    n = len(positions)
    cmd, _, _ = ctl.act(0, np.zeros(n))
    a = ref.start(coder.active(ctl.state_point(np.zeros(n))))
    count = 0
    for t in range(30):
        np.testing.assert_allclose(cmd, ctl.action_angles(a))
        assert cmd.shape == (n,) and np.all(np.abs(cmd) <= 0.5)
        index = np.unravel_index(a, positions)
        np.testing.assert_allclose(cmd, [-0.5 + i / (p - 1) for i, p in zip(index, positions)])
        count += t % 5 - 2
        x = coder.active(ctl.state_point(cmd))
        cmd, reward, _ = ctl.act(count, cmd)
        a = ref.step(reward, x)
    assert ctl.step_count == 30
    for k, v in ref.state_dict().items():
        np.testing.assert_array_equal(ctl.agent.state_dict()[k], v)


def test_checkpoint_restore_resumes_parameters_rng_and_step(tmp_path):
    cfg = LearnerConfig(seed=2)
    ctl = LearningController(cfg)
    fake_world(ctl, 80)
    save_checkpoint(tmp_path / 'c.npz', **ctl.checkpoint())
    twin = LearningController(cfg)
    twin.restore(load_checkpoint(tmp_path / 'c.npz', config_hash=cfg.learner_hash(),
                                 shapes=twin.param_shapes()))
    assert twin.step_count == ctl.step_count == 79
    assert twin.distance_units == ctl.distance_units
    for k, v in params(ctl).items():
        np.testing.assert_array_equal(params(twin)[k], v)
    # Both start a fresh transition from here and act identically.
    ctl.interrupt()
    np.testing.assert_array_equal(fake_world(ctl, 30, rng_seed=9),
                                  fake_world(twin, 30, rng_seed=9))


def test_an_eight_joint_sparse_learner_resumes_from_its_checkpoint(tmp_path):
    cfg = n_joint_config((8,) * 8, seed=3)
    ctl = LearningController(cfg)
    assert isinstance(ctl.agent.store, SparseNodeStore)  # the implicit tree, sparse store
    fake_world(ctl, 60)
    save_checkpoint(tmp_path / 'c.npz', **ctl.checkpoint())
    twin = LearningController(cfg)
    twin.restore(load_checkpoint(tmp_path / 'c.npz', config_hash=cfg.learner_hash(),
                                 shapes=twin.param_shapes()))
    for k, v in params(ctl).items():
        assert params(twin)[k].dtype == v.dtype
        np.testing.assert_array_equal(params(twin)[k], v)
    ctl.interrupt()
    np.testing.assert_array_equal(fake_world(ctl, 30, rng_seed=9),
                                  fake_world(twin, 30, rng_seed=9))
