"""``btac sweep``: how sensitive BTAC and flat AC are to their rates on the simulated robots.

A sweep changes the learner rates of a base settings profile (``--settings``, default the
paper's sec. 5 values) and runs, for every changed setting (a *cell*), what ``btac robot``
runs: every algorithm on every robot for ``--runs`` paired seeds of 3000 steps (5000 on
Robot C). Rates (``--param name=v1,v2,...``, repeatable):

* one at a time (the default): each listed value of each parameter, the others at the base;
* ``--grid``: every combination of the listed values (keep it small).

``lambda`` sets lambda_v = lambda_pi together. Runs are seeded by their seed alone, as in
``btac robot`` (the same start pose and random numbers for every setting and algorithm:
paired comparisons), so a row depends only on (robot, algorithm, param, value, seed): the
CSV is byte-identical whichever executor (``--executor local|ray``) and however many workers
ran it.

Outputs in ``--out``:

* ``sweep.csv``: robot,algorithm,param,value,seed,last1000_cm,steps_to_half_gait (a grid
  cell's param is ``alpha_pi;gamma`` and its value ``0.3;0.9``; an empty steps_to_half_gait
  means the run never reached half the gait's speed);
* ``sweep_<robot>.png``: last-1000-step distance against each parameter, mean and standard
  error over the seeds, one line per algorithm, the hand-written gait dashed;
* ``runs/``: one file per finished run (the accumulated pulses per step), written atomically.
  A sweep killed and started again with the same ``--out`` runs only the missing ones.
* the table (also printed): per cell, the mean last-1000 distance +- standard error, the
  fraction of the gait's, and the step at which the mean curve first reaches half the gait's
  speed; then the best setting per robot and for all robots (:func:`choose`).

Choosing settings without fooling ourselves: :func:`choose` reads only rows of the selection
seeds 0-19 (:data:`SELECTION_SEEDS`); the tuned settings are then reported on the held-out
seeds 1000-1019 (:data:`HELD_OUT_SEEDS`, ``--seed 1000``), which it never reads.
"""
import argparse
import csv
import dataclasses
import itertools
import math
import os
import pathlib
import sys
import tempfile
import time

import numpy as np

from btac_ros.core.settings import ROBOT_PROFILES
from btac_ros.cli import executors, robot_cli
from btac_ros.cli.args import add_no_plot, comma_list, fail, nonnegative_int, positive_int
from btac_ros.robots.models import ROBOTS

# name: (fields it sets, lowest, highest, lowest allowed, highest allowed).
PARAMS = {
    'alpha_pi': (('alpha_pi',), 0.0, 10.0, False, True),
    'alpha_v': (('alpha_v',), 0.0, 10.0, False, True),
    'gamma': (('gamma',), 0.0, 1.0, True, False),
    'lambda': (('lambda_v', 'lambda_pi'), 0.0, 1.0, True, True),
    'lambda_v': (('lambda_v',), 0.0, 1.0, True, True),
    'lambda_pi': (('lambda_pi',), 0.0, 1.0, True, True),
}
SWEEP_ALGORITHMS = robot_cli.LEARNERS
SELECTION_SEEDS = tuple(range(20))
HELD_OUT_SEEDS = tuple(range(1000, 1020))
COLUMNS = ('robot', 'algorithm', 'param', 'value', 'seed', 'last1000_cm', 'steps_to_half_gait')
GRID_SEP = ';'


def _range_text(name):
    _, low, high, low_in, high_in = PARAMS[name]
    return f'{"[" if low_in else "("}{low:g}, {high:g}{"]" if high_in else ")"}'


