"""Robot C (8-servo quadruped): gait speed, random-action travel and the cost of one step.

Usage::

    python benchmarks/bench_robot_c.py              # 8 random seeds x 500 steps (~1 min)
    python benchmarks/bench_robot_c.py --seeds 20 --steps 1000

Prints the hand-written gait's speed (cm per 0.2 s step, and pulses), the distance of
uniformly random actions per seed and its mean as a fraction of the gait's distance, the
speed of partial gaits (some joints follow the gait, the others are random; 3 seeds x 100
steps, as a fraction of the full gait's speed over the same steps), and the
CPU ms per control step under random actions for Robots A and C, of ``CrawlerSim.step_period``
(physics) and of ``CrawlerEnv.step`` (physics + the env), timed alternately in the same run
(medians of repeats, and the C / A ratio). CPU time, not wall time: on a shared machine the
wall clock includes waiting for the CPU; the load average is printed.
"""
import argparse
import os
import time

import numpy as np

from btac_ros.robots.crawler import CrawlerSim
from btac_ros.robots.envs import CrawlerEnv
from btac_ros.robots.gaits import gait, run_gait
from btac_ros.robots.wheel import MeasuringWheel

CM_PER_PULSE = MeasuringWheel().metres_per_pulse * 100


def random_run(sim, seed, steps):
    """Return the final pulse count of ``steps`` uniformly random targets after reset(seed)."""
    sim.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        sim.step_period(sim.index_angles(rng.integers(0, sim.servo.positions, sim.n_joints)))
    return sim.encoder_count()


# (name, joints that follow the gait; the others take uniformly random targets)
PARTIAL_GAITS = (('front-left leg', (0, 1)), ('diagonal legs FL + RR', (0, 1, 6, 7)),
                 ('three legs', (0, 1, 2, 3, 4, 5)), ('all but the RR knee', tuple(range(7))),
                 ('hips only', (0, 2, 4, 6)), ('knees only', (1, 3, 5, 7)))


def partial_gait(sim, joints, seed, steps):
    """Return the pulses per step when ``joints`` follow the gait and the others are random."""
    cycle = gait(sim.robot)
    follow = np.zeros(sim.n_joints, dtype=bool)
    follow[list(joints)] = True
    sim.reset(seed=seed, start_index=cycle[-1])
    rng = np.random.default_rng(seed)
    for t in range(steps):
        random = rng.integers(0, sim.servo.positions, sim.n_joints)
        sim.step_period(sim.index_angles(np.where(follow, cycle[t % len(cycle)], random)))
    return sim.encoder_count() / steps


def cpu_per_step(sim, seed, steps):
    """Return the CPU s per control step of random targets."""
    sim.reset(seed=seed)
    index = np.random.default_rng(seed).integers(0, sim.servo.positions, (steps, sim.n_joints))
    cpu = time.process_time()
    for i in index:
        sim.step_period(sim.index_angles(i))
    return (time.process_time() - cpu) / steps


def cpu_per_env_step(env, seed, steps):
    """Return the CPU s per ``env.step`` of uniformly random flat actions."""
    env.reset(seed=seed)
    actions = np.random.default_rng(seed).integers(0, env.n_actions, steps)
    cpu = time.process_time()
    for a in actions:
        env.step(int(a))
    return (time.process_time() - cpu) / steps


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seeds', type=int, default=8, help='random-action seeds (8)')
    parser.add_argument('--steps', type=int, default=500, help='steps per run (500)')
    parser.add_argument('--repeats', type=int, default=5, help='timing repeats (5)')
    args = parser.parse_args()
    print(f'load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores')
    with CrawlerSim('c') as sim:
        gait_pulses = int(run_gait(sim, args.steps)[-1])
        gait_cm = gait_pulses * CM_PER_PULSE
        print(f'robot c gait: {gait_cm / args.steps:.3f} cm/step '
              f'({gait_pulses / args.steps:.1f} pulses/step) over {args.steps} steps')
        random_cm = np.array([random_run(sim, s, args.steps) for s in range(args.seeds)])
        random_cm = random_cm * CM_PER_PULSE
        print(f'robot c random actions, {args.seeds} seeds x {args.steps} steps: '
              f'{np.array2string(random_cm, precision=1)} cm; mean {random_cm.mean():.1f} cm '
              f'= {100 * random_cm.mean() / gait_cm:.1f} % of the gait '
              f'(mean |d| {100 * np.abs(random_cm).mean() / gait_cm:.1f} %)')
        full = partial_gait(sim, range(sim.n_joints), 0, 100)
        for name, joints in PARTIAL_GAITS:
            speed = np.mean([partial_gait(sim, joints, s, 100) for s in range(3)])
            print(f'robot c partial gait, {name} (others random): {100 * speed / full:.1f} % '
                  f'of the gait speed')
    envs = {'a': CrawlerEnv('a'), 'c': CrawlerEnv('c')}
    physics = {r: [] for r in envs}
    stepping = {r: [] for r in envs}
    for k in range(args.repeats):
        for robot, env in envs.items():
            physics[robot].append(cpu_per_step(env.sim, k, 200))
            stepping[robot].append(cpu_per_env_step(env, k, 200))
    for env in envs.values():
        env.close()
    for name, times in (('CrawlerSim.step_period', physics), ('CrawlerEnv.step', stepping)):
        med = {r: float(np.median(t)) * 1e3 for r, t in times.items()}
        print(f'{name}: robot a {med["a"]:.2f} ms, robot c {med["c"]:.2f} ms CPU per step '
              f'(median of {args.repeats} x 200 random steps); c / a = '
              f'{med["c"] / med["a"]:.2f}')


if __name__ == '__main__':
    main()
