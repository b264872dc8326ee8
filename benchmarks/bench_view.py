"""Cost of the live view: lockstep graph throughput with and without ``--view-rrd``.

Runs ``btac graph`` ``--pairs`` times without and with the viewer node writing a recording,
the order swapped every other pair (plain, viewed, viewed, plain, ...), and prints the median
steps/s of each (the learner's steps per second between its first and last step), their
ratio (target: the viewed graph keeps at least 85 %), the viewer's CPU per step and the
recording's size per step.

    python benchmarks/bench_view.py --steps 3000 --pairs 3
"""
import argparse
import json
import pathlib
import re
import statistics
import tempfile

from btac_ros.cli import graph


def one(out, steps, seed, viewed):
    view = ('--rrd', str(out / 'run.rrd')) if viewed else ()
    code, _ = graph.run_graph(graph.GraphRun('a', steps, seed, out, progress=False, view=view))
    if code != 0:
        raise SystemExit(f'learner exited with {code}; see {out / "learner.log"}')
    info = json.loads((out / 'summary.json').read_text())
    cpu = None
    if viewed:
        found = re.search(r'viewed (\d+) messages .* CPU ([\d.]+) s',
                          (out / 'viewer.log').read_text())
        cpu = float(found.group(2)) / steps * 1e3 if found else None
    return info['steps_per_s'], cpu


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--steps', type=int, default=3000)
    parser.add_argument('--pairs', type=int, default=3)
    parser.add_argument('--seed', type=int, default=0)
    args = parser.parse_args(argv)
    root = pathlib.Path(tempfile.mkdtemp(prefix='bench_view_'))
    plain, viewed, cpus, sizes = [], [], [], []
    for i in range(args.pairs):
        for view in (False, True) if i % 2 == 0 else (True, False):
            out = root / f'{"view" if view else "plain"}{i}'
            rate, cpu = one(out, args.steps, args.seed, view)
            (viewed if view else plain).append(rate)
            if view:
                cpus.append(cpu)
                sizes.append((out / 'run.rrd').stat().st_size / args.steps)
        print(f'  pair {i + 1}: without the viewer {plain[-1]:.0f} steps/s, with '
              f'{viewed[-1]:.0f} steps/s, viewer CPU {cpus[-1]:.3f} ms/step', flush=True)
    p, v = statistics.median(plain), statistics.median(viewed)
    print(f'bench_view: robot a, {args.steps} lockstep steps, {args.pairs} pairs of runs')
    print(f'  median throughput: without the viewer {p:.0f} steps/s, with --view-rrd '
          f'{v:.0f} steps/s -> {100 * v / p:.1f} % kept (target >= 85 %)')
    print(f'  viewer CPU per step (median): {statistics.median(cpus):.3f} ms; recording '
          f'{statistics.median(sizes):.0f} bytes/step')


if __name__ == '__main__':
    main()