def param_values(text):
    """Parse ``name=v1,v2,...`` (argparse type): (name, (floats,)), each checked."""
    name, sep, values = text.partition('=')
    name = name.strip()
    if name not in PARAMS:
        raise argparse.ArgumentTypeError(f'unknown parameter {name!r} (one of '
                                         f'{", ".join(PARAMS)})')
    items = [v.strip() for v in values.split(',') if v.strip()] if sep else []
    if not items:
        raise argparse.ArgumentTypeError(f'{name}: empty list of values (use {name}=v1,v2,...)')
    _, low, high, low_in, high_in = PARAMS[name]
    parsed = []
    for item in items:
        try:
            v = float(item)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{name}: {item!r} is not a number') from None
        inside = math.isfinite(v) and (low <= v if low_in else low < v) and \
            (v <= high if high_in else v < high)
        if not inside:
            raise argparse.ArgumentTypeError(f'{name}={item} is outside its valid range '
                                             f'{_range_text(name)}')
        if v in parsed:
            raise argparse.ArgumentTypeError(f'{name}: value {item} listed twice')
        parsed.append(v)
    return name, tuple(parsed)


def add_arguments(parser):
    parser.add_argument('--param', type=param_values, action='append', default=[],
                        metavar='NAME=V1,V2,...',
                        help=f'a rate and its values (repeatable); names: {", ".join(PARAMS)} '
                             f'(lambda = lambda_v and lambda_pi together); none: the base '
                             f'settings alone (one cell, param "base")')
    parser.add_argument('--grid', action='store_true',
                        help='every combination of the values (default: one at a time)')
    parser.add_argument('--settings', choices=tuple(ROBOT_PROFILES), default='paper',
                        help='base settings profile the parameters are changed from (paper)')
    parser.add_argument('--robots', type=comma_list(ROBOTS), default=('a', 'b'),
                        help=f'comma list of {", ".join(ROBOTS)} (a,b)')
    parser.add_argument('--algorithms', type=comma_list(SWEEP_ALGORITHMS),
                        default=('btac', 'flat'),
                        help=f'comma list of {", ".join(SWEEP_ALGORITHMS)} (btac,flat)')
    parser.add_argument('--runs', type=positive_int, default=20, help='seeds per cell (20)')
    parser.add_argument('--seed', type=nonnegative_int, default=0,
                        help='base seed; run k uses seed + k (0 = the selection seeds; '
                             '1000 = the held-out seeds)')
    parser.add_argument('--steps', type=positive_int, default=None,
                        help='control steps per run (3000 on Robots A and B, 5000 on C)')
    parser.add_argument('--out', default='runs/sweep', help='output folder (runs/sweep)')
    robot_cli.add_executor_arguments(parser)
    add_no_plot(parser, 'the sweep_<robot>.png figures')


def cells(params, grid=False):
    """Return the cells [(param, value, {name: float})] of ``params`` [(name, values)].

    One at a time: one cell per value of each parameter. Grid: one per combination, param
    and value joined with ';'. A parameter listed twice keeps its last values. No parameter:
    the base settings alone, param 'base' (the value column then names the profile).
    """
    params = dict(params)
    if not params:
        return [('base', '', {})]
    if not grid:
        return [(name, repr(v), {name: v}) for name, values in params.items() for v in values]
    names = list(params)
    return [(GRID_SEP.join(names), GRID_SEP.join(map(repr, combo)), dict(zip(names, combo)))
            for combo in itertools.product(*params.values())]


def cell_settings(base, changes):
    """Return ``base`` (a RobotSettings) with the rates ``changes`` {param: value} set."""
    values = {}
    for name, v in changes.items():
        for field in PARAMS[name][0]:
            values[field] = float(v)
    return dataclasses.replace(base, **values)


def run_name(task):
    """Return the file name of one run's result: it names everything the run depends on."""
    if task.algorithm == 'gait':
        return f'{task.robot}_gait_T{task.steps}.npy'
    s = task.settings
    return (f'{task.robot}_{task.algorithm}_api{s.alpha_pi!r}_av{s.alpha_v!r}_g{s.gamma!r}'
            f'_lv{s.lambda_v!r}_lpi{s.lambda_pi!r}_T{task.steps}_s{task.seed}.npy')


