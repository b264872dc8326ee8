"""Figures of the robots (docs/robots.md): a rendered picture and the servo-lag trace."""
import numpy as np

from btac_ros.robots.crawler import CrawlerSim
from btac_ros.cli.robot_figures import servo_trace


def test_camera_image_shows_the_robot():
    with CrawlerSim('a') as sim:
        image = sim.camera_image(width=64, height=48)
    assert image.shape == (48, 64, 3) and image.dtype == np.uint8
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 10  # not a blank frame


def test_servo_trace_lags_behind_the_command():
    t, commanded, measured = servo_trace('a', steps=2, every=8)
    assert t.shape == (12,) and commanded.shape == measured.shape == (12, 2)
    np.testing.assert_allclose(t[-1], 0.4)
    # The gait's first move is a 7-position elbow jump: still far off after 0.1 s.
    assert abs(measured[2, 1] - commanded[2, 1]) > 0.3
