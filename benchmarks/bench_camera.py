"""Cost of the camera progress per step: PyBullet's CPU render and the ArUco tracker.

For each robot, ``--frames`` steps of random actions: the median and p95 time of
``FloorCamera.render`` (320x240, ER_TINY_RENDERER) and of ``FloorTracker.track`` (detect,
floor pose, ray), and the tracking error against the body's true position.

    .venv/bin/python benchmarks/bench_camera.py --frames 300
"""
import argparse
import os
import sys
import time

import numpy as np

from btac_ros.robots.camera import FloorCamera
from btac_ros.robots.camera_layout import MARKER_ID
from btac_ros.robots.crawler import CrawlerSim
from btac_ros.vision.floor_tracker import FloorTracker


def measure(robot, frames, seed=0):
    """Return (render s, track s, errors m, misses) over ``frames`` random steps."""
    sim = CrawlerSim(robot, seed=seed)
    camera = FloorCamera(sim)
    camera.render()
    tracker = FloorTracker(camera.K, camera.floor_markers, MARKER_ID, camera.marker_pose()[0][2])
    rng = np.random.default_rng(seed)
    render, track, errors, misses = [], [], [], 0
    for _ in range(frames):
        sim.step_period(sim.index_angles(rng.integers(0, sim.servo.positions, sim.n_joints)))
        if camera.outside():
            camera.carry_back()
        t0 = time.perf_counter()
        image = camera.render()
        t1 = time.perf_counter()
        found = tracker.track(image)
        track.append(time.perf_counter() - t1)
        render.append(t1 - t0)
        if found is None:
            misses += 1
            continue
        (x, y, _), _ = sim.base_pose()
        errors.append(np.hypot(found[0] - x, found[1] - y))
    sim.close()
    return np.array(render), np.array(track), np.array(errors), misses


def main(argv=None):
    parser = argparse.ArgumentParser(description='Render and tracking cost per camera step.')
    parser.add_argument('--frames', type=int, default=300)
    parser.add_argument('--robots', default='a,c')
    args = parser.parse_args(argv)
    print(f'bench_camera: {args.frames} frames per robot, 320x240, load average '
          f'{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores')
    for robot in args.robots.split(','):
        render, track, errors, misses = measure(robot, args.frames)
        total = render + track
        print(f'  robot {robot}: render median {np.median(render) * 1e3:.1f} ms (p95 '
              f'{np.percentile(render, 95) * 1e3:.1f}), track median '
              f'{np.median(track) * 1e3:.2f} ms (p95 {np.percentile(track, 95) * 1e3:.2f}), '
              f'render + track median {np.median(total) * 1e3:.1f} ms; error median '
              f'{np.median(errors) * 1e3:.1f} mm, p95 {np.percentile(errors, 95) * 1e3:.1f} mm; '
              f'{misses} of {args.frames} frames without the marker')
    return 0


if __name__ == '__main__':
    sys.exit(main())