def save_atomic(path, curve):
    """Write ``curve`` to ``path`` (.npy) atomically: a temporary file, then a rename."""
    path = pathlib.Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix='.' + path.name, suffix='.tmp')
    try:
        with os.fdopen(fd, 'wb') as f:
            np.save(f, np.asarray(curve, dtype=np.int64))
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def run_all(tasks, folder, executor='local', jobs=1, address=None, progress=True,
            cell_of=None):
    """Run the tasks whose result file is missing in ``folder``; return {task: curve}.

    Each result is saved (atomically) as soon as its run finishes. ``cell_of(task)`` names
    a task's cell, for the progress bar (runs and cells done, ETA).
    """
    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for stale in folder.glob('.*.tmp'):  # left by a sweep killed while writing
        stale.unlink()
    results, todo = {}, []
    for task in dict.fromkeys(tasks):
        path = folder / run_name(task)
        if path.exists():
            results[task] = np.load(path)
        else:
            todo.append(task)
    cell_of = cell_of or (lambda task: task)
    left = {}
    for task in todo:
        left[cell_of(task)] = left.get(cell_of(task), 0) + 1
    all_cells = {cell_of(task) for task in results} | set(left)
    bar = None
    if progress and todo:
        from tqdm import tqdm
        bar = tqdm(total=len(todo), unit='run', desc='btac sweep', mininterval=2.0,
                   file=sys.stderr, dynamic_ncols=True)
        bar.set_postfix_str(f'cells {len(all_cells) - len(left)}/{len(all_cells)}')
    try:
        for task, curve in executors.run(robot_cli.run_task, todo, executor, jobs, address):
            save_atomic(folder / run_name(task), curve)
            results[task] = np.asarray(curve, dtype=np.int64)
            cell = cell_of(task)
            left[cell] -= 1
            if not left[cell]:
                del left[cell]
            if bar is not None:
                bar.update()
                bar.set_postfix_str(f'cells {len(all_cells) - len(left)}/{len(all_cells)}',
                                    refresh=False)
    finally:
        if bar is not None:
            bar.close()
    return results


def sweep_rows(results, robots, algorithms, cell_list, seeds, steps, base):
    """Return the sweep.csv rows (lists of str), in a fixed order, from the run results."""
    rows = []
    for r in robots:
        gait = results[robot_cli.Task(r, 'gait', 0, steps[r])] * robot_cli.CM_PER_PULSE
        half = gait[-1] / steps[r] / 2
        for a in algorithms:
            for param, value, changes in cell_list:
                settings = cell_settings(base, changes)
                for s in seeds:
                    cm = results[robot_cli.Task(r, a, s, steps[r], settings)] * \
                        robot_cli.CM_PER_PULSE
                    hit = robot_cli.first_step_above(cm, half)
                    rows.append([r, a, param, value, str(s),
                                 f'{robot_cli.last_distance(cm):.4f}',
                                 '' if hit is None else str(hit)])
    return rows


def write_rows(path, rows):
    """Write sweep.csv (header :data:`COLUMNS`) atomically."""
    path = pathlib.Path(path)
    tmp = path.with_name('.' + path.name + '.tmp')
    with open(tmp, 'w', newline='') as f:
        w = csv.writer(f, lineterminator='\n')
        w.writerow(COLUMNS)
        w.writerows(rows)
    os.replace(tmp, path)


def read_rows(path):
    """Return the rows of a sweep.csv as dicts."""
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def cell_means(rows, seeds):
    """Return {(robot, algorithm, param, value): (mean, standard error, n)} over ``seeds``.

    Only rows whose seed is in ``seeds`` are read.
    """
    seeds = {int(s) for s in seeds}
    values = {}
    for row in rows:
        if int(row['seed']) not in seeds:
            continue
        key = (row['robot'], row['algorithm'], row['param'], row['value'])
        values.setdefault(key, []).append(float(row['last1000_cm']))
    out = {}
    for key, v in values.items():
        v = np.array(v)
        se = v.std(ddof=1) / math.sqrt(v.size) if v.size > 1 else float('nan')
        out[key] = (float(v.mean()), float(se), int(v.size))
    return out


