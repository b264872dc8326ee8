"""Benchmark ``btac sweep`` on one machine: Ray against local processes, in the same run.

Usage::

    python benchmarks/bench_sweep.py                 # 2 cells x 2 robots x 2 algorithms x 8 seeds
    python benchmarks/bench_sweep.py --runs 4 --steps 1000 --repeats 1   # quicker

Runs the same sweep (alpha_pi = 0.1, 0.3 on Robots A and B, BTAC and flat AC) with
``--executor local`` and ``--executor ray`` (a Ray instance of ``--jobs`` CPUs started and
stopped by the sweep, as a user would run it), alternating, ``--repeats`` times each, into fresh
folders. Prints each wall time (Ray's includes starting Ray, also timed on its own), the
medians, the ratio ray / local of the medians against the 15 % budget, and whether the two
sweep.csv files are byte-identical. On a shared machine wall times include waiting for the
CPU; the load average is printed.
"""
import argparse
import contextlib
import os
import statistics
import tempfile
import time

from btac_ros.cli import main as btac

BUDGET = 1.15


def time_sweep(out, executor, args):
    """Return the wall time (s) of one ``btac sweep`` into ``out``, and its CSV bytes."""
    argv = ['sweep', '--out', out, '--robots', 'a,b', '--algorithms', 'btac,flat',
            '--param', 'alpha_pi=0.1,0.3', '--runs', str(args.runs), '--steps', str(args.steps),
            '--jobs', str(args.jobs), '--executor', executor, '--no-plot']
    wall = time.perf_counter()
    with open(os.devnull, 'w') as null, contextlib.redirect_stdout(null), \
            contextlib.redirect_stderr(null):
        code = btac(argv)
    wall = time.perf_counter() - wall
    if code != 0:
        raise SystemExit(f'btac sweep --executor {executor} failed with status {code}')
    with open(os.path.join(out, 'sweep.csv'), 'rb') as f:
        return wall, f.read()


def time_ray_start(jobs):
    """Return the wall time (s) of ray.init(num_cpus=jobs) plus ray.shutdown()."""
    import ray
    wall = time.perf_counter()
    ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False,
             configure_logging=False)
    ray.shutdown()
    return time.perf_counter() - wall


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=8, help='seeds per cell (8)')
    parser.add_argument('--steps', type=int, default=3000, help='steps per run (3000)')
    parser.add_argument('--jobs', type=int, default=2, help='workers / Ray CPUs (2)')
    parser.add_argument('--repeats', type=int, default=2, help='sweeps per executor (2)')
    args = parser.parse_args()
    n_runs = 2 * 2 * 2 * args.runs + 2
    print(f'load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; '
          f'{n_runs} runs of {args.steps} steps per sweep, {args.jobs} jobs')
    print(f'ray.init + shutdown alone: {time_ray_start(args.jobs):.1f} s')
    walls = {'local': [], 'ray': []}
    csvs = {}
    with tempfile.TemporaryDirectory(prefix='bench_sweep_') as tmp:
        for k in range(args.repeats):
            for executor in ('local', 'ray'):
                wall, data = time_sweep(os.path.join(tmp, f'{executor}{k}'), executor, args)
                walls[executor].append(wall)
                csvs.setdefault(executor, data)
                print(f'  {executor:5s} sweep {k + 1}: {wall:6.1f} s wall '
                      f'({n_runs * args.steps / wall:.0f} simulated steps/s)')
    local, ray = statistics.median(walls['local']), statistics.median(walls['ray'])
    ratio = ray / local
    print(f'median wall: local {local:.1f} s, ray {ray:.1f} s; ray / local = {ratio:.3f} -> '
          f'{"within" if ratio <= BUDGET else "NOT within"} the {BUDGET - 1:.0%} budget')
    print(f'sweep.csv byte-identical (local vs ray): {csvs["local"] == csvs["ray"]}')
    print(f'load average after: {os.getloadavg()[0]:.2f}')


if __name__ == '__main__':
    main()
