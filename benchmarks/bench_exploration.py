"""How a pretrained policy keeps learning: temperature schedules on validation variants.

The study behind the learner's ``pretrained_exploration`` and ``pretrained_exploration_steps``
defaults (docs/pretraining.md). For one robot and its ``btac pretrain`` checkpoint, each
schedule T0:N (T0 at load, back to 1 over N learning steps along a half cosine; N = 0: T0 for
good) runs on validation variants (seeds 500-999, never the held-out ones), paired by seed
with the same learner from scratch. ``T0:N:P`` also sets the actor's step size to
alpha_pi / T^P on the actor's theta / T (the learner uses P = 1: theta moves as at T = 1;
P = 2 is the exact gradient step of the tempered policy, P = 0 moves theta T times as far).
Prints one row per schedule: steps to half the gait
(median, / scratch), first and last 1000 steps, the seeds where the last 1000 beat scratch
and where they beat 1.1 x the arm's own first 1000 (of those whose first 1000 is below the
variant's gait).

    .venv/bin/python benchmarks/bench_exploration.py --robot a \
        --checkpoint runs/pre_a/checkpoint.npz --schedules 1:0,2:0,3:2000,3:2000:0,3:2000:2
"""
import argparse
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from btac_ros.cli import executors  # noqa: E402
from btac_ros.cli import robot_cli as rc  # noqa: E402
from btac_ros.cli.robot_life import live, make_controller  # noqa: E402
from btac_ros.robots.variants import validation_seed, VALIDATION  # noqa: E402


def schedule(text):
    """Return (T0, N, P) of 'T0:N[:P]'."""
    parts = text.split(':')
    if len(parts) not in (2, 3):
        raise argparse.ArgumentTypeError(f'a schedule is T0:N[:P], got {text!r}')
    return float(parts[0]), int(parts[1]), float(parts[2]) if len(parts) == 3 else 1.0


def run_arm(task):
    """Run one life: task = (robot, checkpoint or None, (T0, N, P), variant, seed, steps)."""
    robot, checkpoint, (t0, n, p), variant, seed, steps = task
    if checkpoint is None:
        return live(make_controller(robot, seed), robot, variant, seed, steps)
    ctl = make_controller(robot, seed, checkpoint=checkpoint, pretrained_exploration=t0,
                          pretrained_exploration_steps=n)
    if p != 1.0:
        base = ctl._set_temperature

        def set_temperature(temperature):
            base(temperature)
            ctl.agent.alpha_pi = ctl.cfg.alpha_pi / temperature ** p
        ctl._set_temperature = set_temperature
        set_temperature(ctl.temperature)
    return live(ctl, robot, variant, seed, steps)


def run_gait(task):
    robot, variant, steps = task
    return rc.run_reference_gait(rc._env(robot, variant), steps)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--robot', default='a')
    parser.add_argument('--checkpoint', required=True)
    parser.add_argument('--schedules', type=lambda t: [schedule(s) for s in t.split(',')],
                        default=[(1.0, 0, 1.0), (3.0, 2000, 1.0)])
    parser.add_argument('--first-variant', type=int, default=600,
                        help=f'first validation variant ({VALIDATION}..)')
    parser.add_argument('--runs', type=int, default=20)
    parser.add_argument('--steps', type=int, default=None)
    parser.add_argument('--jobs', type=int, default=2)
    args = parser.parse_args()
    robot, steps = args.robot, args.steps or rc.default_steps(args.robot)
    variants = [validation_seed(args.first_variant - VALIDATION + k) for k in range(args.runs)]
    start = time.perf_counter()
    gaits = list(executors.run(run_gait, [(robot, v, steps) for v in variants], 'local',
                               args.jobs))
    arms = [None] + args.schedules
    tasks = [(robot, None if arm is None else args.checkpoint, arm or (1.0, 0, 1.0), v, k,
              steps) for arm in arms for k, v in enumerate(variants)]
    curves = dict(executors.run(run_arm, tasks, 'local', args.jobs))
    gait = np.array([c for _, c in sorted(gaits, key=lambda tc: variants.index(tc[0][1]))])
    gait_cm = gait * rc.CM_PER_PULSE
    d = {arm: np.array([curves[t] for t in tasks if t[2] == (arm or (1.0, 0, 1.0))
                        and (t[1] is None) == (arm is None)]) * rc.CM_PER_PULSE
         for arm in arms}
    print(f'robot {robot}, validation variants {variants[0]}-{variants[-1]}, {steps} steps, '
          f'{time.perf_counter() - start:.0f} s; gait over the last {rc.LAST} steps '
          f'{rc.last_distance(gait_cm).mean():.1f} cm')
    scratch_hit = np.median([h or steps for h in rc.half_speed_steps(d[None], gait_cm)])
    scratch_last = rc.last_distance(d[None])
    print('| schedule T0:N:P | steps to half the gait (/ scratch) | first 1000, cm | '
          'last 1000, cm | last >= scratch | last >= 1.1 x first |')
    print('|---|---|---|---|---|---|')
    for arm in arms:
        first, last = rc.first_distance(d[arm]), rc.last_distance(d[arm])
        hit = np.median([h or steps for h in rc.half_speed_steps(d[arm], gait_cm)])
        below = first < rc.last_distance(gait_cm)
        name = 'scratch' if arm is None else f'{arm[0]:g}:{arm[1]}:{arm[2]:g}'
        print(f'| {name} | {hit:.0f} ({hit / scratch_hit:.2f}) | {first.mean():.1f} | '
              f'{last.mean():.1f} | {np.sum(last >= scratch_last)}/{len(variants)} | '
              f'{np.sum(last[below] >= 1.1 * first[below])}/{below.sum()} |')


if __name__ == '__main__':
    main()
