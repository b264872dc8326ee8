"""``btac puddle``: the paper's puddle-world experiment (sec. 4, Figs. 7, 8, 10, 11, 12).

Runs every (algorithm, number of actions m, run) on the numba kernels of
``btac_ros.puddle`` and writes, in ``--out``:

* ``curves.csv``: ``algorithm,actions,trial,mean_cost,se_cost,runs`` (cost = sum
  of -reward over an episode; mean and standard error over the runs);
* ``optimum.csv``: ``actions,optimal_cost``, the DP floor (``btac_ros.puddle.dp``);
* ``<algorithm>.png``: cost vs trial, log y, a line per m, the floor dashed;
* ``summary.txt``: the summary table printed on stdout.

The same ``--seed`` gives byte-identical CSV files for any ``--jobs``.
"""
import argparse
import csv
import math
import os
from pathlib import Path
import sys
import time

import numpy as np
from tqdm import tqdm

from btac_ros.cli.args import add_no_plot, comma_list, fail, nonnegative_int, positive_int
from btac_ros.cli.puddle_figures import plot_curves
from btac_ros.puddle import ALGORITHMS
from btac_ros.puddle.dp import DEFAULT_GRID, MIN_GRID, optimal_costs
from btac_ros.puddle.sweep import learning_curves, run_sweep

WINDOWS = ((1, 10), (41, 50), (191, 200))
"""Trial windows (1-based, inclusive) of the summary table."""


def action_counts(text):
    """Parse a comma list of distinct integers m >= 2 (argparse ``type=``); return it sorted."""
    try:
        actions = [int(t) for t in text.split(',')]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f'must be a comma list of integers >= 2, got {text!r}') from None
    if any(m < 2 for m in actions) or len(set(actions)) != len(actions):
        raise argparse.ArgumentTypeError(
            f'must be a comma list of distinct integers >= 2, got {text!r}')
    return sorted(actions)


def dp_grid(text):
    """Parse the DP grid size, an integer >= MIN_GRID (argparse ``type=``)."""
    value = positive_int(text)
    if value < MIN_GRID:
        raise argparse.ArgumentTypeError(f'must be >= {MIN_GRID}, got {value}')
    return value


def add_arguments(parser):
    parser.add_argument('--algorithms', type=comma_list(ALGORITHMS), default=ALGORITHMS,
                        help=f'comma list of {",".join(ALGORITHMS)} (default: all)')
    parser.add_argument('--actions', type=action_counts, default=[4, 8, 16, 32, 64],
                        help='comma list of numbers of actions m >= 2 (default: 4,8,16,32,64)')
    parser.add_argument('--runs', type=positive_int, default=100,
                        help='runs per curve (default: 100)')
    parser.add_argument('--trials', type=positive_int, default=200,
                        help='trials (episodes) per run (default: 200)')
    parser.add_argument('--seed', type=nonnegative_int, default=0,
                        help='master seed (default: 0)')
    parser.add_argument('--jobs', type=positive_int, default=os.cpu_count() or 1,
                        help='worker threads (default: number of CPUs); results do not '
                             'depend on it')
    parser.add_argument('--out', default='runs/puddle', help='output folder')
    parser.add_argument('--dp-grid', type=dp_grid, default=DEFAULT_GRID,
                        help='grid points per side for the optimal floor '
                             f'(default: {DEFAULT_GRID})')
    add_no_plot(parser, 'the PNG figures')


def write_curves(path, algorithms, actions, result):
    """Write curves.csv (fixed float format, so the same costs give the same bytes)."""
    with open(path, 'w', newline='') as f:
        writer = csv.writer(f, lineterminator='\n')
        writer.writerow(('algorithm', 'actions', 'trial', 'mean_cost', 'se_cost', 'runs'))
        for a in algorithms:
            for m in actions:
                costs = result.costs[(a, m)]
                mean, se = learning_curves(costs)
                for t in range(costs.shape[1]):
                    writer.writerow((a, m, t + 1, f'{mean[t]:.6f}', f'{se[t]:.6f}',
                                     costs.shape[0]))


