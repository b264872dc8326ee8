"""Figures of the simulated robots for docs/robots.md (PyBullet's CPU renderer, DIRECT mode).

``python -m btac_ros.cli.robot_figures docs/figures`` writes ``robot_models.png``
(Robots A, B and C in the poses of their hand-written gaits) and ``robot_servo_lag.png``
(commanded vs measured angles of the first two joints during the gaits: the servo lag behind
the hidden state).
"""
import pathlib
import sys

import numpy as np

from btac_ros.cli.figures import pyplot
from btac_ros.robots.crawler import CrawlerSim
from btac_ros.robots.gaits import gait
from btac_ros.robots.models import ROBOTS


def gait_strip(robot, width=320, height=240):
    """Return one image per pose of ``robot``'s gait (the first four), each after one step."""
    images = []
    with CrawlerSim(robot) as sim:
        cycle = gait(robot)
        sim.reset(start_index=cycle[-1])
        for index in cycle[:4]:
            sim.step_period(sim.index_angles(index))
            images.append((index, sim.camera_image(width=width, height=height)))
    return images


def servo_trace(robot, steps=12, every=4):
    """Run ``robot``'s gait; return (t s, commanded rad [n, N], measured rad [n, N])."""
    t, commanded, measured = [], [], []
    with CrawlerSim(robot) as sim:
        cycle = gait(robot)
        sim.reset(start_index=cycle[-1])
        for k in range(steps):
            target = sim.index_angles(cycle[k % len(cycle)])
            sim.set_targets(target)
            for _ in range(sim.substeps_per_period // every):
                sim.advance(every)
                t.append(sim.sim_time)
                commanded.append(target)
                measured.append(sim.joint_positions())
    return np.array(t), np.array(commanded), np.array(measured)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    folder = pathlib.Path(argv[0] if argv else 'docs/figures')
    folder.mkdir(parents=True, exist_ok=True)
    plt = pyplot()
    fig, axes = plt.subplots(len(ROBOTS), 4, figsize=(12, 2.4 * len(ROBOTS)))
    for row, robot in zip(axes, ROBOTS):
        for ax in row:
            ax.axis('off')
        for ax, (index, image) in zip(row, gait_strip(robot)):
            ax.imshow(image)
            ax.set_title(f'Robot {robot.upper()}: targets {index}', fontsize=7)
    fig.tight_layout()
    fig.savefig(folder / 'robot_models.png', dpi=100)
    plt.close(fig)
    fig, axes = plt.subplots(1, len(ROBOTS), figsize=(5.5 * len(ROBOTS), 3.4))
    names = {'a': ('shoulder (joint1)', 'elbow (joint2)'),
             'b': ('bend (joint1)', 'twist (joint2)'),
             'c': ('front-left hip', 'front-left knee')}
    for ax, robot in zip(axes, ROBOTS):
        t, commanded, measured = servo_trace(robot)
        for j, colour in enumerate(('tab:blue', 'tab:orange')):
            ax.step(t, commanded[:, j], where='pre', color=colour, ls='--', lw=1,
                    label=f'{names[robot][j]} commanded')
            ax.plot(t, measured[:, j], color=colour, label=f'{names[robot][j]} measured')
        ax.set_title(f'Robot {robot.upper()}: hand-written gait, servo lag')
        ax.set_xlabel('time (s)')
        ax.set_ylabel('joint angle (rad)')
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc='lower right')
    fig.tight_layout()
    fig.savefig(folder / 'robot_servo_lag.png', dpi=100)
    plt.close(fig)
    return 0


if __name__ == '__main__':
    sys.exit(main())
