"""Measuring wheel: 3 cm, 200 pulses per revolution, rolled by the body's forward motion."""
import math

import numpy as np
import pytest

from btac_ros.robots.crawler import CrawlerSim, pb
from btac_ros.robots.wheel import MeasuringWheel


def test_one_revolution_gives_200_pulses():
    enc = MeasuringWheel()
    enc.rotate(2 * math.pi)
    assert enc.count == 200
    enc.rotate(-3 * math.pi)
    assert enc.count == -100
    assert enc.revolutions == pytest.approx(-0.5)


def test_distance_to_pulses():
    enc = MeasuringWheel()
    enc.roll(math.pi * 0.03)  # one circumference
    assert enc.count == 200
    enc.reset()
    enc.roll(0.47)  # the paper: 1000 pulses is about 47 cm
    assert enc.count == 997
    assert 1000 * enc.metres_per_pulse == pytest.approx(0.4712, abs=1e-4)


def test_count_is_quantised_to_whole_pulses():
    enc = MeasuringWheel()
    enc.roll(0.6 * enc.metres_per_pulse)
    assert enc.count == 0
    enc.roll(0.6 * enc.metres_per_pulse)
    assert enc.count == 1
    enc.roll(-1.5 * enc.metres_per_pulse)
    assert enc.count == -1  # floor: 0.3 pulse behind the start


@pytest.mark.parametrize('kwargs', [{'diameter': 0.0}, {'diameter': -0.03},
                                    {'pulses_per_rev': 0}, {'pulses_per_rev': 2.5}])
def test_bad_wheel_raises(kwargs):
    with pytest.raises(ValueError):
        MeasuringWheel(**kwargs)


def test_wheel_follows_the_body_along_its_heading_only():
    with CrawlerSim('a') as sim:
        sim.reset(start_index=(0, 3))
        sim.advance(24)
        start = sim.encoder_count()
        pos, orn = sim.base_pose()
        heading = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 0]
        heading[2] = 0.0
        heading /= np.linalg.norm(heading)
        side = np.array([-heading[1], heading[0], 0.0])
        # Move the body 100 pulses (4.71 cm) forward, then 5 cm sideways.
        pb.resetBasePositionAndOrientation(sim._body, pos + 100 * 0.03 * math.pi / 200 * heading,
                                           orn, physicsClientId=sim._cid)
        sim.advance(8)
        assert abs(sim.encoder_count() - start - 100) <= 2
        pos, orn = sim.base_pose()
        pb.resetBasePositionAndOrientation(sim._body, pos + 0.05 * side, orn,
                                           physicsClientId=sim._cid)
        sim.advance(8)
        assert abs(sim.encoder_count() - start - 100) <= 2