def write_optimum(path, actions, optimum):
    """Write optimum.csv: ``actions,optimal_cost`` per m."""
    with open(path, 'w', newline='') as f:
        writer = csv.writer(f, lineterminator='\n')
        writer.writerow(('actions', 'optimal_cost'))
        for m in actions:
            writer.writerow((m, f'{optimum[m]:.6f}'))


def summary_table(algorithms, actions, result, optimum, n_trials):
    """Return the summary lines: window means per (algorithm, m) and the m ratio."""
    windows = [(lo, min(hi, n_trials)) for lo, hi in WINDOWS if lo <= n_trials]
    head = f'{"algorithm":<12} {"m":>5}' + ''.join(
        f' {f"trials {lo}-{hi}":>15}' for lo, hi in windows) + \
        f' {f"all 1-{n_trials}":>12} {"optimum":>8}'
    lines = [head, '-' * len(head)]
    for a in algorithms:
        for m in actions:
            mean = result.costs[(a, m)].mean(axis=0)
            cells = ''.join(f' {mean[lo - 1:hi].mean():15.1f}' for lo, hi in windows)
            lines.append(f'{a:<12} {m:>5}{cells} {mean.mean():12.1f} {optimum[m]:8.2f}')
    if len(actions) > 1:
        lo_m, hi_m = (4, 64) if 4 in actions and 64 in actions else (actions[0], actions[-1])
        lines.append('')
        lines.append(f'ratio of mean cost over trials 1-{n_trials}, m={hi_m} / m={lo_m}:')
        for a in algorithms:
            ratio = result.costs[(a, hi_m)].mean() / result.costs[(a, lo_m)].mean()
            lines.append(f'  {a:<12} {ratio:6.2f}')
        if hi_m != actions[-1] or lo_m != actions[0]:
            lines.append(f'ratio m={actions[-1]} / m={actions[0]}:')
            for a in algorithms:
                ratio = result.costs[(a, actions[-1])].mean() / \
                    result.costs[(a, actions[0])].mean()
                lines.append(f'  {a:<12} {ratio:6.2f}')
    return lines


def run(args):
    algorithms, actions = args.algorithms, args.actions
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return fail('puddle', f'cannot create --out {str(out)!r}: {exc.strerror}')
    total = len(algorithms) * len(actions) * args.runs
    start = time.perf_counter()
    with tqdm(total=total, unit='run', file=sys.stderr, desc='btac puddle',
              mininterval=0.5) as bar:
        result = run_sweep(algorithms, actions, args.runs, args.trials, args.seed,
                           jobs=args.jobs, progress=bar.update)
    wall = time.perf_counter() - start
    optimum = optimal_costs(actions, n=args.dp_grid)
    write_curves(out / 'curves.csv', algorithms, actions, result)
    write_optimum(out / 'optimum.csv', actions, optimum)
    if not args.no_plot:
        trials = np.arange(1, args.trials + 1)
        for a in algorithms:
            curves = {m: (trials, learning_curves(result.costs[(a, m)])[0]) for m in actions}
            plot_curves(out / f'{a}.png', a, curves, optimum, args.runs)
    lines = summary_table(algorithms, actions, result, optimum, args.trials)
    steps = result.total_steps
    lines.append('')
    lines.append(f'{steps} environment steps in {wall:.1f} s wall '
                 f'({steps / max(wall, 1e-9) / 1e6:.2f} M steps/s, {args.jobs} jobs)')
    text = '\n'.join(lines)
    print(text)
    (out / 'summary.txt').write_text(text + '\n')
    if not all(math.isfinite(v) for v in optimum.values()):
        return fail('puddle', 'the optimal floor is not finite')
    return 0
