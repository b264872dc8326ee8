"""``btac robot``: the paper's Fig. 14 (BTAC vs flat actor-critic) on the simulated robots.

Each run is one life of a learner on one simulated robot (no episodes, as in sec. 5): observe
the commanded joint indices (i1, ..., iN), pick one of P^N joint targets, get the clipped wheel
pulses of the 0.2 s step as reward. Runs last 3000 steps on Robots A and B (sec. 5) and 5000 on
Robot C unless ``--steps`` says otherwise. The learner rates come from a settings profile of
``btac_ros.core.settings`` (``--settings paper``, the default, is sec. 5: gamma = 0.9,
alpha_pi = alpha_v = 0.1, lambda_v = lambda_pi = 0.9); tile coding of Fig. 6 over the two joint
indices (``make_coder('auto', N)``: that coding for two joints, pairs of joints for more);
BTAC's tree alternates joint 1 / joint 2 layer by layer.

State coding (``btac_ros.core.state_coding.state_point``): joint index i in 0..7 goes to
u = (i + 0.5) / 8 in the tile box [0, 1]. Eight
indices cannot each get their own cell of the finest 7 x 7 grid; with this mapping only
indices 3 and 4 share a 7-grid cell (the middle one) and the 2 x 2 grid (and 4 x 4, 6 x 6)
tells them apart, so the 64 states have 64 linearly independent feature vectors (any value
function of the 64 states is representable). The mapping u = i / 7 would merge 6 and 7 in
every grid (rank 49).

Algorithms (learners from ``btac_ros.core.agents``): 'btac' (the default tree layout of
``config/learner.yaml``, alternating), 'btac-alternating', 'btac-sequential', 'btac-factored'
(one tree per joint, sec. 6), 'flat' (Boltzmann over the joint actions, eq. 10),
'flat-factored' (one Boltzmann policy per joint, not in the paper) and 'random' (uniformly
random actions, for comparison). A learner whose actor would not fit in memory on a robot
(flat over Robot C's 8^8 joint actions) is refused with one line.

Every run is seeded by its seed alone (the same seed gives the same start pose and random
numbers to every algorithm and setting: paired runs), so the results do not depend on the
executor (``--executor local|ray``) or the number of workers.

``--variant-seed S`` runs run k on the randomized robot S + k
(:mod:`btac_ros.robots.variants`; 1000 and up are the held-out ones) and measures the
hand-written gait on each; ``--variant-scale K`` widens the held-out variants' ranges K times
(robots out of the training distribution). ``--checkpoint FILE`` (from ``btac pretrain``)
compares, paired by seed, 'pretrained' (the learner node's controller loading FILE as the node
does,
:mod:`btac_ros.cli.robot_life`) with 'scratch' (the same learner from zero): the
steps to half the gait's speed and the distance over the first and the last 1000 steps.

Outputs in ``--out``: ``distance.csv`` (robot,algorithm,seed,step,distance_cm; 'gait' rows are
the hand-written reference), ``distance.png``, and a summary on stdout.
"""
import csv
import pathlib
import sys
import time
from typing import NamedTuple

import numpy as np

from btac_ros.control.learner_config import LearnerConfig
from btac_ros.core.agents import check_actor_memory, make_agent, make_coder, state_point, \
    TREE_LAYOUTS
from btac_ros.core.settings import PAPER_ROBOT, PAPER_TASK, ROBOT_PROFILES, split_seed
from btac_ros.cli import executors
from btac_ros.cli.args import add_no_plot, comma_list, fail, nonnegative_int, \
    positive_float, positive_int, robot_list
from btac_ros.robots.models import label, model, ROBOTS
from btac_ros.robots.variants import check_scale
from btac_ros.robots.wheel import CM_PER_PULSE

DEFAULT_LAYOUT = LearnerConfig().tree_layout  # 'btac' = config/learner.yaml's tree_layout
MAX_ACTOR_MB = LearnerConfig().max_actor_mb
LEARNERS = ('btac',) + tuple(f'btac-{layout}' for layout in TREE_LAYOUTS) + ('flat',
                                                                            'flat-factored')
