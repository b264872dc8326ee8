"""How a pretrained policy keeps learning: schedules and other mechanisms on validation variants.

The study behind the learner's ``pretrained_exploration`` and ``pretrained_exploration_steps``
defaults (docs/pretraining.md). For one robot and a ``btac pretrain`` checkpoint, each arm
runs on validation variants (seeds 500-999, never the held-out ones), paired by seed with the
same learner from scratch. An arm is a schedule ``T0:N[:P]`` (T0 at load, back to 1 over N
learning steps along a half cosine; N = 0: T0 for good; the actor's theta / T steps with
alpha_pi / T^P: the learner uses P = 1, theta moves as at T = 1; P = 2 is the exact gradient
step of the tempered policy, P = 0 moves theta T times as far), then any of these, joined by
``+`` (none of them is in the learner):

* ``soft=K``: theta / K for good at load (the loaded actor softened; the robot learns on it);
* ``clip=B``: every loaded theta weight bounded to [-B, B] (bounded preferences at load);
* ``critic=K``: the critic's weights times K at load (K > 1: an optimistic critic);
* ``reheat=T:M``: whenever the policy has stopped changing (the learner's policy watch:
  below 0.001 nats per 200 steps) with no schedule left, a new schedule T:M starts;
* ``fade=C0:C1:M``: the loaded theta's share falls from C0 to C1 over M steps along a half
  cosine, the robot's own learning kept (dense actors only);
* ``floor=F``: the schedule falls to F instead of 1 and stays there (the temperature never
  below F: an exploration floor on the robot);
* ``alpha=K``: the actor's step size alpha_pi times K from the load on;
* ``decay=K``: every actor weight times 1 - K after each step (preferences the robot's TD
  errors do not keep up fade towards the uniform policy).

``--reseed K`` gives every learner (scratch too) the learner seed of run k + K, the variants
and start poses kept: another draw of the same comparison.

Prints one row per arm: steps to half the gait (median, / scratch), first and last 1000
steps, the seeds where the last 1000 beat scratch and where they beat 1.1 x the arm's own
first 1000 (of those whose first 1000 is below the variant's gait); then, per arm, the
variants where it ends behind scratch.

    .venv/bin/python benchmarks/bench_exploration.py --robot a \
        --checkpoint runs/pre_a/checkpoint.npz --arms 1:0,3:2000,1:0+soft=2,3:2000+critic=1.5
"""
import argparse
import dataclasses
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from btac_ros.cli import executors  # noqa: E402
from btac_ros.cli import robot_cli as rc  # noqa: E402
from btac_ros.cli.robot_life import live, make_controller  # noqa: E402
from btac_ros.control import pretrained  # noqa: E402
from btac_ros.control.policy_watch import CHANGING  # noqa: E402
from btac_ros.robots.variants import validation_seed, VALIDATION  # noqa: E402

MECHANISMS = {'soft': 1, 'clip': 1, 'critic': 1, 'reheat': 2, 'fade': 3, 'floor': 1,
              'alpha': 1, 'decay': 1}


@dataclasses.dataclass(frozen=True)
class Floored(pretrained.Temperature):
    """A schedule that falls from T0 to ``floor`` (not 1) along the same half cosine."""

    floor: float = 1.0

    def at(self, t: int) -> float:
        """Return T(t) = F + (T0 - F) (1 + cos(pi t / N)) / 2 for t < N, F from N on."""
        if self.steps == 0:
            return float(self.start)
        return self.floor + (self.start - self.floor) * pretrained.half_cosine(t, self.steps)


def arm(text):
    """Return (text, (T0, N, P), {mechanism: values}) of 'T0:N[:P][+name=v[:v...]]...'."""
    head, *rest = text.split('+')
    parts = head.split(':')
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        sched = float(parts[0]), int(parts[1]), float(parts[2]) if len(parts) == 3 else 1.0
        extra = {}
        for item in rest:
            name, values = item.split('=')
            extra[name] = tuple(float(v) for v in values.split(':'))
            if len(extra[name]) != MECHANISMS[name]:
                raise ValueError
    except (ValueError, KeyError):
        raise argparse.ArgumentTypeError(
            f'an arm is T0:N[:P] then +soft=K, +clip=B, +critic=K, +reheat=T:M, '
            f'+fade=C0:C1:M, +floor=F, +alpha=K, +decay=K; got {text!r}') from None
    return text, sched, extra


