"""Cost and results of a user's robot file: the example hexapod (12 servos, xacro, meshes).

Usage::

    python benchmarks/bench_robot_file.py                # costs (~1 min)
    python benchmarks/bench_robot_file.py --learning     # + BTAC vs random, pretrain, held out

Costs (targets of docs/your_robot.md): loading the 12-joint URDF with its meshes (robot file,
xacro, mesh URIs, PyBullet; median of fresh loads, <= 1 s); the CPU per control step of the
physics alone and of ``btac robot``'s BTAC learner on one core, for robots of 2, 8 and 12
servos (>= 300 steps/s on 12), and the cost per joint (between C's 8 and the hexapod's 12
joints: both at 120 Hz). With ``--learning``: ``btac robot`` BTAC (the file's factored tree)
against random actions and the gait; ``btac pretrain`` with its defaults (its wall time,
<= 10 min); and the pretrained checkpoint against scratch on held-out variants 1000 and up.
Every number printed is measured in this run.
"""
import argparse
import pathlib
import statistics
import subprocess
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / 'examples' / 'hexapod.yaml'


def time_load(runs):
    """Return (first, median of the rest) s of loads: robot file, xacro, meshes, loadURDF.

    The first in this process also imports the xacro package.
    """
    from btac_ros.robots import models, urdf_file
    from btac_ros.robots.crawler import CrawlerSim
    times = []
    for _ in range(runs):
        models._load.cache_clear()
        urdf_file._TEMP.clear()   # a new resolved copy each time, as in a new process
        t = time.perf_counter()
        sim = CrawlerSim(models.model(EXAMPLE))
        times.append(time.perf_counter() - t)
        sim.close()
    return times[0], statistics.median(times[1:])


def time_physics(robot, steps):
    """Return the CPU ms per control step of the physics alone (random targets)."""
    from btac_ros.robots.crawler import CrawlerSim
    with CrawlerSim(robot) as sim:
        sim.reset(seed=1)
        index = np.random.default_rng(1).integers(0, sim.servo.positions,
                                                  (steps, sim.n_joints))
        cpu = time.process_time()
        for i in index:
            sim.step_period(sim.index_angles(i))
        return (time.process_time() - cpu) / steps * 1e3


def time_btac(robot, steps):
    """Return the CPU ms per step of a ``btac robot`` BTAC run (the robot's tree), warm."""
    from btac_ros.cli import robot_cli
    from btac_ros.robots.models import model
    algorithm = f'btac-{model(robot).tree_layout}'
    robot_cli.run_task(robot_cli.Task(str(robot), algorithm, 1, 50))   # warm: env, kernels
    cpu = time.process_time()
    robot_cli.run_task(robot_cli.Task(str(robot), algorithm, 0, steps))
    return (time.process_time() - cpu) / steps * 1e3


def btac(*argv):
    """Run a ``btac`` command; return its stdout (printed too)."""
    run = subprocess.run([sys.executable, '-m', 'btac_ros.cli', *map(str, argv)],
                         capture_output=True, text=True, check=True)
    print(run.stdout, end='', flush=True)
    return run.stdout


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--steps', type=int, default=1000, help='steps per cost run (1000)')
    parser.add_argument('--learning', action='store_true',
                        help='also btac robot, btac pretrain and the held-out comparison')
    parser.add_argument('--runs', type=int, default=10, help='seeds of the learning runs')
    parser.add_argument('--out', default='runs/bench_robot_file')
    args = parser.parse_args(argv)
    out = pathlib.Path(args.out)
    first, load = time_load(6)
    print(f'load of the 12-joint hexapod (xacro, 13 meshes, PyBullet): first {first:.3f} s, '
          f'then median {load:.3f} s of 5 (target <= 1 s)')
    print('| robot | servos | physics Hz | physics ms/step | btac robot ms/step | steps/s |')
    print('|---|---|---|---|---|---|')
    costs = {}
    for robot in ('a', 'c', EXAMPLE):
        from btac_ros.robots.models import model
        m = model(robot)
        physics, learner = time_physics(robot, args.steps), time_btac(robot, args.steps)
        costs[m.name] = (m.n_joints, physics, learner)
        print(f'| {m.name} | {m.n_joints} | {m.physics_hz:g} | {physics:.2f} | {learner:.2f} '
              f'| {1e3 / learner:.0f} |')
    (n8, p8, l8), (n12, p12, l12) = costs['c'], costs['hexapod']
    print(f'cost per joint (C -> hexapod, 120 Hz): physics {(p12 - p8) / (n12 - n8):.3f} ms, '
          f'btac robot {(l12 - l8) / (n12 - n8):.3f} ms per step; hexapod '
          f'{1e3 / l12:.0f} steps/s on one core (target >= 300)')
    if not args.learning:
        return 0
    btac('robot', '--robots', EXAMPLE, '--runs', args.runs, '--out', out / 'robot',
         '--no-plot')
    t = time.perf_counter()
    btac('pretrain', '--robot', EXAMPLE, '--out', out / 'pretrain', '--no-progress')
    wall = time.perf_counter() - t
    print(f'btac pretrain with the defaults: {wall:.0f} s wall (target <= 600 s)')
    btac('robot', '--robots', EXAMPLE, '--checkpoint', out / 'pretrain' / 'checkpoint.npz',
         '--variant-seed', 1000, '--runs', args.runs, '--out', out / 'held_out', '--no-plot')
    return 0


if __name__ == '__main__':
    sys.exit(main())