REFERENCES = ('random',)  # optional: uniformly random actions, for comparison
# The learner node's own controller (robot_life): from zero, or from --checkpoint.
NODE_ARMS = ('scratch', 'pretrained')
ALGORITHMS = LEARNERS + REFERENCES + NODE_ARMS
DEFAULT_ALGORITHMS = ('btac', 'flat')  # Fig. 14
# Robot C: the flat actor over 8^8 joint actions does not fit (max_actor_mb); the sequential
# tree is as slow as the alternating one and learns less (docs/robots.md), so it is left out.
DEFAULT_ALGORITHMS_C = ('btac', 'btac-factored', 'flat-factored', 'random')
DEFAULT_STEPS = {'a': PAPER_TASK.steps, 'b': PAPER_TASK.steps, 'c': 5000}
SPEED_WINDOW = 200  # steps of the trailing window that defines "gait speed at step t"
LAST = 1000  # the summary's "distance over the last 1000 steps"
# Rough CPU ms per step (benchmarks/bench_robot.py), only to start the longest tasks first.
STEP_COST_MS = {'a': 1.25, 'b': 1.45, 'c': 4.0, 'flat': 0.085, 'random': 0.0, 'gait': 0.0}
JOINT_COST_MS = 0.5  # a robot file's robot: per servo joint (C: 4.0 ms for 8)
LEARNER_COST_MS = 0.07


def default_steps(robot):
    """Return the steps of a run on ``robot``: 3000 (the paper's) up to 2 joints, else 5000."""
    return DEFAULT_STEPS.get(robot) or (PAPER_TASK.steps if model(robot).n_joints <= 2
                                        else DEFAULT_STEPS['c'])


def default_algorithms(robots):
    """Return the default algorithms: Fig. 14's up to 2 joints, else the robots' own trees."""
    if all(model(r).n_joints <= 2 for r in robots):
        return DEFAULT_ALGORITHMS
    if 'c' in robots:
        return DEFAULT_ALGORITHMS_C
    return tuple(dict.fromkeys(f'btac-{model(r).tree_layout}' for r in robots)) + REFERENCES


def has_gait(robot):
    """Return True if ``robot``'s file has a hand-written gait (else: no gait reference)."""
    return bool(model(robot).gait)


class Task(NamedTuple):
    """One run: a learner (or 'gait', 'random') on one robot, one seed, one settings profile."""

    robot: str
    algorithm: str
    seed: int
    steps: int
    settings: object = PAPER_ROBOT
    variant: int = 0
    checkpoint: str = None
    variant_scale: float = 1.0


def add_arguments(parser):
    parser.add_argument('--steps', type=positive_int, default=None,
                        help='control steps per run (3000 on Robots A and B, 5000 on C and '
                             'on a robot file with more than 2 joints)')
    parser.add_argument('--runs', type=positive_int, default=20,
                        help='seeds per robot and algorithm (20)')
    parser.add_argument('--out', default='runs/robot', help='output folder (runs/robot)')
    parser.add_argument('--seed', type=nonnegative_int, default=0,
                        help='base seed; run k uses seed + k (0)')
    parser.add_argument('--robots', type=robot_list, default=('a', 'b'),
                        help='comma list of a, b, c and robot files (docs/your_robot.md) '
                             '(a,b)')
    parser.add_argument('--algorithms', type=comma_list(ALGORITHMS), default=None,
                        help=f'comma list of {", ".join(ALGORITHMS)} (default '
                             f'{",".join(DEFAULT_ALGORITHMS)}; with robot c '
                             f'{",".join(DEFAULT_ALGORITHMS_C)}; with another robot of more '
                             "than 2 joints its file's tree and random)")
    parser.add_argument('--settings', choices=tuple(ROBOT_PROFILES), default='paper',
                        help="learner rates: 'paper' (sec. 5, the reproduction) or another "
                             'profile of btac_ros.core.settings.ROBOT_PROFILES (paper)')
    parser.add_argument('--variant-seed', type=nonnegative_int, default=None,
                        help='run k on randomized robot S + k (1000 and up: held out); '
                             'default: the robot as built')
    parser.add_argument('--variant-scale', type=positive_float, default=1.0, metavar='K',
                        help='with --variant-seed 1000 and up: widen every range of the '
                             'randomized robots K times, out of the training distribution '
                             '(1)')
    parser.add_argument('--checkpoint', metavar='FILE', default=None,
                        help="a btac pretrain checkpoint: compare 'pretrained' (from it) "
                             "with 'scratch' (default algorithms then)")
    add_executor_arguments(parser)
    add_no_plot(parser, 'distance.png')


