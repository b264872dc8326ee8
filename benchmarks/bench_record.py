"""Cost of recording: lockstep graph throughput with and without ``--bag``, bag bytes per step.

Runs ``btac graph`` ``--pairs`` times without and with the recorder, the order swapped
every other pair (plain, bag, bag, plain, ...: both see the same machine load and the same
drift), and prints the median steps/s of each (the learner's steps per second between its
first and last step), their ratio, and the bag's size per step. Target: recording costs
at most 10 % of the throughput. ``--memory``: the recorder's peak memory (its own
``ru_maxrss``, logged at close) on a 1000-step and a 20000-step run, and their ratio
(target: at most 1.2).

    .venv/bin/python benchmarks/bench_record.py --steps 3000 --pairs 8
    .venv/bin/python benchmarks/bench_record.py --memory
"""
import argparse
import json
import os
import pathlib
import re
import statistics
import sys
import tempfile

from btac_ros.control.bag import mcap_bytes
from btac_ros.cli import graph


def cpu_ms(out, steps, info):
    """Return CPU ms per step of (learner, simulator, recorder or None) in run ``out``."""
    learner = info['cpu_stepping_s'] / max(info['steps'] - 1, 1) * 1e3
    text = (out / 'simulator.log').read_text()
    found = re.search(r'CPU over (\d+) steps after the first: ([\d.]+) s', text) or \
        re.search(r'stepped (\d+) commands; CPU from the first to the last: ([\d.]+) s', text)
    sim = float(found.group(2)) / max(int(found.group(1)), 1) * 1e3 if found else None
    rec = None
    if (out / 'recorder.log').exists():
        found = re.search(r'CPU ([\d.]+) s since start-up', (out / 'recorder.log').read_text())
        rec = float(found.group(1)) / steps * 1e3 if found else None
    return learner, sim, rec


def one(out, steps, seed, bag):
    code, _ = graph.run_graph(graph.GraphRun('a', steps, seed, out, progress=False, bag=bag))
    if code != 0:
        raise SystemExit(f'learner exited with {code}; see {out / "learner.log"}')
    info = json.loads((out / 'summary.json').read_text())
    return info, cpu_ms(out, steps, info)


def memory(root, seed):
    """Print the recorder's peak memory (MB) on a 1000-step and a 20000-step run."""
    peaks = {}
    for steps in (1000, 20000):
        out = root / f'memory{steps}'
        info, _ = one(out, steps, seed, True)
        found = re.search(r'(\d+) messages .* peak memory ([\d.]+) MB',
                          (out / 'recorder.log').read_text())
        peaks[steps] = float(found.group(2))
        print(f'{steps} steps: {found.group(1)} messages, {mcap_bytes(out / "bag")} bytes, '
              f'recorder peak memory {peaks[steps]:.1f} MB', flush=True)
    print(f'peak memory 20000 / 1000 steps: {peaks[20000] / peaks[1000]:.2f} (target <= 1.2)')
    return 0


def fmt(x):
    return 'n/a' if x is None else f'{x:.3f}'


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--steps', type=int, default=3000)
    parser.add_argument('--pairs', type=int, default=8)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--memory', action='store_true',
                        help="the recorder's peak memory on 1000 and 20000 steps instead")
    args = parser.parse_args(argv)
    root = pathlib.Path(tempfile.mkdtemp(prefix='bench_record_'))
    if args.memory:
        return memory(root, args.seed)
    load_before = os.getloadavg()
    plain, recorded, sizes, cpu_plain, cpu_bag = [], [], [], [], []
    for i in range(args.pairs):
        for bag in (False, True) if i % 2 == 0 else (True, False):
            info, cpu = one(root / f'{"bag" if bag else "plain"}{i}', args.steps, args.seed,
                            bag)
            (recorded if bag else plain).append(info['steps_per_s'])
            (cpu_bag if bag else cpu_plain).append(cpu)
        sizes.append(mcap_bytes(root / f'bag{i}' / 'bag') / info['steps'])
        print(f'  pair {i + 1}: without bag {plain[-1]:.0f} steps/s, with bag '
              f'{recorded[-1]:.0f} steps/s, bag {sizes[-1]:.0f} bytes/step', flush=True)
    p, r = statistics.median(plain), statistics.median(recorded)
    print(f'bench_record: robot a, {args.steps} lockstep steps, {args.pairs} pairs of runs')
    print(f'  median throughput: without bag {p:.0f} steps/s, with bag {r:.0f} steps/s '
          f'-> recording costs {100 * (1 - r / p):.1f} % (target <= 10 %)')
    print('  per-pair cost: ' + ', '.join(f'{100 * (1 - b / a):.1f} %'
                                           for a, b in zip(plain, recorded)))
    print(f'  bag size: {statistics.median(sizes):.0f} bytes/step (MCAP, uncompressed; '
          '7 topics: about 6 messages per step)')

    def med(rows, k):
        values = [r[k] for r in rows if r[k] is not None]
        return statistics.median(values) if values else None
    print(f'  CPU per step (median): learner {fmt(med(cpu_plain, 0))} -> {fmt(med(cpu_bag, 0))} '
          f'ms, simulator {fmt(med(cpu_plain, 1))} -> {fmt(med(cpu_bag, 1))} ms (without -> '
          f'with bag), recorder {fmt(med(cpu_bag, 2))} ms (its whole run, start-up excluded)')
    print(f'  load average before/after (1 min): {load_before[0]:.2f} / '
          f'{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores')
    print(f'  run folders: {root}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