def choose(rows, gait_last, seeds=SELECTION_SEEDS):
    """Choose the best cell per robot and one for all robots, reading only rows of ``seeds``.

    ``gait_last``: {robot: the gait's last-1000-step distance (cm)}. Per (robot, algorithm):
    the cell with the highest mean last-1000 distance. For all robots (per algorithm): the
    cell whose worst robot does best, as a fraction of that robot's gait (max-min), among the
    cells run on every robot. Returns ({(robot, algorithm): (param, value)},
    {algorithm: (param, value)}); empty when no row has a selection seed. Ties go to the
    cell listed first.
    """
    means = cell_means(rows, seeds)
    best, order = {}, {}
    for i, key in enumerate(means):
        order.setdefault(key[2:], i)
    for (r, a, param, value), (mean, _, _) in means.items():
        if (r, a) not in best or mean > means[(r, a) + best[(r, a)]][0]:
            best[(r, a)] = (param, value)
    robots = sorted({k[0] for k in means})
    algorithms = sorted({k[1] for k in means})
    for_all = {}
    for a in algorithms:
        scores = []
        for cell in sorted({k[2:] for k in means if k[1] == a}, key=order.get):
            fractions = [means[(r, a) + cell][0] / gait_last[r] for r in robots
                         if (r, a) + cell in means]
            if len(fractions) == len(robots):
                scores.append((min(fractions), cell))
        if scores:
            for_all[a] = max(scores, key=lambda sc: sc[0])[1]
    return best, for_all


def curve_hits(results, robots, algorithms, cell_list, seeds, steps, base):
    """Return {(robot, algorithm, param, value): step the mean curve first reaches half gait}."""
    out = {}
    for r in robots:
        gait = results[robot_cli.Task(r, 'gait', 0, steps[r])]
        half = gait[-1] / steps[r] / 2
        for a in algorithms:
            for param, value, changes in cell_list:
                settings = cell_settings(base, changes)
                mean = np.mean([results[robot_cli.Task(r, a, s, steps[r], settings)]
                                for s in seeds], axis=0)
                out[(r, a, param, value)] = robot_cli.first_step_above(mean, half)
    return out


def table(rows, gait_last, hits, seeds):
    """Return the printed table's lines (cells in the order of ``rows``)."""
    means = cell_means(rows, seeds)
    lines = [f'{"robot":5s} {"algorithm":15s} {"param":24s} {"value":18s} '
             f'{"last1000_cm":>16s} {"gait":>6s} {"half_gait_at":>12s}']
    for (r, a, param, value), (mean, se, n) in means.items():
        hit = hits.get((r, a, param, value))
        lines.append(f'{r:5s} {a:15s} {param:24s} {value:18s} {mean:8.1f} +- {se:5.1f} '
                     f'{mean / gait_last[r]:6.0%} {"never" if hit is None else hit:>12}')
    return lines


def plot(folder, rows, robots, algorithms, params, grid, gait_last, seeds):
    """Save sweep_<robot>.png: last-1000 distance against each parameter (mean +- SE)."""
    from btac_ros.cli.figures import pyplot
    plt = pyplot()
    means = cell_means(rows, seeds)
    panels = [GRID_SEP.join(name for name, _ in params) or 'base'] if grid or not params \
        else list(dict.fromkeys(name for name, _ in params))
    grid = grid or not params
    for r in robots:
        fig, axes = plt.subplots(1, len(panels), figsize=(4.5 * len(panels), 3.8),
                                 squeeze=False)
        for ax, panel in zip(axes[0], panels):
            for a in algorithms:
                keys = [k for k in means if k[:3] == (r, a, panel)]
                y = np.array([means[k][0] for k in keys])
                se = np.array([means[k][1] for k in keys])
                x = np.arange(len(keys)) if grid else np.array([float(k[3]) for k in keys])
                ax.errorbar(x, y, yerr=se, marker='o', capsize=3,
                            color=robot_cli.COLOURS[a], label=robot_cli.LABELS.get(a, a))
            ax.axhline(gait_last[r], color='k', ls='--', lw=1, label='hand-written gait')
            if grid:
                labels = [k[3] for k in means if k[:3] == (r, algorithms[0], panel)]
                ax.set_xticks(np.arange(len(labels)), labels, rotation=90, fontsize=6)
            elif panel.startswith('alpha'):
                ax.set_xscale('log')
            ax.set_xlabel(panel.replace(GRID_SEP, ', '))
            ax.set_ylabel(f'distance over the last {robot_cli.LAST} steps (cm)')
            ax.set_title(f'Robot {r.upper()}, mean +- SE of {len(seeds)} seeds', fontsize=9)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(folder / f'sweep_{r}.png', dpi=110)
        plt.close(fig)


