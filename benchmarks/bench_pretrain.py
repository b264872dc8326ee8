"""Pretraining on randomized robots, measured on held-out variants (docs/pretraining.md).

For each robot: ``btac pretrain --robot R`` (the defaults), then
``btac robot --robots R --variant-seed 1000 --checkpoint DIR/checkpoint.npz`` (20 held-out
variants 1000-1019, 'pretrained' against 'scratch', paired by seed), and the same with
``--variant-scale 2`` (the out-of-distribution set: every range twice as wide). Prints the
pretraining's wall time, the comparison of each robot and set, the table of the targets
(docs/pretraining.md) and draws the mean curves of both arms on the held-out set, one panel per
robot, into ``--figure``.

    .venv/bin/python benchmarks/bench_pretrain.py [--robots a,b,c] [--out runs/bench_pretrain]
"""
import argparse
import pathlib
import subprocess
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from btac_ros.cli.robot_cli import CM_PER_PULSE, first_distance, half_speed_steps, \
    last_distance, LAST, NODE_ARMS, plot  # noqa: E402

SCALE = 2.0  # the out-of-distribution set: every range of the held-out variants x 2


def btac(*args):
    """Run ``btac ARGS``; return (stdout, wall s). A failure ends the benchmark."""
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, '-m', 'btac_ros.cli', *args], capture_output=True,
                         text=True)
    if out.returncode:
        sys.exit(f'btac {" ".join(args)} failed: {out.stderr.strip()}')
    return out.stdout, time.perf_counter() - t0


def curves(csv_path):
    """Return {algorithm: distance_cm [seeds, steps]} of a distance.csv."""
    rows = np.genfromtxt(csv_path, delimiter=',', names=True, dtype=None, encoding='ascii')
    out = {}
    for a in set(rows['algorithm']):
        sel = rows[rows['algorithm'] == a]
        seeds = sorted(set(sel['seed']))
        out[a] = np.array([sel[sel['seed'] == s]['distance_cm'] for s in seeds])
    return out


def targets(d, steps):
    """Return the table row of the issue's targets for one robot's {arm: cm [seeds, steps]}."""
    gait, pre, scr = d['gait'], d['pretrained'], d['scratch']
    hit = {a: np.array([h or steps for h in half_speed_steps(d[a], gait)], dtype=float)
           for a in NODE_ARMS}
    first = {a: first_distance(d[a]) for a in NODE_ARMS}
    last = {a: last_distance(d[a]) for a in NODE_ARMS}
    below = first['pretrained'] < last_distance(gait)  # ... its first 1000 below the gait
    keeps = last['pretrained'][below] >= 1.1 * first['pretrained'][below]
    ratio = first['pretrained'].mean() / first['scratch'].mean() \
        if first['scratch'].mean() > 0 else float('nan')
    return {'half': np.median(hit['pretrained']) / np.median(hit['scratch']),
            'first': (first['pretrained'].mean(), first['scratch'].mean(), ratio),
            'keeps': (int(keeps.sum()), int(below.sum()),
                      last['pretrained'][below].mean() / first['pretrained'][below].mean()
                      if below.any() else float('nan')),
            'last': (last['pretrained'].mean(), last['scratch'].mean(),
                     int(np.sum(last['pretrained'] >= last['scratch'])), len(pre)),
            'steps': steps, 'n': len(scr)}


def table(rows, ood):
    """Return the markdown table of the targets (docs/pretraining.md)."""
    lines = [f'| robot | steps to half the gait, pretrained / scratch (<= 0.33) | first {LAST} '
             f'steps, cm: pretrained, scratch, ratio (>= 3) | last {LAST} >= 1.1 x first '
             f'{LAST} (where first < gait): seeds, mean ratio | last {LAST} steps, cm: '
             'pretrained, scratch; pretrained >= scratch (>= 18/20) | K = 2: last '
             f'{LAST} steps, cm: pretrained, scratch; >= on seeds |',
             '|---|---|---|---|---|---|']
    for r, t in rows.items():
        f, k, la = t['first'], t['keeps'], t['last']
        o = ood[r]['last']
        ratio = 'scratch <= 0' if np.isnan(f[2]) else f'{f[2]:.1f}x'
        lines.append(f'| {r.upper()} ({t["steps"]} steps) | {t["half"]:.2f} | {f[0]:.1f}, '
                     f'{f[1]:.1f}, {ratio} | {k[0]}/{k[1]}, {k[2]:.2f}x | {la[0]:.1f}, '
                     f'{la[1]:.1f}; {la[2]}/{la[3]} | {o[0]:.1f}, {o[1]:.1f}; {o[2]}/{o[3]} |')
    return '\n'.join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--robots', default='a,b,c')
    parser.add_argument('--runs', default='20')
    parser.add_argument('--out', default='runs/bench_pretrain')
    parser.add_argument('--figure', default=str(ROOT / 'docs' / 'figures' / 'pretraining.png'))
    args = parser.parse_args()
    robots = args.robots.split(',')
    out = pathlib.Path(args.out)
    data, ood = {}, {}
    for r in robots:
        stdout, wall = btac('pretrain', '--robot', r, '--out', str(out / f'pretrain_{r}'),
                            '--no-progress')
        print(f'robot {r}: btac pretrain (defaults) in {wall:.0f} s wall')
        print('\n'.join('  ' + line for line in stdout.splitlines()[1:-1]))
        stdout, wall = btac('robot', '--robots', r, '--variant-seed', '1000', '--runs', args.runs,
                            '--checkpoint', str(out / f'pretrain_{r}' / 'checkpoint.npz'),
                            '--out', str(out / f'held_out_{r}'), '--no-plot')
        print(f'robot {r}: held-out variants 1000-{999 + int(args.runs)} in {wall:.0f} s wall')
        print('\n'.join('  ' + line for line in stdout.splitlines()
                        if 'pretrained' in line or 'scratch' in line or 'gait' in line))
        data[r] = curves(out / f'held_out_{r}' / 'distance.csv')
        stdout, wall = btac('robot', '--robots', r, '--variant-seed', '1000', '--runs', args.runs,
                            '--variant-scale', f'{SCALE:g}',
                            '--checkpoint', str(out / f'pretrain_{r}' / 'checkpoint.npz'),
                            '--out', str(out / f'ood_{r}'), '--no-plot')
        print(f'robot {r}: variants 1000-{999 + int(args.runs)} x {SCALE:g} ranges in {wall:.0f} '
              's wall')
        print('\n'.join('  ' + line for line in stdout.splitlines()
                        if 'pretrained' in line or 'scratch' in line or 'gait' in line))
        ood[r] = curves(out / f'ood_{r}' / 'distance.csv')
    print(table({r: targets(data[r], data[r]['scratch'].shape[1]) for r in robots},
                {r: targets(ood[r], ood[r]['scratch'].shape[1]) for r in robots}))
    # One panel per robot: both arms' mean curves (10-90 % bands) and the variants' gait.
    results, steps = {}, {}
    for r in robots:
        for a, d in data[r].items():
            steps[r] = d.shape[1]
            for s, curve in enumerate(d):
                results[(r, a, s, steps[r])] = curve / CM_PER_PULSE
    plot(args.figure, results, robots, NODE_ARMS, range(len(data[robots[0]]['scratch'])),
         steps)
    print(f'wrote {args.figure}')


if __name__ == '__main__':
    main()
