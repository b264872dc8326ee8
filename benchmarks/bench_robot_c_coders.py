"""The state codings compared on Robot C: which lets the learners find a gait in 5000 steps.

For each coding ('hashed', 'pairs'; both unit-norm, ``btac_ros.core.state_coding``) and each
learner, paired seeds x 5000 steps of ``btac robot``'s run on Robot C. Prints, per cell, the
distance over the last 1000 steps as a percentage of the hand-written gait's (mean and
standard error over the seeds) and the learner's CPU time per step (median over the runs).

    python benchmarks/bench_robot_c_coders.py --seeds 0,1,2,3 --jobs 2
"""
import argparse
from concurrent.futures import ProcessPoolExecutor
import multiprocessing
import time

import numpy as np

from btac_ros.cli import robot_cli

CODINGS = ('hashed', 'pairs')
LEARNERS = ('btac-alternating', 'btac-factored', 'flat-factored')


def run_one(task):
    from btac_ros.robots.envs import CrawlerEnv
    coding, algorithm, seed, steps = task
    env = CrawlerEnv('c', max_episode_steps=10 ** 9)
    t0 = time.process_time()
    curve = robot_cli.run_learner(env, algorithm, seed, steps, coding=coding)
    return task, curve, (time.process_time() - t0) / steps


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seeds', default='0,1,2,3')
    parser.add_argument('--steps', type=int, default=5000)
    parser.add_argument('--jobs', type=int, default=2)
    args = parser.parse_args()
    seeds = [int(s) for s in args.seeds.split(',')]
    tasks = [(c, a, s, args.steps) for c in CODINGS for a in LEARNERS for s in seeds]
    t0 = time.monotonic()
    with ProcessPoolExecutor(args.jobs, mp_context=multiprocessing.get_context('spawn')) as pool:
        out = {task: (curve, cpu) for task, curve, cpu in pool.map(run_one, tasks)}
    wall = time.monotonic() - t0
    from btac_ros.robots.envs import CrawlerEnv
    gait = robot_cli.run_reference_gait(CrawlerEnv('c'), args.steps) * robot_cli.CM_PER_PULSE
    gait_last = robot_cli.last_distance(gait)
    print(f'Robot C, {len(seeds)} seeds x {args.steps} steps; gait {gait_last:.1f} cm over the '
          f'last 1000 steps; wall {wall:.0f} s with {args.jobs} jobs')
    print(f'{"coding":8s} {"learner":18s} {"last 1000 (% of gait)":>24s} {"ms/step":>9s}')
    for coding in CODINGS:
        for algorithm in LEARNERS:
            pct = np.array([robot_cli.last_distance(out[(coding, algorithm, s, args.steps)][0]
                                                    * robot_cli.CM_PER_PULSE) / gait_last * 100
                            for s in seeds])
            ms = np.median([out[(coding, algorithm, s, args.steps)][1] for s in seeds]) * 1e3
            se = pct.std(ddof=1) / np.sqrt(len(pct)) if len(pct) > 1 else float('nan')
            print(f'{coding:8s} {algorithm:18s} {pct.mean():16.1f} +- {se:4.1f} {ms:9.2f}')


if __name__ == '__main__':
    main()
