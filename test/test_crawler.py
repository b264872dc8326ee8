"""CrawlerSim: the contract API, bad input, determinism and the physics sanity of the robots."""
import numpy as np
import pytest

from btac_ros.robots.crawler import CrawlerSim, default_urdf, pb, ROBOTS, ServoConfig
from btac_ros.robots.gaits import gait, gait_action, run_gait
from btac_ros.robots.models import model
from btac_ros.robots.wheel import MeasuringWheel

CM_PER_PULSE = MeasuringWheel().metres_per_pulse * 100


def test_contract_api(sims):
    assert ROBOTS == ('a', 'b', 'c')
    for robot, sim in sims.items():
        n = {'a': 2, 'b': 2, 'c': 8}[robot]
        assert sim.n_joints == n and len(sim.joint_names) == n
        assert sim.joint_names == model(robot).joint_names
        low, high = sim.joint_limits
        assert low.shape == high.shape == (n,) and np.all(low < high)
        angles = sim.position_angles
        assert angles.shape == (n, 8)
        np.testing.assert_allclose(angles[:, 0], low)
        np.testing.assert_allclose(angles[:, -1], high)
        sim.reset(seed=1)
        assert sim.sim_time == 0.0 and sim.encoder_count() == 0
        assert sim.start_index.shape == (n,)
        if robot == 'c':
            # A foot pressed into the floor holds its knee short of the target (servo under
            # load); with the feet lifted (knee index 4 and up) every joint is at its target.
            sim.reset(start_index=(1, 4, 6, 7, 0, 5, 7, 6))
        np.testing.assert_allclose(sim.joint_positions(), sim.index_angles(sim.start_index),
                                   atol=0.05)
        count = sim.step_period(angles[:, 3])
        assert isinstance(count, int) and count == sim.encoder_count()
        assert sim.sim_time == pytest.approx(0.2)
        assert sim.joint_velocities().shape == (n,)
        sim.advance(sim.substeps_per_period // 2)
        assert sim.sim_time == pytest.approx(0.3)
    assert sims['a'].joint_names == ('joint1', 'joint2')
    assert sims['c'].joint_names == ('fl_hip', 'fl_knee', 'fr_hip', 'fr_knee', 'rl_hip',
                                     'rl_knee', 'rr_hip', 'rr_knee')
    assert sims['a'].substeps_per_period == 48 and sims['c'].substeps_per_period == 24


def test_urdf_files_ship_with_the_package():
    for robot in ROBOTS:
        assert default_urdf(robot).is_file()
        assert '<robot name="robot_' + robot in default_urdf(robot).read_text()


def test_bad_construction():
    with pytest.raises(ValueError, match='robot'):
        CrawlerSim('d')
    with pytest.raises(ValueError, match='joint'):
        CrawlerSim('c', servo=ServoConfig(low=(-0.5, -0.5), high=(0.5, 0.5)))
    with pytest.raises(ValueError, match='control_period'):
        CrawlerSim('a', control_period=0.0)
    with pytest.raises(ValueError, match='whole number'):
        CrawlerSim('a', control_period=0.2, physics_hz=241)
    with pytest.raises(ValueError, match='servo'):
        CrawlerSim('a', servo={'max_speed': 1.0})
    with pytest.raises(ValueError, match='URDF joint limits'):
        CrawlerSim('a', servo=ServoConfig(low=(-2.0, -0.5), high=(2.0, 0.5)))
    with pytest.raises(FileNotFoundError, match='nowhere.urdf'):
        CrawlerSim('a', urdf_path='/nowhere/nowhere.urdf')


def test_broken_urdf_is_a_value_error(tmp_path):
    bad = tmp_path / 'bad.urdf'
    bad.write_text('<robot name="x"><link name="body"/></robot>')
    with pytest.raises(ValueError, match='joint'):
        CrawlerSim('a', urdf_path=bad)
    bad.write_text('this is not xml')
    with pytest.raises(ValueError, match='bad.urdf'):
        CrawlerSim('a', urdf_path=bad)


def test_bad_targets(sims):
    sim = sims['a']
    sim.reset(seed=0)
    low, high = sim.joint_limits
    for bad in ([low[0] - 0.1, 0.0], [0.0, high[1] + 0.1], [np.nan, 0.0], [0.0], [0, 0, 0]):
        with pytest.raises(ValueError, match='angles_rad'):
            sim.set_targets(bad)
    with pytest.raises(ValueError, match='n_substeps'):
        sim.advance(-1)
    with pytest.raises(ValueError, match='indices'):
        sim.reset(start_index=(0, 8))
    sim = sims['c']
    sim.reset(seed=0)
    low, high = sim.joint_limits
    for bad in ([0.0] * 7, [0.0] * 9, list(low[:7]) + [low[7] - 0.1], [0.0] * 7 + [np.inf]):
        with pytest.raises(ValueError, match='angles_rad'):
            sim.set_targets(bad)
    with pytest.raises(ValueError, match='indices'):
        sim.reset(start_index=(0, 0))


def test_chunked_stepping_equals_one_call_per_physics_step():
    # advance() runs 8 physics steps per stepSimulation call; a servo too weak for its speed
    # limit makes the torque cap matter, and it must be the same as with single steps.
    weak = ServoConfig(low=(-0.5, -0.5), high=(0.5, 0.5), max_speed=2.5, max_torque=0.05)
    with CrawlerSim('a', servo=weak) as fast, CrawlerSim('a', servo=weak) as ref:
        fast.reset(start_index=(0, 0))
        ref.reset(start_index=(0, 0))
        cid = ref._cid
        pb.setTimeStep(1 / 240, physicsClientId=cid)
        pb.setPhysicsEngineParameter(numSubSteps=0, physicsClientId=cid)
        for k in (7, 2, 6):
            q = fast.position_angles[:, k]
            fast.step_period(q)
            for j, q_j in zip(ref._joints, q):
                pb.setJointMotorControl2(ref._body, j, pb.POSITION_CONTROL, targetPosition=q_j,
                                         force=0.05, maxVelocity=2.5, physicsClientId=cid)
            for _ in range(48):
                pb.stepSimulation(physicsClientId=cid)
            np.testing.assert_allclose(fast.joint_positions(), ref.joint_positions(), atol=1e-9)
            np.testing.assert_allclose(fast.base_pose()[0], ref.base_pose()[0], atol=1e-9)


def _random_run(sim, seed, steps):
    """Reset with ``seed`` and send uniformly random targets; return the final count."""
    sim.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        sim.step_period(sim.index_angles(rng.integers(0, 8, sim.n_joints)))
    return sim.encoder_count()


@pytest.mark.parametrize('robot', ['b', 'c'])
def test_same_seed_same_run_even_after_other_runs(sims, robot):
    sim = sims[robot]
    first = _random_run(sim, 5, 25), sim.joint_positions(), sim.base_pose()
    _random_run(sim, 6, 10)
    again = _random_run(sim, 5, 25), sim.joint_positions(), sim.base_pose()
    assert first[0] == again[0]
    np.testing.assert_array_equal(first[1], again[1])
    np.testing.assert_array_equal(first[2][0], again[2][0])
    with CrawlerSim(robot, seed=5) as fresh:
        assert _random_run(fresh, 5, 25) == first[0]
        np.testing.assert_array_equal(fresh.joint_positions(), first[1])
    starts = set()
    for seed in range(8):
        sim.reset(seed=seed)
        starts.add(tuple(sim.start_index))
    assert len(starts) > 1  # the seed draws the start pose


@pytest.mark.parametrize('robot, min_cm_per_step', [('a', 1.0), ('b', 0.4), ('c', 1.2)])
def test_hand_written_gait_moves_forward_steadily(sims, robot, min_cm_per_step):
    sim = sims[robot]
    steps = max(8 * len(gait(robot)), 40)
    cm = run_gait(sim, steps) * CM_PER_PULSE
    assert cm[-1] / steps > min_cm_per_step
    # Steady: every quarter of the run gains at least half its share.
    quarters = np.diff(np.concatenate([[0.0], cm[steps // 4 - 1::steps // 4]]))
    assert np.all(quarters > 0.5 * cm[-1] / 4), quarters
    pose = gait(robot)[1]
    assert gait_action(robot, 1) == int(np.dot(pose, 8 ** np.arange(len(pose))[::-1]))


# (robot, steps, seeds, largest |mean random distance| / gait distance)
RANDOM_BOUNDS = [('a', 100, (1, 2), 0.25), ('b', 100, (1, 2), 0.25),
                 ('c', 100, (1, 2, 3, 4), 0.10)]


@pytest.mark.parametrize('robot, steps, seeds, bound', RANDOM_BOUNDS)
def test_random_actions_travel_far_less_than_the_gait(sims, robot, steps, seeds, bound):
    sim = sims[robot]
    gait_cm = run_gait(sim, steps)[-1] * CM_PER_PULSE
    random_cm = [_random_run(sim, seed, steps) * CM_PER_PULSE for seed in seeds]
    assert abs(np.mean(random_cm)) < bound * gait_cm, (random_cm, gait_cm)
