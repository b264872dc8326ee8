"""Benchmark the simulated crawlers: cost of one 0.2 s control step and of the Fig. 14 sweep.

Usage::

    python benchmarks/bench_robot.py            # per-step costs + sweep estimate (~20 s)
    python benchmarks/bench_robot.py --sweep    # also run the default `btac robot` sweep

Prints wall and CPU time per control step (physics: 48 substeps at 240 Hz) for each robot,
through the Gymnasium env and for the physics alone (``CrawlerSim.step_period``), per learner
step for BTAC and flat AC (the trusted step path ``btac robot`` uses), and the simulated
steps per second. The 3-minute
budget of the default sweep (2 robots x 2 algorithms x 20 seeds x 3000 steps, 2 jobs) is
checked against the measured CPU cost and, with --sweep, against the measured wall time. On
a shared machine wall times include waiting for the CPU; the load average is printed.
"""
import argparse
import os
import time

import numpy as np

from btac_ros.core.state_coding import state_point
from btac_ros.cli import robot_cli
from btac_ros.robots.envs import CrawlerEnv

BUDGET_S = 180.0
ROBOTS = ('a', 'b')  # the default sweep's robots
ALGORITHMS = ('btac', 'flat')  # the default sweep's learners


def time_env(robot, steps):
    """Return (wall s, cpu s) per control step of ``robot`` under uniformly random actions."""
    env = CrawlerEnv(robot)
    env.reset(seed=0)
    actions = np.random.default_rng(0).integers(0, 64, steps)
    wall, cpu = time.perf_counter(), time.process_time()
    for a in actions:
        env.step(int(a))
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    env.close()
    return wall / steps, cpu / steps


def time_physics(robot, steps):
    """Return the CPU s per control step of ``CrawlerSim.step_period`` (random targets)."""
    env = CrawlerEnv(robot)
    sim = env.sim
    sim.reset(seed=1)
    angles = sim.position_angles
    index = np.random.default_rng(1).integers(0, 8, (steps, 2))
    cpu = time.process_time()
    for i in index:
        sim.step_period(angles[(0, 1), i])
    cpu = time.process_time() - cpu
    env.close()
    return cpu / steps


def time_learner(algorithm, steps):
    """Return (wall s, cpu s) per learner step (TD update + action choice)."""
    agent, coder = robot_cli.make_learner(algorithm, np.random.default_rng(0))
    feats = [coder.active(state_point(divmod(s, 8), 8)) for s in range(64)]
    rewards = np.random.default_rng(1).integers(-20, 20, steps).astype(float).tolist()
    a = agent.start_trusted(*feats[0])
    wall, cpu = time.perf_counter(), time.process_time()
    for r in rewards:
        a = agent.step_trusted(r, *feats[a])
    return (time.perf_counter() - wall) / steps, (time.process_time() - cpu) / steps


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--steps', type=int, default=400, help='control steps timed per robot')
    parser.add_argument('--sweep', action='store_true', help='run the default sweep too')
    parser.add_argument('--jobs', type=int, default=2)
    args = parser.parse_args()
    print(f'load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores '
          f'(wall times on a shared machine include waiting for the CPU)')
    cpu_env = {}
    for robot in ROBOTS:
        wall, cpu = time_env(robot, args.steps)
        cpu_env[robot] = cpu
        physics = time_physics(robot, args.steps)
        print(f'robot {robot}: env step {wall * 1e3:.2f} ms wall, {cpu * 1e3:.2f} ms CPU '
              f'({1 / wall:.0f} simulated steps/s wall); physics alone {physics * 1e3:.2f} ms CPU')
    cpu_learn = {}
    for algorithm in ALGORITHMS:
        wall, cpu = time_learner(algorithm, 5 * args.steps)
        cpu_learn[algorithm] = cpu
        print(f'learner {algorithm}: {wall * 1e6:.0f} us wall, {cpu * 1e6:.0f} us CPU per step')
    per_run = {(r, a): 3000 * (cpu_env[r] + cpu_learn[a]) for r in cpu_env for a in cpu_learn}
    total_cpu = 20 * sum(per_run.values()) + 3000 * sum(cpu_env.values())
    estimate = total_cpu / args.jobs
    print(f'default sweep estimate from CPU cost: {total_cpu:.0f} CPU s, {estimate:.0f} s on '
          f'{args.jobs} idle cores -> {"fits" if estimate <= BUDGET_S else "does NOT fit"} '
          f'the {BUDGET_S:.0f} s budget')
    if args.sweep:
        seeds = list(range(20))
        wall = time.perf_counter()
        robot_cli.run_sweep(ROBOTS, ALGORITHMS, seeds, 3000, args.jobs)
        wall = time.perf_counter() - wall
        n = 3000 * (len(seeds) * 4 + 2)
        print(f'default sweep: {wall:.1f} s wall with {args.jobs} jobs, {n / wall:.0f} '
              f'simulated steps/s -> {"fits" if wall <= BUDGET_S else "does NOT fit"} the '
              f'{BUDGET_S:.0f} s budget (load average after: {os.getloadavg()[0]:.2f})')


if __name__ == '__main__':
    main()
