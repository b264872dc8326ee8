"""Speed of the ROS 2 graph in lockstep: steps/s and the learner's latency percentiles.

Runs ``btac graph`` (simulator and learner as two processes) for ``--steps`` lockstep steps
and prints what it measured: the learner's steps per second between its first and last
step (start-up excluded), the whole run's wall time, and the observation-to-command
latency of the learner (from the callback of the message completing an observation to
the publish of the command) at p50 / p90 / p99 / max. Targets (issue 4): >= 400 steps/s,
p99 <= 2 ms. The machine's load average is printed with the result, since other work on
the same cores slows both processes.

    .venv/bin/python benchmarks/bench_graph.py --steps 3000
"""
import argparse
import json
import os
import pathlib
import re
import sys
import tempfile
import time

from btac_ros.experiments import graph


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--steps', type=int, default=3000)
    parser.add_argument('--robot', default='a')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--out', default=None, help='run folder (default: a temporary one)')
    args = parser.parse_args(argv)
    out = pathlib.Path(args.out or tempfile.mkdtemp(prefix='bench_graph_'))
    load_before = os.getloadavg()
    t0 = time.monotonic()
    code, wall = graph.run_graph(args.robot, args.steps, args.seed, out, progress=False)
    if code != 0:
        print(f'learner exited with {code}; see {out / "learner.log"}', file=sys.stderr)
        return 1
    info = json.loads((out / 'summary.json').read_text())
    lat = info['latency_ms']
    print(f'bench_graph: robot {args.robot}, {info["steps"]} lockstep steps, 2 processes')
    print(f'  stepping: {info["stepping_s"]:.2f} s -> {info["steps_per_s"]:.0f} steps/s '
          f'(target >= 400)')
    print(f'  whole run incl. start-up and shutdown: {time.monotonic() - t0:.2f} s '
          f'(graph {wall:.2f} s)')
    print(f'  learner observation-to-command latency (n={lat["n"]}): p50 {lat["p50"]:.3f} ms, '
          f'p90 {lat["p90"]:.3f} ms, p99 {lat["p99"]:.3f} ms, max {lat["max"]:.3f} ms '
          f'(target p99 <= 2 ms)')
    # Lockstep is a ping-pong: at most one process computes at a time, so even on idle
    # cores the step rate cannot beat 1 / (CPU per step of both); DDS wake-ups come on top.
    found = re.search(r'stepped (\d+) commands; CPU from the first to the last: ([\d.]+) s',
                      (out / 'simulator.log').read_text())
    if found:
        sim_ms = float(found.group(2)) / max(int(found.group(1)) - 1, 1) * 1e3
        learner_ms = info['cpu_stepping_s'] / max(info['steps'] - 1, 1) * 1e3
        print(f'  CPU per step while stepping: simulator {sim_ms:.3f} ms, learner '
              f'{learner_ms:.3f} ms -> at most {1e3 / (sim_ms + learner_ms):.0f} steps/s '
              'with both processes on otherwise idle cores')
    print(f'  load average before/after (1 min): {load_before[0]:.2f} / '
          f'{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores')
    print(f'  run folder: {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
