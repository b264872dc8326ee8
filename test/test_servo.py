"""Hobby-servo model: settings validated, 8 target angles, speed-limited moves (servo lag)."""
import numpy as np
import pytest

from btac_ros.robots.crawler import CrawlerSim, default_servo, ServoConfig


@pytest.mark.parametrize('kwargs, field', [
    ({'max_speed': 0.0}, 'max_speed'),
    ({'max_speed': -1.0}, 'max_speed'),
    ({'max_speed': float('nan')}, 'max_speed'),
    ({'max_torque': 0.0}, 'max_torque'),
    ({'low': 0.5, 'high': -0.5}, 'low'),
    ({'low': (0.0, 0.2), 'high': (1.0, 0.2)}, 'low'),
    ({'low': float('inf')}, 'low'),
    ({'positions': 1}, 'positions'),
    ({'positions': 8.0}, 'positions'),
])
def test_bad_settings_raise_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=f'ServoConfig.{field}'):
        ServoConfig(**kwargs)


def test_position_angles_spread_evenly_over_the_range():
    cfg = ServoConfig(low=(-0.5, 0.0), high=(0.5, 1.4))
    angles = cfg.position_angles()
    assert angles.shape == (2, 8)
    np.testing.assert_allclose(angles[0], np.linspace(-0.5, 0.5, 8))
    np.testing.assert_allclose(angles[1], np.linspace(0.0, 1.4, 8))
    np.testing.assert_allclose(cfg.index_to_angle((7, 3)), (0.5, 0.6))
    np.testing.assert_array_equal(cfg.angle_to_index(angles[:, 5] + 0.01), (5, 5))
    with pytest.raises(ValueError, match='indices'):
        cfg.index_to_angle((8, 0))


@pytest.mark.parametrize('robot', ['a', 'b'])
def test_default_speed_makes_jumps_over_3_positions_too_slow(robot):
    # The paper: a change of more than 3 positions does not finish inside one 0.2 s step.
    reach = default_servo(robot).period_reach(0.2)
    assert np.all(reach > 3.0) and np.all(reach < 4.0)


@pytest.fixture(scope='module')
def sims():
    made = {r: CrawlerSim(r) for r in ('a', 'b')}
    yield made
    for sim in made.values():
        sim.close()


def _jump(sim, joint, start, target):
    """Start both joints at index ``start``, jump ``joint`` to ``target``, run one period."""
    sim.reset(start_index=(start, start))
    index = [start, start]
    index[joint] = target
    goal = sim.position_angles[(0, 1), index]
    sim.step_period(goal)
    step = (sim.joint_limits[1] - sim.joint_limits[0])[joint] / 7
    return abs(sim.joint_positions()[joint] - goal[joint]) / step  # error in positions


@pytest.mark.parametrize('robot', ['a', 'b'])
@pytest.mark.parametrize('joint', [0, 1])
def test_servo_lag_7_position_jump_misses_1_position_jump_reaches(sims, robot, joint):
    sim = sims[robot]
    # Robot A's tip is lifted at shoulder index 0; Robot B's bend 2 lies on the floor.
    start = 0 if robot == 'a' else 2
    assert _jump(sim, joint, start, start + 1) < 0.25
    far = 7 if robot == 'a' else 0
    start_far = 0 if robot == 'a' else 7
    assert _jump(sim, joint, start_far, far) > 2.0


def test_lag_strength_follows_max_speed():
    fast = ServoConfig(low=(-0.5, -0.5), high=(0.5, 0.5), max_speed=20.0)
    with CrawlerSim('a', servo=fast) as sim:
        assert _jump(sim, 1, 0, 7) < 0.25
    slow = ServoConfig(low=(-0.5, -0.5), high=(0.5, 0.5), max_speed=1.0)
    with CrawlerSim('a', servo=slow) as sim:
        sim.reset(start_index=(0, 0))
        sim.set_targets(sim.position_angles[:, 7])
        speeds = []
        for _ in range(12):
            sim.advance(4)
            speeds.append(np.abs(sim.joint_velocities()))
        assert np.max(speeds) <= 1.0 * 1.05
        assert np.max(speeds) > 0.8