def add_executor_arguments(parser):
    """Add ``--jobs``, ``--executor`` and ``--address`` (shared with ``btac sweep``)."""
    parser.add_argument('--jobs', type=positive_int, default=2,
                        help='worker processes, or CPUs of a local Ray instance (2)')
    parser.add_argument('--executor', choices=executors.EXECUTORS, default='local',
                        help="'local' processes or 'ray' (pip install '.[cluster]') (local)")
    parser.add_argument('--address', default=None,
                        help='with --executor ray: address of an existing Ray cluster')


def algorithm_spec(algorithm):
    """Return (factory algorithm, tree layout) of a ``btac robot`` algorithm name."""
    if algorithm not in LEARNERS:
        raise ValueError(f'algorithm must be one of {", ".join(LEARNERS)}, got {algorithm!r}')
    if algorithm.startswith('btac-'):
        return 'btac', algorithm[len('btac-'):]
    return algorithm, DEFAULT_LAYOUT


def make_learner(algorithm, rng, settings=PAPER_ROBOT, shape=(8, 8), coding='auto'):
    """Return (ActorCritic with the rates of ``settings``, state coder) for a learner.

    ``shape``: positions per joint. The coder is ``make_coder(coding, shape)``; 'auto' is
    Fig. 6's tile coding for N = 2; 'btac' uses the default tree layout of
    ``config/learner.yaml``.
    """
    kind, layout = algorithm_spec(algorithm)
    coder = make_coder(coding, shape)
    agent = make_agent(kind, layout, shape, coder.n_features, rates=settings, rng=rng)
    return agent, coder


def check_memory(algorithm, shape, steps):
    """Raise ValueError (one line) when the actor of a ``steps``-step run would be too big."""
    kind, layout = algorithm_spec(algorithm)
    coder = make_coder('auto', shape)
    check_actor_memory(kind, layout, shape, coder.n_features, MAX_ACTOR_MB,
                       n_active=coder.n_active, steps=steps)


def run_seeds(seed):
    """Return (env seed, learner seed) of one run, both spawned from ``seed``."""
    env_seed, learner_ss = split_seed(seed)
    return env_seed, np.random.default_rng(learner_ss)


def run_learner(env, algorithm, seed, steps, settings=PAPER_ROBOT, coding='auto'):
    """Run one learner life of ``steps`` steps; return the accumulated reward (pulses) per step.

    The same ``seed`` gives the same start pose and random numbers for every algorithm and
    setting (paired runs).
    """
    env_seed, rng = run_seeds(seed)
    if algorithm == 'random':
        return run_random(env, env_seed, rng, steps)
    shape = (env.n_positions,) * env.n_joints
    agent, coder = make_learner(algorithm, rng, settings, shape, coding)
    strides = np.cumprod((1,) + shape[::-1])[:-1][::-1]
    features = {}

    def active(obs):
        # One coder call per state visited (P^N states are too many to list at N = 8).
        s = int(obs @ strides)
        if s not in features:
            features[s] = coder.active(state_point(obs, env.n_positions))
        return features[s]

    obs, _ = env.reset(seed=env_seed)
    action = agent.start_trusted(*active(obs))
    total = 0
    out = np.empty(steps, dtype=np.int64)
    for t in range(steps):
        obs, reward, terminated, _, _ = env.step(action)
        total += int(reward)
        out[t] = total
        # The run ends after `steps` steps: bootstrap on V(s_T) (truncation).
        action = agent.step_trusted(float(reward), *active(obs), terminated=terminated,
                                    truncated=t == steps - 1)
    return out


def run_random(env, env_seed, rng, steps):
    """Return the accumulated reward (pulses) per step of uniformly random actions."""
    env.reset(seed=env_seed)
    actions = rng.integers(0, env.n_actions, steps)
    total = 0
    out = np.empty(steps, dtype=np.int64)
    for t in range(steps):
        total += int(env.step(int(actions[t]))[1])
        out[t] = total
    return out


def run_reference_gait(env, steps):
    """Return the accumulated reward (pulses) per step of the hand-written gait."""
    from btac_ros.robots.gaits import gait, gait_action
    env.reset(options={'start_index': gait(env.robot)[-1]})
    total = 0
    out = np.empty(steps, dtype=np.int64)
    for t in range(steps):
        total += int(env.step(gait_action(env.robot, t, env.n_positions))[1])
        out[t] = total
    return out


