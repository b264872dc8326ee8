"""Robot C (8-servo quadruped): gait speed, random-action travel and the cost of one step.

Usage::

    python benchmarks/bench_robot_c.py              # 8 random seeds x 500 steps (~1 min)
    python benchmarks/bench_robot_c.py --seeds 20 --steps 1000

Prints the hand-written gait's speed (cm per 0.2 s step, and pulses), the distance of
uniformly random actions per seed and its mean as a fraction of the gait's distance, and the
CPU ms per control step of ``CrawlerSim.step_period`` under random targets for Robots A and C,
timed alternately in the same run (medians of repeats, and their ratio). Wall times on a
shared machine include waiting for the CPU; the load average is printed.
"""
import argparse
import os
import time

import numpy as np

from btac_ros.robots.crawler import CrawlerSim
from btac_ros.robots.gaits import run_gait
from btac_ros.robots.wheel import MeasuringWheel

CM_PER_PULSE = MeasuringWheel().metres_per_pulse * 100


def random_run(sim, seed, steps):
    """Return the final pulse count of ``steps`` uniformly random targets after reset(seed)."""
    sim.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        sim.step_period(sim.index_angles(rng.integers(0, sim.servo.positions, sim.n_joints)))
    return sim.encoder_count()


def cpu_per_step(sim, seed, steps):
    """Return the CPU s per control step of random targets."""
    sim.reset(seed=seed)
    index = np.random.default_rng(seed).integers(0, sim.servo.positions, (steps, sim.n_joints))
    cpu = time.process_time()
    for i in index:
        sim.step_period(sim.index_angles(i))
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
    sims = {'a': CrawlerSim('a'), 'c': CrawlerSim('c')}
    times = {r: [] for r in sims}
    for k in range(args.repeats):
        for robot, sim in sims.items():
            times[robot].append(cpu_per_step(sim, k, 200))
    for sim in sims.values():
        sim.close()
    med = {r: float(np.median(t)) * 1e3 for r, t in times.items()}
    for robot, sim_ms in med.items():
        print(f'robot {robot}: CrawlerSim.step_period {sim_ms:.2f} ms CPU per step (median of '
              f'{args.repeats} x 200 random steps)')
    print(f'robot c / robot a cost ratio: {med["c"] / med["a"]:.2f}')


if __name__ == '__main__':
    main()
