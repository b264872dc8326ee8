"""``btac puddle``: the paper's puddle-world experiment (sec. 4, Figs. 7, 8, 10, 11, 12).

Runs every (algorithm, number of actions m, run) on the numba kernels of
``btac_ros.core.fast`` and writes, in ``--out``:

* ``curves.csv``: ``algorithm,actions,trial,mean_cost,se_cost,runs`` (cost = sum
  of -reward over an episode; mean and standard error over the runs);
* ``optimum.csv``: ``actions,optimal_cost``, the DP floor (``btac_ros.core.puddle_dp``);
* ``<algorithm>.png``: cost vs trial, log y, a line per m, the floor dashed;
* ``summary.txt``: the summary table printed on stdout.

The same ``--seed`` gives byte-identical CSV files for any ``--jobs``.
"""
import math
import os
from pathlib import Path
import sys
import time

import numpy as np

WINDOWS = ((1, 10), (41, 50), (191, 200))
"""Trial windows (1-based, inclusive) of the summary table."""


def add_arguments(parser):
    from btac_ros.core.fast.sweep import ALGORITHMS
    parser.add_argument('--algorithms', default=','.join(ALGORITHMS),
                        help=f'comma-separated subset of {",".join(ALGORITHMS)} (default: all)')
    parser.add_argument('--actions', default='4,8,16,32,64',
                        help='comma-separated numbers of actions m >= 2 (default: 4,8,16,32,64)')
    parser.add_argument('--runs', type=int, default=100, help='runs per curve (default: 100)')
    parser.add_argument('--trials', type=int, default=200,
                        help='trials (episodes) per run (default: 200)')
    parser.add_argument('--seed', type=int, default=0, help='master seed (default: 0)')
    parser.add_argument('--jobs', type=int, default=os.cpu_count() or 1,
                        help='worker threads (default: number of CPUs); results do not '
                             'depend on it')
    parser.add_argument('--out', default='runs/puddle', help='output folder')
    parser.add_argument('--dp-grid', type=int, default=201,
                        help='grid points per side for the optimal floor (default: 201)')
    parser.add_argument('--no-plots', action='store_true', help='skip the PNG figures')


def _error(message):
    sys.stderr.write(f'btac puddle: error: {message}\n')
    return 2


def _parse_list(text, name):
    items = [t.strip() for t in str(text).split(',')]
    if not items or any(not t for t in items):
        raise ValueError(f'--{name} must be a comma-separated list, got {text!r}')
    return items


def _check(args):
    """Return (algorithms, actions) or raise ValueError naming the bad option."""
    from btac_ros.core.fast.sweep import ALGORITHMS
    algorithms = _parse_list(args.algorithms, 'algorithms')
    for a in algorithms:
        if a not in ALGORITHMS:
            raise ValueError(f'unknown algorithm {a!r} in --algorithms '
                             f'(choose from {",".join(ALGORITHMS)})')
    if len(set(algorithms)) != len(algorithms):
        raise ValueError('--algorithms lists an algorithm twice')
    actions = []
    for t in _parse_list(args.actions, 'actions'):
        try:
            m = int(t)
        except ValueError:
            raise ValueError(f'--actions entries must be integers, got {t!r}') from None
        if m < 2:
            raise ValueError(f'--actions entries must be >= 2, got {m}')
        actions.append(m)
    if len(set(actions)) != len(actions):
        raise ValueError('--actions lists a number twice')
    for name in ('runs', 'trials', 'jobs'):
        if getattr(args, name) < 1:
            raise ValueError(f'--{name} must be >= 1, got {getattr(args, name)}')
    if args.seed < 0:
        raise ValueError(f'--seed must be >= 0, got {args.seed}')
    if args.dp_grid < 11:
        raise ValueError(f'--dp-grid must be >= 11, got {args.dp_grid}')
    return algorithms, sorted(actions)


def write_curves(path, algorithms, actions, result):
    """Write curves.csv (fixed float format, so the same costs give the same bytes)."""
    from btac_ros.core.fast.sweep import learning_curves
    with open(path, 'w', newline='') as f:
        f.write('algorithm,actions,trial,mean_cost,se_cost,runs\n')
        for a in algorithms:
            for m in actions:
                costs = result.costs[(a, m)]
                mean, se = learning_curves(costs)
                for t in range(costs.shape[1]):
                    f.write(f'{a},{m},{t + 1},{mean[t]:.6f},{se[t]:.6f},{costs.shape[0]}\n')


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
    try:
        algorithms, actions = _check(args)
    except ValueError as exc:
        return _error(str(exc))
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return _error(f'cannot create --out {str(out)!r}: {exc.strerror}')
    from tqdm import tqdm

    from btac_ros.core.fast.sweep import learning_curves, run_sweep
    from btac_ros.core.puddle_dp import optimal_costs
    from btac_ros.experiments.plots import plot_curves

    total = len(algorithms) * len(actions) * args.runs
    start = time.perf_counter()
    with tqdm(total=total, unit='run', file=sys.stderr, desc='btac puddle',
              mininterval=0.5) as bar:
        result = run_sweep(algorithms, actions, args.runs, args.trials, args.seed,
                           jobs=args.jobs, progress=bar.update)
    wall = time.perf_counter() - start
    optimum = optimal_costs(actions, n=args.dp_grid)
    write_curves(out / 'curves.csv', algorithms, actions, result)
    with open(out / 'optimum.csv', 'w', newline='') as f:
        f.write('actions,optimal_cost\n')
        for m in actions:
            f.write(f'{m},{optimum[m]:.6f}\n')
    if not args.no_plots:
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
        return _error('the optimal floor is not finite')
    return 0