_ENVS = {}


def _env(robot, variant=0, scale=1.0):
    """Return this process's environment for ``robot`` (one physics client, reused)."""
    env = _ENVS.get(robot)
    if env is not None and (env.sim.variant.seed, env.sim.variant.scale) != (variant, scale):
        env.close()
        env = None
    if env is None:
        from btac_ros.robots.envs import CrawlerEnv
        env = _ENVS[robot] = CrawlerEnv(robot, max_episode_steps=10 ** 9, variant=variant,
                                        variant_scale=scale)
    return env


def run_task(task):
    """Run one :class:`Task`; algorithm 'gait' runs the reference. Returns the pulse curve."""
    if task.algorithm in NODE_ARMS:
        from btac_ros.cli.robot_life import live, make_controller
        rates = {k: getattr(task.settings, k)
                 for k in ('gamma', 'alpha_v', 'alpha_pi', 'lambda_v', 'lambda_pi')}
        checkpoint = task.checkpoint if task.algorithm == 'pretrained' else None
        ctl = make_controller(task.robot, task.seed, checkpoint=checkpoint, **rates)
        return live(ctl, task.robot, task.variant, task.seed, task.steps, task.variant_scale)
    env = _env(task.robot, task.variant, task.variant_scale)
    if task.algorithm == 'gait':
        return run_reference_gait(env, task.steps)
    return run_learner(env, task.algorithm, task.seed, task.steps, task.settings)


def task_cost(task):
    """Return the estimated CPU cost (ms) of one :class:`Task`."""
    robot, algorithm, _, steps = task[:4]
    learner = STEP_COST_MS.get(algorithm, LEARNER_COST_MS)
    robot_ms = STEP_COST_MS.get(robot) or JOINT_COST_MS * model(robot).n_joints
    return steps * (robot_ms + learner)


def make_tasks(robots, algorithms, seeds, steps, settings=PAPER_ROBOT, variant_seed=None,
               checkpoint=None, variant_scale=1.0):
    """Return the tasks of a sweep (the gait references first), longest first.

    ``steps``: {robot: steps}. With ``variant_seed`` S, seed k-th runs on variant S + k, and
    each variant gets its gait (keyed by the run's seed). The sort is stable: equal costs
    keep their order.
    """
    variants = dict.fromkeys(seeds, 0) if variant_seed is None else \
        {s: variant_seed + k for k, s in enumerate(seeds)}
    gaits = [r for r in robots if has_gait(r)]
    if variant_seed is None:
        tasks = [Task(r, 'gait', 0, steps[r]) for r in gaits]
    else:
        tasks = [Task(r, 'gait', s, steps[r], variant=variants[s], variant_scale=variant_scale)
                 for s in seeds for r in gaits]
    tasks += [Task(r, a, s, steps[r], settings, variants[s], checkpoint, variant_scale)
              for s in seeds
              for r in robots for a in algorithms]
    return sorted(tasks, key=task_cost, reverse=True)


def run_sweep(robots, algorithms, seeds, steps, jobs=1, executor='local', address=None,
              settings=PAPER_ROBOT, variant_seed=None, checkpoint=None, variant_scale=1.0):
    """Run every task; return {(robot, algorithm, seed, steps): curve}.

    ``steps``: an int or {robot: steps}. Tasks start longest first, so the workers finish
    together; each run is seeded by its task, so the result does not depend on the layout.
    """
    if not isinstance(steps, dict):
        steps = dict.fromkeys(robots, steps)
    tasks = make_tasks(robots, algorithms, seeds, steps, settings, variant_seed, checkpoint,
                       variant_scale)
    return {task[:4]: curve for task, curve in executors.run(run_task, tasks, executor, jobs,
                                                              address)}


def trailing_speed(curve, window=SPEED_WINDOW):
    """Return the speed at each step t >= window: (D(t) - D(t - window)) / window."""
    curve = np.asarray(curve, dtype=np.float64)
    return (curve[window:] - curve[:-window]) / window


def first_step_above(curve, threshold, window=SPEED_WINDOW):
    """Return the first step (1-based) whose trailing speed >= threshold, or None."""
    if len(curve) <= window:
        return None
    hits = np.flatnonzero(trailing_speed(curve, window) >= threshold)
    return int(hits[0]) + window + 1 if hits.size else None