def prepare(ctl, sched, extra):
    """Apply an arm's step-size power and mechanisms to a freshly loaded controller."""
    t0, n, p = sched
    if p != 1.0:
        base = ctl._set_temperature

        def set_temperature(temperature):
            base(temperature)
            ctl.agent.alpha_pi = ctl.cfg.alpha_pi / temperature ** p
        ctl._set_temperature = set_temperature
        set_temperature(ctl.temperature)
    if 'floor' in extra and ctl.schedule is not None:
        ctl.schedule = Floored(ctl.schedule.start, ctl.schedule.steps, extra['floor'][0])
    if 'alpha' in extra:
        ctl.cfg = dataclasses.replace(ctl.cfg, alpha_pi=ctl.cfg.alpha_pi * extra['alpha'][0])
        ctl.agent.alpha_pi = ctl.cfg.alpha_pi / ctl.temperature ** p
    theta = pretrained.actor_weights(ctl.agent)
    if 'soft' in extra:
        theta /= extra['soft'][0]
    if 'clip' in extra:
        bound = extra['clip'][0] / ctl.temperature
        np.clip(theta, -bound, bound, out=theta)
    if 'critic' in extra:
        ctl.agent.critic.w *= extra['critic'][0]
    hooks = []
    if 'fade' in extra:
        if getattr(ctl.agent.policy, 'store', None) is not None:
            raise SystemExit('fade: dense actors only')
        c0, c1, m = extra['fade']
        prior = theta.copy()  # the loaded actor (theta / T0)
        theta *= c0
        share = [c0]

        def fade():
            if ctl.actor_resets:  # the actor restarted from zero: no prior left
                return
            c = c1 + (c0 - c1) * pretrained.half_cosine(ctl.step_count, m)
            theta[...] += (c - share[0]) * prior
            share[0] = c
        hooks.append(fade)
    if 'reheat' in extra:
        t_r, m = extra['reheat']
        seen = [0]

        def reheat():
            windows = ctl.watch.windows
            if len(windows) > seen[0]:
                seen[0] = len(windows)
                change = windows[-1].change
                if ctl.schedule is None and change is not None and change < CHANGING:
                    ctl.schedule = pretrained.Temperature(t_r, int(m))
                    ctl._explore(0)
        hooks.append(reheat)
    if 'decay' in extra:
        keep = 1.0 - extra['decay'][0]

        def decay():
            pretrained.actor_weights(ctl.agent)[...] *= keep
        hooks.append(decay)
    if hooks:
        act = ctl.act

        def act_and_hook(*args, **kwargs):
            out = act(*args, **kwargs)
            for hook in hooks:
                hook()
            return out
        ctl.act = act_and_hook


def run_arm(task):
    """Run one life: task = (robot, checkpoint or None, arm, variant, seed, steps, reseed).

    The start pose is seed's, the learner's seed that of seed + reseed.
    """
    robot, checkpoint, (_, sched, extra), variant, seed, steps, reseed = task
    if checkpoint is None:
        return live(make_controller(robot, seed + reseed), robot, variant, seed, steps)
    ctl = make_controller(robot, seed + reseed, checkpoint=checkpoint,
                          pretrained_exploration=sched[0], pretrained_exploration_steps=sched[1])
    prepare(ctl, sched, extra)
    return live(ctl, robot, variant, seed, steps)


def run_gait(task):
    robot, variant, steps = task
    return rc.run_reference_gait(rc._env(robot, variant), steps)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--robot', default='a')
    parser.add_argument('--checkpoint', required=True)
    parser.add_argument('--arms', type=lambda t: [arm(s) for s in t.split(',')],
                        default=[arm('1:0'), arm('3:2000')])
    parser.add_argument('--first-variant', type=int, default=600,
                        help=f'first validation variant ({VALIDATION}..)')
    parser.add_argument('--runs', type=int, default=20)
    parser.add_argument('--steps', type=int, default=None)
    parser.add_argument('--jobs', type=int, default=2)
    parser.add_argument('--reseed', type=int, default=0,
                        help='learner seeds of runs k + K (variants and start poses kept)')
    args = parser.parse_args()
    robot, steps = args.robot, args.steps or rc.default_steps(args.robot)
    variants = [validation_seed(args.first_variant - VALIDATION + k) for k in range(args.runs)]
    start = time.perf_counter()
    gaits = {t[1]: c for t, c in executors.run(
        run_gait, [(robot, v, steps) for v in variants], 'local', args.jobs)}
    scratch = ('scratch', None, None)
    arms = [scratch] + args.arms
    tasks = [(robot, None if a is scratch else args.checkpoint, a, v, k, steps, args.reseed)
             for a in arms for k, v in enumerate(variants)]
    curves = {(t[2][0], t[3]): c for t, c in executors.run(run_arm, tasks, 'local', args.jobs)}
    gait_cm = np.array([gaits[v] for v in variants]) * rc.CM_PER_PULSE
    d = {a[0]: np.array([curves[(a[0], v)] for v in variants]) * rc.CM_PER_PULSE for a in arms}
    print(f'robot {robot}, validation variants {variants[0]}-{variants[-1]}, {steps} steps, '
          f'{time.perf_counter() - start:.0f} s; gait over the last {rc.LAST} steps '
          f'{rc.last_distance(gait_cm).mean():.1f} cm')
    scratch_hit = np.median([h or steps for h in rc.half_speed_steps(d['scratch'], gait_cm)])
    scratch_last = rc.last_distance(d['scratch'])
    print('| arm | steps to half the gait (/ scratch) | first 1000, cm | '
          'last 1000, cm | last >= scratch | last >= 1.1 x first |')
    print('|---|---|---|---|---|---|')
    for name, *_ in arms:
        first, last = rc.first_distance(d[name]), rc.last_distance(d[name])
        hit = np.median([h or steps for h in rc.half_speed_steps(d[name], gait_cm)])
        below = first < rc.last_distance(gait_cm)
        print(f'| {name} | {hit:.0f} ({hit / scratch_hit:.2f}) | {first.mean():.1f} | '
              f'{last.mean():.1f} | {np.sum(last >= scratch_last)}/{len(variants)} | '
              f'{np.sum(last[below] >= 1.1 * first[below])}/{below.sum()} |')
    print('variants where the last 1000 steps are behind scratch:')
    for name, *_ in arms[1:]:
        behind = [v for v, end, s in zip(variants, rc.last_distance(d[name]), scratch_last)
                  if end < s]
        print(f'  {name}: {", ".join(map(str, behind)) or "none"}')


if __name__ == '__main__':
    main()
