"""Benchmark of the puddle-world sweep (docs/puddle.md, "Speed"). Prints what it measured.

    .venv/bin/python benchmarks/bench_puddle.py [--runs 100] [--jobs N] [--skip-sweep]

1. Loads (or compiles, on a cold numba cache) every kernel and reports how long
   that took.
2. Runs the paper's full default sweep (btac, btac-random, flat, q, sarsa x
   m = 4, 8, 16, 32, 64 x ``--runs`` runs x 200 trials) with ``--jobs`` threads
   and prints wall time, environment steps and steps per second.
3. Per-step cost of BTAC and of the flat actor-critic, one thread, at
   m = 4, 64 (and ``--large`` m = 256, 1024): CPU time per environment step over
   ``--step-runs`` full 200-trial runs, and the ratios m=64 / m=4.

Not a test: timings depend on the machine and on whatever else runs on it.
"""
import argparse
import os
import sys
import time

from btac_ros.puddle import sweep


def per_step_cost(algorithm, m, n_runs, n_trials=200):
    """Return (CPU ns per env step, wall ns per env step, steps) over n_runs runs."""
    cpu0, wall0 = time.process_time(), time.perf_counter()
    steps = 0
    for run in range(n_runs):
        steps += sweep.run_one(algorithm, m, run, n_trials, 12345)[1]
    cpu = time.process_time() - cpu0
    wall = time.perf_counter() - wall0
    return cpu / steps * 1e9, wall / steps * 1e9, steps


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=100)
    parser.add_argument('--jobs', type=int, default=os.cpu_count() or 1)
    parser.add_argument('--step-runs', type=int, default=10)
    parser.add_argument('--large', action='store_true', help='also m = 256 and 1024')
    parser.add_argument('--skip-sweep', action='store_true')
    args = parser.parse_args(argv)

    t0 = time.perf_counter()
    for algorithm in sweep.ALGORITHMS:
        sweep.run_one(algorithm, 4, 0, 1, 0)
    load = time.perf_counter() - t0
    print(f'kernel load/compile: {load:.1f} s '
          f'({"cold cache: compiled" if load > 3.0 else "warm numba cache"}); '
          f'the sweep time below excludes it')
    print(f'os.getloadavg() before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs')

    if not args.skip_sweep:
        actions = (4, 8, 16, 32, 64)
        cpu0, wall0 = time.process_time(), time.perf_counter()
        result = sweep.run_sweep(sweep.ALGORITHMS, actions, args.runs, 200, 0, jobs=args.jobs)
        wall = time.perf_counter() - wall0
        cpu = time.process_time() - cpu0
        steps = result.total_steps
        print(f'full sweep: {len(sweep.ALGORITHMS)} algorithms x m={actions} x {args.runs} '
              f'runs x 200 trials, {args.jobs} threads')
        print(f'  wall time          {wall:8.1f} s   (process CPU {cpu:.1f} s)')
        print(f'  environment steps  {steps:>12,d}')
        print(f'  steps per second   {steps / wall / 1e6:8.2f} M')
        for algorithm in sweep.ALGORITHMS:
            row = '  '.join(f'm={m}: {result.steps[(algorithm, m)] / 1e6:5.2f}M'
                            for m in actions)
            print(f'  {algorithm:<12} {row}')
        print(f'os.getloadavg() after: {os.getloadavg()[0]:.2f}')

    sizes = (4, 64, 256, 1024) if args.large else (4, 64)
    print(f'per-step cost, one thread, {args.step_runs} runs x 200 trials each '
          f'(CPU ns / env step; wall in brackets):')
    cost = {}
    for algorithm in ('btac', 'flat'):
        for m in sizes:
            cpu_ns, wall_ns, steps = per_step_cost(algorithm, m, args.step_runs)
            cost[(algorithm, m)] = cpu_ns
            print(f'  {algorithm:<5} m={m:<5} {cpu_ns:8.0f} ns  [{wall_ns:8.0f}]  '
                  f'({steps:,d} steps)')
    for algorithm in ('btac', 'flat'):
        ratios = '  '.join(f'm={m}/m=4: {cost[(algorithm, m)] / cost[(algorithm, 4)]:.2f}'
                           for m in sizes[1:])
        print(f'  {algorithm:<5} {ratios}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