def last_distance(curve_cm, last=LAST):
    """Return the distance covered over the last ``last`` steps (all of them if fewer)."""
    curve_cm = np.asarray(curve_cm)
    steps = curve_cm.shape[-1]
    return curve_cm[..., -1] - (curve_cm[..., -last - 1] if last < steps else 0.0)


def gait_curves(results, robot, seeds, steps):
    """Return the gait reference of each seed, pulses [n_seeds, steps].

    With variants each seed has its own (keyed by the seed); else the one gait (seed 0).
    None: the robot has no gait.
    """
    if not has_gait(robot):
        return None
    keys = [(robot, 'gait', s, steps) for s in seeds]
    if not all(k in results for k in keys):
        keys = [(robot, 'gait', 0, steps)] * len(seeds)
    return np.array([results[k] for k in keys])


def first_distance(curve_cm, first=LAST):
    """Return the distance covered over the first ``first`` steps (all of them if fewer)."""
    curve_cm = np.asarray(curve_cm)
    return curve_cm[..., min(first, curve_cm.shape[-1]) - 1]


def half_speed_steps(d, gaits):
    """Return each run's first step at half its gait's mean speed (None: never)."""
    return [first_step_above(c, g[-1] / len(g) / 2) for c, g in zip(d, gaits)]


def summarise(results, robots, algorithms, seeds, steps, cm_per_pulse=CM_PER_PULSE):
    """Return the summary lines (distances in cm); ``steps``: {robot: steps}."""
    n = len(seeds)
    lines = [f'distance over the last {LAST} steps (or the whole run if shorter), cm, '
             f'mean +- sd over {n} seeds [min, max]:']
    for r in robots:
        gait = gait_curves(results, r, seeds, steps[r])
        if gait is None:
            lines.append(f'  robot {label(r)} gait   no gait (the robot file has none)')
        else:
            gait = gait * cm_per_pulse
            lines.append(f'  robot {label(r)} gait   {last_distance(gait).mean():8.1f}  '
                         '(hand-written, deterministic' + (')' if np.all(gait == gait[0]) else
                                                           ', mean over the variants)'))
        for a in algorithms:
            d = np.array([results[(r, a, s, steps[r])] for s in seeds]) * cm_per_pulse
            d_last = last_distance(d)
            lines.append(f'  robot {label(r)} {a:6s} {d_last.mean():8.1f} +- {d_last.std():6.1f} '
                         f'[{d_last.min():.1f}, {d_last.max():.1f}]; total at step {steps[r]}: '
                         f'{d[:, -1].mean():.1f}')
    lines.append(f'gait speed at step t = distance over the trailing {SPEED_WINDOW} steps / '
                 f'{SPEED_WINDOW}; reference = mean speed of the hand-written gait over the run')
    for r in robots:
        gaits = gait_curves(results, r, seeds, steps[r])
        if gaits is None:
            lines.append(f'  robot {label(r)}: no gait, so no half-gait speed')
            if all(a in algorithms for a in NODE_ARMS):
                lines += compare_arms(results, r, seeds, steps[r], None)
            continue
        gaits = gaits * cm_per_pulse
        ref = gaits[:, -1].mean() / steps[r]
        lines.append(f'  robot {label(r)}: hand-written gait {ref:.3f} cm/step; half = '
                     f'{ref / 2:.3f}'
                     + ('' if np.all(gaits == gaits[0]) else ' (mean; each run against its '
                                                             "variant's gait)"))
        for a in algorithms:
            d = np.array([results[(r, a, s, steps[r])] for s in seeds]) * cm_per_pulse
            mean_hit = first_step_above(d.mean(axis=0), ref / 2)
            got = sorted(h for h in half_speed_steps(d, gaits) if h is not None)
            median = f'{int(np.median(got))}' if got else 'n/a'
            lines.append(f'    {a:6s} mean curve first beats half at step '
                         f'{mean_hit if mean_hit is not None else "never"}; per seed: '
                         f'{len(got)}/{n} do, median step {median}')
        if all(a in algorithms for a in NODE_ARMS):
            lines += compare_arms(results, r, seeds, steps[r], gaits)
    return lines


