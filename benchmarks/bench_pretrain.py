"""Pretraining on randomized robots, measured on held-out variants (docs/pretraining.md).

For each robot: ``btac pretrain --robot R`` (the defaults), then
``btac robot --robots R --variant-seed 1000 --checkpoint DIR/checkpoint.npz`` (20 held-out
variants 1000-1019, 'pretrained' against 'scratch', paired by seed). Prints the pretraining's
wall time, the comparison of each robot, and draws the mean curves of both arms, one panel per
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

from btac_ros.cli.robot_cli import CM_PER_PULSE, NODE_ARMS, plot  # noqa: E402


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


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--robots', default='a,b,c')
    parser.add_argument('--runs', default='20')
    parser.add_argument('--out', default='runs/bench_pretrain')
    parser.add_argument('--figure', default=str(ROOT / 'docs' / 'figures' / 'pretraining.png'))
    args = parser.parse_args()
    robots = args.robots.split(',')
    out = pathlib.Path(args.out)
    data = {}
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
