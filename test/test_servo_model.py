"""Hobby-servo model: settings validated, 8 target angles, N joints, speed-limited moves (lag)."""
import numpy as np
import pytest

from btac_ros.robots.crawler import CrawlerSim, default_servo, ROBOTS, ServoConfig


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
    ({'low': (-0.5, -0.5, -0.5), 'high': (0.5, 0.5)}, 'high'),
    ({'low': (-0.5,) * 7, 'high': (0.5,) * 8}, 'low'),
    ({'low': ((0.0, 1.0),)}, 'low'),
    ({'low': ()}, 'low'),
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


def test_n_joints():
    cfg = ServoConfig(low=(-0.5, -0.2) * 4, high=0.5)  # a scalar applies to every joint
    assert cfg.n_joints == 8 and cfg.high == (0.5,) * 8 and len(cfg.low) == 8
    angles = cfg.position_angles()
    assert angles.shape == (8, 8)
    np.testing.assert_allclose(angles[:, 0], cfg.low)
    np.testing.assert_allclose(angles[:, -1], 0.5)
    index = (0, 7, 1, 6, 2, 5, 3, 4)
    q = cfg.index_to_angle(index)
    np.testing.assert_allclose(q, angles[np.arange(8), index])
    np.testing.assert_array_equal(cfg.angle_to_index(q + 0.01), index)
    assert cfg.period_reach(0.2).shape == (8,)
    for bad in ((0,) * 7, (0,) * 9, (0.0,) * 8, (0, 0, 0, 0, 0, 0, 0, 8)):
        with pytest.raises(ValueError, match='indices'):
            cfg.index_to_angle(bad)
    assert ServoConfig(low=-1.0, high=1.0).n_joints == 1


@pytest.mark.parametrize('robot', ROBOTS)
def test_default_speed_makes_jumps_over_3_positions_too_slow(robot):
    # The paper: a change of more than 3 positions does not finish inside one 0.2 s step.
    reach = default_servo(robot).period_reach(0.2)
    assert np.all(reach > 3.0) and np.all(reach < 4.0)


def _jump(sim, joint, start, target):
    """Start all joints at index ``start``, jump ``joint`` to ``target``, run one period."""
    index = [start] * sim.n_joints
    sim.reset(start_index=index)
    index[joint] = target
    goal = sim.index_angles(index)
    sim.step_period(goal)
    step = (sim.joint_limits[1] - sim.joint_limits[0])[joint] / 7
    return abs(sim.joint_positions()[joint] - goal[joint]) / step  # error in positions


# (robot, joint, start of the 1-position jump, start and end of the 7-position jump).
# Robot A's tip is lifted at shoulder index 0; Robot B's bend 2 lies on the floor; Robot C's
# joints at index 4 keep the feet off the floor (knee index 4 and up lifts the foot).
JUMPS = [('a', 0, 0, 0, 7), ('a', 1, 0, 0, 7), ('b', 0, 2, 7, 0), ('b', 1, 2, 7, 0),
         ('c', 0, 4, 7, 0), ('c', 1, 4, 7, 0), ('c', 7, 4, 0, 7)]


@pytest.mark.parametrize('robot, joint, near, start_far, far', JUMPS)
def test_servo_lag_7_position_jump_misses_1_position_jump_reaches(sims, robot, joint, near,
                                                                  start_far, far):
    sim = sims[robot]
    assert _jump(sim, joint, near, near + 1) < 0.25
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