def compare_arms(results, robot, seeds, steps, gaits):
    """Return the lines comparing 'pretrained' with 'scratch', paired by seed."""
    d = {a: np.array([results[(robot, a, s, steps)] for s in seeds]) * CM_PER_PULSE
         for a in NODE_ARMS}
    first = {a: first_distance(d[a]) for a in NODE_ARMS}
    last = {a: last_distance(d[a]) for a in NODE_ARMS}
    if gaits is None:
        half = '    steps to half the gait speed: no gait'
    else:
        # A run that never reaches half speed counts as reaching it at the end (a lower
        # bound).
        hit = {a: np.array([h or steps for h in half_speed_steps(d[a], gaits)], dtype=float)
               for a in NODE_ARMS}
        never = {a: sum(h is None for h in half_speed_steps(d[a], gaits)) for a in NODE_ARMS}
        ratio = np.median(hit['pretrained']) / max(np.median(hit['scratch']), 1.0)
        half = (f'    steps to half the gait speed (median; never = {steps}): pretrained '
                f'{np.median(hit["pretrained"]):.0f} ({never["pretrained"]} never), scratch '
                f'{np.median(hit["scratch"]):.0f} ({never["scratch"]} never): ratio '
                f'{ratio:.2f}')
    first_ratio = f'ratio {first["pretrained"].mean() / first["scratch"].mean():.2f}' \
        if first['scratch'].mean() > 0 else 'no ratio: scratch <= 0'
    wins = int(np.sum(last['pretrained'] >= last['scratch']))
    return [f'  robot {label(robot)}: pretrained vs scratch, paired over {len(seeds)} seeds',
            half,
            f'    first {LAST} steps: pretrained {first["pretrained"].mean():.1f} cm, scratch '
            f'{first["scratch"].mean():.1f} cm: {first_ratio}',
            f'    last {LAST} steps: pretrained {last["pretrained"].mean():.1f} cm, scratch '
            f'{last["scratch"].mean():.1f} cm; pretrained >= scratch on {wins}/{len(seeds)} '
            'seeds']


def write_csv(path, results, robots, algorithms, seeds, steps, cm_per_pulse=CM_PER_PULSE):
    """Write distance.csv: robot,algorithm,seed,step,distance_cm (step 1..steps)."""
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['robot', 'algorithm', 'seed', 'step', 'distance_cm'])
        keys = [k for r in robots for k in dict.fromkeys(
            (r, 'gait', s, steps[r]) if (r, 'gait', s, steps[r]) in results
            else (r, 'gait', 0, steps[r]) for s in seeds)]
        keys = [k for k in keys if k in results]  # no 'gait' rows for a robot without one
        keys += [(r, a, s, steps[r]) for r in robots for a in algorithms for s in seeds]
        for key in keys:
            r, a, s, _ = key
            cm = results[key] * cm_per_pulse
            w.writerows((label(r), a, s, t + 1, f'{d:.4f}') for t, d in enumerate(cm))


COLOURS = {'scratch': 'tab:blue', 'pretrained': 'tab:green',
           'btac': 'tab:blue', 'btac-alternating': 'tab:cyan', 'btac-sequential': 'tab:green',
           'btac-factored': 'tab:purple', 'flat': 'tab:red', 'flat-factored': 'tab:orange',
           'random': 'tab:grey'}
LABELS = {'btac': 'binary-tree AC', 'flat': 'flat AC', 'random': 'random actions',
          'scratch': 'from scratch', 'pretrained': 'pretrained (btac pretrain)'}


def plot(path, results, robots, algorithms, seeds, steps, cm_per_pulse=CM_PER_PULSE):
    """Save the Fig. 14 analogue: accumulated distance vs step, one panel per robot."""
    from btac_ros.cli.figures import pyplot
    plt = pyplot()
    fig, axes = plt.subplots(1, len(robots), figsize=(5.5 * len(robots), 4), squeeze=False)
    for ax, r in zip(axes[0], robots):
        t = np.arange(1, steps[r] + 1)
        for a in algorithms:
            d = np.array([results[(r, a, s, steps[r])] for s in seeds]) * cm_per_pulse
            lo, hi = np.percentile(d, [10, 90], axis=0)
            ax.fill_between(t, lo, hi, color=COLOURS[a], alpha=0.2, lw=0)
            ax.plot(t, d.mean(axis=0), color=COLOURS[a],
                    label=f'{LABELS.get(a, a)} (mean, 10-90 % of {len(seeds)} seeds)')
        gaits = gait_curves(results, r, seeds, steps[r])
        if gaits is not None:
            ax.plot(t, gaits.mean(axis=0) * cm_per_pulse, 'k--', lw=1,
                    label='hand-written gait' + ('' if np.all(gaits == gaits[0]) else
                                                 ' (mean over the variants)'))
        ax.set_title(f'Robot {label(r).upper()} (PyBullet)' if r in ROBOTS else
                     f'{label(r)} (PyBullet)')
        ax.set_xlabel('step (0.2 s)')
        ax.set_ylabel('accumulated distance (cm)')
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc='upper left')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def robot_shape(robot):
    """Return the joint-target grid (P, ..., P) of ``robot``: positions per joint."""
    m = model(robot)
    return (m.servo.positions,) * m.n_joints


