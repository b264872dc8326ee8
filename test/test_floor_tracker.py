"""The marker tracker on rendered frames: known poses found, misses said, physics untouched."""
import math

import numpy as np
import pytest

from btac_ros.robots.camera import FloorCamera, marker_height
from btac_ros.robots.camera_layout import MARKER_ID, MARKER_SIZE
from btac_ros.robots.crawler import CrawlerSim
from btac_ros.vision.floor_tracker import FloorTracker, NO_FLOOR, NO_MARKER


@pytest.fixture(scope='module')
def scene():
    sim = CrawlerSim('a', seed=4)
    camera = FloorCamera(sim)
    camera.render()
    yield sim, camera, FloorTracker(camera.K, camera.floor_markers, MARKER_ID,
                                    camera.marker_pose()[0][2])
    sim.close()


@pytest.mark.parametrize('x, y', [(0.0, 0.0), (0.3, 0.1), (-0.05, -0.2), (0.55, 0.2)])
def test_known_poses_are_found_within_a_few_millimetres(scene, x, y):
    sim, camera, tracker = scene
    sim.carry_to(x, y)
    found = tracker.track(camera.render())
    assert found is not None, tracker.problem
    tx, ty, yaw, side = found
    (bx, by, _), _ = sim.base_pose()
    assert math.hypot(tx - bx, ty - by) < 0.005
    assert side == pytest.approx(MARKER_SIZE, rel=0.1)
    assert abs(yaw) < 0.15                      # the robot faces +x, as it started


def test_a_frame_without_the_marker_is_a_miss_and_says_why(scene):
    sim, camera, tracker = scene
    assert tracker.track(camera.render(hidden=True)) is None and tracker.problem == NO_MARKER
    blank = FloorTracker(camera.K, camera.floor_markers, MARKER_ID)
    assert blank.track(np.full((240, 320, 3), 128, np.uint8)) is None
    assert blank.problem == NO_FLOOR and blank.detection_rate == 0.0


def test_the_camera_leaves_the_physics_alone():
    """The markers are visual only: the same commands give the same wheel counts."""
    counts = []
    for camera_on in (False, True):
        sim = CrawlerSim('a', seed=1)
        camera = FloorCamera(sim) if camera_on else None
        rng = np.random.default_rng(0)
        run = []
        for _ in range(40):
            sim.step_period(sim.index_angles(rng.integers(0, 8, 2)))
            if camera is not None:
                camera.render()
            run.append(sim.encoder_count())
        counts.append(run)
        sim.close()
    assert counts[0] == counts[1] and counts[0][-1] != 0


def test_leaving_the_area_and_the_carry_back(scene):
    sim, camera, _ = scene
    x0, _, x1, _ = camera.area
    sim.carry_to(x1 + 0.05, 0.0)
    assert camera.outside()
    camera.carry_back()
    assert not camera.outside()
    (x, y, _), _ = sim.base_pose()
    assert (x, y) == pytest.approx(camera.start, abs=1e-6)


def test_bad_tracker_settings_are_refused(scene):
    _, camera, _ = scene
    with pytest.raises(ValueError, match='at least 4'):
        FloorTracker(camera.K, {10: (0, 0)}, MARKER_ID)
    with pytest.raises(ValueError, match='dictionary'):
        FloorTracker(camera.K, camera.floor_markers, MARKER_ID, dictionary='DICT_NONE')
    with pytest.raises(ValueError, match='also a floor marker'):
        FloorTracker(camera.K, camera.floor_markers, 10)


def test_the_marker_rides_on_the_robots_back():
    assert 0.03 < marker_height('a') < 0.1 and 0.02 < marker_height('c') < 0.1
