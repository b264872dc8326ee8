"""Randomized robots: the drawn ranges, variant 0 as built, the URDF scaling, the held-out rule."""
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from btac_ros.robots.crawler import CrawlerSim
from btac_ros.robots.models import model, ROBOTS
from btac_ros.robots.variants import draw_variant, HELD_OUT, link_names, RANGES, \
    training_seed, validation_seed, VALIDATION, variant_urdf


@pytest.mark.parametrize('robot', ROBOTS)
def test_drawn_values_lie_in_their_ranges_and_cover_them(robot):
    m = model(robot)
    n_links = len(link_names(m.urdf))
    draws = [draw_variant(seed, m.urdf, m.n_joints) for seed in range(1, 301)]
    columns = {'friction': [v.friction for v in draws], 'speed': [v.speed for v in draws],
               'lag': [v.lag for v in draws],
               'mass': [x for v in draws for x in v.masses],
               'length': [x for v in draws for x in v.lengths],
               'offset': [x for v in draws for x in v.offsets]}
    assert all(len(v.masses) == len(v.lengths) == n_links for v in draws)
    assert all(len(v.offsets) == m.n_joints for v in draws)
    for name, values in columns.items():
        low, high = RANGES[name]
        assert low <= min(values) and max(values) <= high, name
        # Uniform: 300 or more draws reach both ends' tenths of the range.
        span = high - low
        assert min(values) < low + span / 10 and max(values) > high - span / 10, name


def test_variant_zero_is_the_robot_as_built_and_a_seed_always_draws_the_same():
    m = model('a')
    assert draw_variant(0, m.urdf, 2).identity
    assert draw_variant(7, m.urdf, 2) == draw_variant(7, m.urdf, 2)
    assert draw_variant(7, m.urdf, 2) != draw_variant(8, m.urdf, 2)
    for bad in (-1, 1.5, True, '3'):
        with pytest.raises(ValueError, match='variant must be an integer >= 0'):
            draw_variant(bad, m.urdf, 2)


def test_the_urdf_of_a_variant_scales_masses_inertias_and_lengths():
    m = model('a')
    v = draw_variant(5, m.urdf, 2)
    built, drawn = ET.parse(m.urdf).getroot(), ET.fromstring(variant_urdf(m.urdf, v))
    names = link_names(m.urdf)
    for i, name in enumerate(names):
        a = built.find(f"link[@name='{name}']")
        b = drawn.find(f"link[@name='{name}']")
        mass = float(b.find('inertial/mass').get('value'))
        assert mass == pytest.approx(float(a.find('inertial/mass').get('value')) * v.masses[i],
                                     rel=1e-5)
        ixx = float(b.find('inertial/inertia').get('ixx'))
        assert ixx == pytest.approx(float(a.find('inertial/inertia').get('ixx')) * v.masses[i]
                                    * v.lengths[i] ** 2, rel=1e-5)
    # The elbow sits at the end of the upper arm: its offset scales with that link.
    elbow = [j for j in drawn.iter('joint') if j.get('name') == 'joint2'][0]
    x = float(elbow.find('origin').get('xyz').split()[0])
    assert x == pytest.approx(0.08 * v.lengths[names.index('upper_arm')], rel=1e-5)


def test_a_variant_changes_friction_speed_lag_and_offsets_in_the_simulation():
    import pybullet as pb
    with CrawlerSim('a', variant=3) as sim, CrawlerSim('a') as base:
        v = sim.variant
        cid, _ = sim.client
        assert pb.getDynamicsInfo(sim.floor, -1, physicsClientId=cid)[1] == \
            pytest.approx(v.friction)
        assert sim.servo.max_speed == pytest.approx(base.servo.max_speed * v.speed)
        sim.reset(start_index=(3, 3))
        target = sim.index_angles(np.array([3, 3]))
        # At rest at the start pose, the servos report the target in their own frame.
        np.testing.assert_allclose(sim.joint_positions(), target, atol=0.02)
        # A new target waits for the lag: the joints have not started to move.
        lag = int(round(v.lag * sim.physics_hz))
        assert lag >= 2
        before = sim.joint_positions()
        sim.set_targets(sim.index_angles(np.array([7, 0])))
        sim.advance(lag - 1)
        np.testing.assert_allclose(sim.joint_positions(), before, atol=2e-3)
        sim.advance(sim.substeps_per_period)
        assert np.abs(sim.joint_positions() - before).max() > 0.1


def test_training_and_validation_seeds_never_reach_the_held_out_ones():
    assert training_seed(0) == 1 and training_seed(VALIDATION - 2) == VALIDATION - 1
    assert validation_seed(0) == VALIDATION and validation_seed(HELD_OUT - VALIDATION - 1) \
        == HELD_OUT - 1
    with pytest.raises(ValueError, match='held out'):
        training_seed(VALIDATION - 1)
    with pytest.raises(ValueError, match='held out'):
        validation_seed(HELD_OUT - VALIDATION)


def test_a_variant_scale_widens_every_range_around_the_robot_as_built():
    m = model('a')
    base = draw_variant(HELD_OUT + 3, m.urdf, 2)
    assert draw_variant(HELD_OUT + 3, m.urdf, 2, 1.0) == base
    wide = draw_variant(HELD_OUT + 3, m.urdf, 2, 2.0)
    assert wide.scale == 2.0 and base.scale == 1.0
    # Factors f -> f^K (1 stays 1), lag and offsets v -> K v, from the same draws.
    assert wide.friction == pytest.approx(base.friction ** 2)
    assert wide.speed == pytest.approx(base.speed ** 2)
    np.testing.assert_allclose(wide.masses, np.array(base.masses) ** 2)
    np.testing.assert_allclose(wide.lengths, np.array(base.lengths) ** 2)
    assert wide.lag == pytest.approx(2 * base.lag)
    np.testing.assert_allclose(wide.offsets, 2 * np.array(base.offsets))
    draws = [draw_variant(HELD_OUT + s, m.urdf, 2, 2.0) for s in range(300)]
    frictions = [v.friction for v in draws]
    assert 0.25 <= min(frictions) < 0.3 and 2.1 < max(frictions) <= 2.25
    assert max(abs(o) for v in draws for o in v.offsets) > 0.09


def test_a_variant_scale_is_for_held_out_robots_only():
    m = model('a')
    for seed in (1, VALIDATION, HELD_OUT - 1):
        with pytest.raises(ValueError, match='held-out variants'):
            draw_variant(seed, m.urdf, 2, 2.0)
    for bad in (0.0, -1.0, float('nan'), True):
        with pytest.raises(ValueError, match='variant scale must be a number > 0'):
            draw_variant(HELD_OUT, m.urdf, 2, bad)
    with CrawlerSim('a', variant=HELD_OUT, variant_scale=0.5) as sim:
        assert sim.variant.scale == 0.5
