"""Steps per second of RosRobotEnv (1, 2 and 4 robots through the graph) and of CrawlerEnv.

``make_vector(n)`` runs n simulator nodes in n namespaces and steps them one after the
other (gymnasium's SyncVectorEnv); each step is one lockstep exchange per robot. The
in-process CrawlerEnv is measured in the same run, before and after.

    .venv/bin/python benchmarks/bench_gym.py --steps 500 --robot a
"""
import argparse
import os
import random
import sys
import tempfile
import time

import numpy as np


def in_process(robot, steps, seed=0):
    """Return the steps/s of CrawlerEnv stepping random actions."""
    from btac_ros.robots.envs import CrawlerEnv
    env = CrawlerEnv(robot)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    start = time.perf_counter()
    for _ in range(steps):
        env.step(int(rng.integers(env.action_space.n)))
    rate = steps / (time.perf_counter() - start)
    env.close()
    return rate


def vector(robot, n, steps, seed=0):
    """Return the env steps/s (robots x steps / s) of make_vector(n) stepping random actions."""
    from btac_ros.gym import make_vector
    vec = make_vector(n, robot=robot, log_dir=tempfile.mkdtemp(prefix='bench_gym_'))
    try:
        vec.reset(seed=seed)
        rng = np.random.default_rng(seed)
        size = vec.single_action_space.n
        start = time.perf_counter()
        for _ in range(steps):
            vec.step(rng.integers(size, size=n))
        return n * steps / (time.perf_counter() - start)
    finally:
        vec.close()


def main(argv=None):
    parser = argparse.ArgumentParser(description='Steps/s of RosRobotEnv against CrawlerEnv.')
    parser.add_argument('--steps', type=int, default=500, help='steps per robot')
    parser.add_argument('--robot', default='a')
    parser.add_argument('--robots', default='1,2,4', help='vector sizes')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.SystemRandom().randint(1, 90)))
    os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='bench_gym_log_'))
    before = in_process(args.robot, args.steps)
    rates = {n: vector(args.robot, n, args.steps) for n in map(int, args.robots.split(','))}
    after = in_process(args.robot, args.steps)
    base = (before + after) / 2
    print(f'bench_gym: robot {args.robot}, {args.steps} steps per robot, load average '
          f'{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores')
    print(f'  CrawlerEnv (in process): {base:.0f} steps/s ({before:.0f} before, '
          f'{after:.0f} after)')
    for n, rate in rates.items():
        print(f'  RosRobotEnv x {n} (make_vector, lockstep): {rate:.0f} env steps/s = '
              f'{rate / base:.2f} x CrawlerEnv')
    return 0


if __name__ == '__main__':
    sys.exit(main())