def check_learners(robots, algorithms, steps):
    """Return a one-line error if a learner does not fit in memory on a robot, else None."""
    for r in robots:
        for a in algorithms:
            if a in LEARNERS:
                try:
                    check_memory(a, robot_shape(r), steps[r])
                except ValueError as exc:
                    return f'--algorithms {a} on robot {label(r)}: {exc}'
    return None


def check_checkpoint(checkpoint, robots, algorithms):
    """Return a one-line error if 'pretrained' lacks a checkpoint that loads, else None."""
    if 'pretrained' not in algorithms:
        return None if checkpoint is None else \
            "--checkpoint: needs the algorithm 'pretrained' (the default with --checkpoint)"
    if checkpoint is None:
        return '--algorithms pretrained needs --checkpoint FILE (from btac pretrain)'
    from btac_ros.cli.robot_life import checkpoint_problem
    for r in robots:
        problem = checkpoint_problem(checkpoint, r)
        if problem:
            return f'--checkpoint on robot {label(r)}: {problem}'
    return None


def check_variant_scale(args):
    """Return a one-line error unless ``--variant-scale`` fits the variants run (the sim's rule).

    Runs k go on variant S + k >= S, so the first variant decides (0 without
    ``--variant-seed``).
    """
    try:
        check_scale(args.variant_scale, 0 if args.variant_seed is None else args.variant_seed)
    except ValueError as exc:
        return f'--variant-scale: {exc}'
    return None


def make_out(out, command):
    """Return the folder ``out``, made if new; print one line and return None if it is a file."""
    out = pathlib.Path(out)
    if out.exists() and not out.is_dir():
        print(f'btac {command}: error: argument --out: {out} exists and is not a folder',
              file=sys.stderr)
        return None
    out.mkdir(parents=True, exist_ok=True)
    return out


def run(args):
    out = make_out(args.out, 'robot')
    if out is None:
        return 2
    robots, algorithms = args.robots, args.algorithms
    if algorithms is None and args.checkpoint:
        algorithms = NODE_ARMS
    if algorithms is None:
        algorithms = default_algorithms(robots)
    seeds = [args.seed + k for k in range(args.runs)]
    steps = {r: args.steps or default_steps(r) for r in robots}
    settings = ROBOT_PROFILES[args.settings]
    message = check_learners(robots, algorithms, steps) or check_checkpoint(
        args.checkpoint, robots, algorithms) or check_variant_scale(args)
    if message:
        return fail('robot', message)
    start = time.perf_counter()
    try:
        results = run_sweep(robots, algorithms, seeds, steps, args.jobs, args.executor,
                            args.address, settings, args.variant_seed, args.checkpoint,
                            args.variant_scale)
    except executors.ExecutorError as exc:
        return fail('robot', exc)
    wall = time.perf_counter() - start
    write_csv(out / 'distance.csv', results, robots, algorithms, seeds, steps)
    if not args.no_plot:
        plot(out / 'distance.png', results, robots, algorithms, seeds, steps)
    n_steps = sum(steps[r] * (len(seeds) * len(algorithms) + has_gait(r)) for r in robots)
    print(f'btac robot: {len(robots)} robot(s) x {len(algorithms)} algorithm(s) x '
          f'{len(seeds)} seed(s) ({args.settings} settings, steps '
          f'{"/".join(str(steps[r]) for r in robots)}) + gait in {wall:.1f} s with '
          f'{args.jobs} {args.executor} job(s): {n_steps / wall:.0f} simulated steps/s')
    for line in summarise(results, robots, algorithms, seeds, steps):
        print(line)
    print(f'wrote {out / "distance.csv"}' + ('' if args.no_plot else
                                              f' and {out / "distance.png"}'))
    return 0