def run(args):
    out = robot_cli.make_out(args.out, 'sweep')
    if out is None:
        return 2
    base = ROBOT_PROFILES[args.settings]
    robots, algorithms = args.robots, args.algorithms
    seeds = [args.seed + k for k in range(args.runs)]
    steps = {r: args.steps or robot_cli.default_steps(r) for r in robots}
    message = robot_cli.check_learners(robots, algorithms, steps)
    if message:
        return fail('sweep', message)
    cell_list = [(p, v or args.settings, c) for p, v, c in cells(args.param, args.grid)]
    tasks = [robot_cli.Task(r, 'gait', 0, steps[r]) for r in robots]
    owner = {}
    for r in robots:
        for a in algorithms:
            for param, value, changes in cell_list:
                settings = cell_settings(base, changes)
                for s in seeds:
                    task = robot_cli.Task(r, a, s, steps[r], settings)
                    tasks.append(task)
                    owner.setdefault(task, (r, a, param, value))
    tasks.sort(key=robot_cli.task_cost, reverse=True)
    start = time.perf_counter()
    try:
        results = run_all(tasks, out / 'runs', args.executor, args.jobs, args.address,
                          cell_of=lambda t: owner.get(t, t))
    except executors.ExecutorError as exc:
        return fail('sweep', exc)
    wall = time.perf_counter() - start
    rows = sweep_rows(results, robots, algorithms, cell_list, seeds, steps, base)
    write_rows(out / 'sweep.csv', rows)
    dict_rows = [dict(zip(COLUMNS, row)) for row in rows]
    gait_last = {r: float(robot_cli.last_distance(
        results[robot_cli.Task(r, 'gait', 0, steps[r])] * robot_cli.CM_PER_PULSE))
        for r in robots}
    hits = curve_hits(results, robots, algorithms, cell_list, seeds, steps, base)
    lines = [f'btac sweep: {len(cell_list)} cell(s) x {len(robots)} robot(s) x '
             f'{len(algorithms)} algorithm(s) x {len(seeds)} seed(s) around the '
             f'{args.settings} settings, {wall:.1f} s with {args.jobs} {args.executor} job(s)',
             'gait (last 1000 steps, cm): ' + ', '.join(f'{r} {gait_last[r]:.1f}'
                                                       for r in robots)]
    lines += table(dict_rows, gait_last, hits, seeds)
    best, for_all = choose(dict_rows, gait_last)
    if best:
        lines.append(f'best on the selection seeds {SELECTION_SEEDS[0]}-{SELECTION_SEEDS[-1]} '
                     f'(mean last-1000 distance):')
        lines += [f'  robot {r} {a}: {p}={v}' for (r, a), (p, v) in best.items()]
        lines += [f'  all robots {a} (best worst-robot fraction of the gait): {p}={v}'
                  for a, (p, v) in for_all.items()]
    else:
        lines.append('no selection seeds in this sweep: report only, nothing chosen')
    (out / 'table.txt').write_text('\n'.join(lines) + '\n')
    print('\n'.join(lines))
    if not args.no_plot:
        plot(out, dict_rows, robots, algorithms, args.param, args.grid, gait_last, seeds)
    print(f'wrote {out / "sweep.csv"}, {out / "table.txt"}' +
          ('' if args.no_plot else ' and ' + ', '.join(str(out / f'sweep_{r}.png')
                                                       for r in robots)))
    return 0
