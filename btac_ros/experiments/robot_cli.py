"""``btac robot``: the paper's Fig. 14 (BTAC vs flat actor-critic on Robots A and B) in PyBullet.

Each run is one 3000-step life of a learner on one simulated robot (no episodes, as in
sec. 5): observe the commanded joint indices (i1, i2), pick one of 64 target pairs, get the
clipped wheel pulses of the 0.2 s step as reward. Parameters of sec. 5: gamma = 0.9,
alpha_pi = 0.1, alpha_v = 0.1, lambda_v = lambda_pi = 0.9; tile coding of Fig. 6 over the two
joint indices; BTAC's tree alternates joint 1 / joint 2 layer by layer.

State coding: joint index i in 0..7 goes to u = (i + 0.5) / 8 in the tile box [0, 1]. Eight
indices cannot each get their own cell of the finest 7 x 7 grid; with this mapping only
indices 3 and 4 share a 7-grid cell (the middle one) and the 2 x 2 grid (and 4 x 4, 6 x 6)
tells them apart, so the 64 states have 64 linearly independent feature vectors (any value
function of the 64 states is representable). The mapping u = i / 7 would merge 6 and 7 in
every grid (rank 49).

Outputs in ``--out``: ``distance.csv`` (robot,algorithm,seed,step,distance_cm; algorithm
'btac', 'flat', optionally 'random' (uniformly random actions), and 'gait' for the
hand-written reference), ``distance.png``, and a summary on stdout.
"""
from concurrent.futures import ProcessPoolExecutor
import contextlib
import csv
import multiprocessing
import os
import pathlib
import sys
import time

import numpy as np

from btac_ros.robots.wheel import MeasuringWheel

ALGORITHMS = ('btac', 'flat')
REFERENCES = ('random',)  # optional: uniformly random actions, for comparison
ROBOTS = ('a', 'b')
PAPER = {'gamma': 0.9, 'alpha_pi': 0.1, 'alpha_v': 0.1, 'lambda_v': 0.9, 'lambda_pi': 0.9}
SPEED_WINDOW = 200  # steps of the trailing window that defines "gait speed at step t"
LAST = 1000  # the summary's "distance over the last 1000 steps"
POSITIONS = 8
CM_PER_PULSE = MeasuringWheel().metres_per_pulse * 100.0  # 0.0471 cm
# Rough CPU ms per step (benchmarks/bench_robot.py), only to start the longest tasks first.
STEP_COST_MS = {'a': 1.25, 'b': 1.45, 'btac': 0.07, 'flat': 0.085, 'random': 0.0, 'gait': 0.0}
# Worker processes run one single-threaded simulation each: BLAS thread pools on 2-vectors
# only spin and steal the other core.
WORKER_ENV = {'OMP_NUM_THREADS': '1', 'OPENBLAS_NUM_THREADS': '1', 'MKL_NUM_THREADS': '1'}


def add_arguments(parser):
    parser.add_argument('--steps', type=int, default=3000, help='control steps per run (3000)')
    parser.add_argument('--runs', type=int, default=20, help='seeds per robot and algorithm (20)')
    parser.add_argument('--out', default='runs/robot', help='output folder (runs/robot)')
    parser.add_argument('--seed', type=int, default=0, help='base seed; run k uses seed + k (0)')
    parser.add_argument('--jobs', type=int, default=2, help='worker processes (2)')
    parser.add_argument('--robots', default='a,b', help="comma list of 'a', 'b' (a,b)")
    parser.add_argument('--algorithms', default='btac,flat',
                        help='comma list of btac, flat, random (btac,flat)')
    parser.add_argument('--no-plot', action='store_true', help='skip distance.png')


def state_point(index):
    """Return the tile-box point (u1, u2) of the joint index pair ``index``: (i + 0.5) / 8."""
    # Not in the paper (it only says Fig. 6's tile coding is used): see the module docstring.
    return (np.asarray(index, dtype=np.float64) + 0.5) / POSITIONS


def make_learner(algorithm, rng):
    """Return (ActorCritic with the sec. 5 parameters, TileCoder) for 'btac' or 'flat'."""
    from btac_ros.core.actor_critic import ActorCritic
    from btac_ros.core.softmax_policy import SoftmaxPolicy
    from btac_ros.core.tile_coding import TileCoder
    from btac_ros.core.tree_policy import BinaryTreePolicy
    coder = TileCoder()
    if algorithm == 'btac':
        # Flat action a = 8 * i1 + i2; layers split joint 1, joint 2, joint 1, ... (sec. 5).
        policy = BinaryTreePolicy.grid((POSITIONS, POSITIONS), coder.n_features,
                                       order='alternating')
    elif algorithm == 'flat':
        policy = SoftmaxPolicy(POSITIONS * POSITIONS, coder.n_features)
    else:
        raise ValueError(f"algorithm must be 'btac' or 'flat', got {algorithm!r}")
    return ActorCritic(policy, coder.n_features, rng=rng, **PAPER), coder


def run_seeds(seed):
    """Return (env seed, learner seed) of one run, both spawned from ``seed``."""
    env_ss, learner_ss = np.random.SeedSequence(seed).spawn(2)
    return int(env_ss.generate_state(1)[0]), np.random.default_rng(learner_ss)


def run_learner(env, algorithm, seed, steps):
    """Run one learner life of ``steps`` steps; return the accumulated reward (pulses) per step.

    The same ``seed`` gives the same start pose for every algorithm (paired runs).
    """
    env_seed, rng = run_seeds(seed)
    if algorithm == 'random':
        return run_random(env, env_seed, rng, steps)
    agent, coder = make_learner(algorithm, rng)
    features = [coder.active(state_point(divmod(s, POSITIONS))) for s in range(POSITIONS ** 2)]
    obs, _ = env.reset(seed=env_seed)
    action = agent.start(features[obs[0] * POSITIONS + obs[1]])
    total = 0
    out = np.empty(steps, dtype=np.int64)
    for t in range(steps):
        obs, reward, terminated, _, _ = env.step(action)
        total += int(reward)
        out[t] = total
        # The run ends after `steps` steps: bootstrap on V(s_T) (truncation).
        action = agent.step(reward, features[obs[0] * POSITIONS + obs[1]],
                            terminated=terminated, truncated=t == steps - 1)
    return out


def run_random(env, env_seed, rng, steps):
    """Return the accumulated reward (pulses) per step of uniformly random actions."""
    env.reset(seed=env_seed)
    actions = rng.integers(0, POSITIONS ** 2, steps)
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
        total += int(env.step(gait_action(env.robot, t))[1])
        out[t] = total
    return out


_ENVS = {}


def _env(robot):
    """Return this process's environment for ``robot`` (one physics client, reused)."""
    if robot not in _ENVS:
        from btac_ros.robots.envs import CrawlerEnv
        _ENVS[robot] = CrawlerEnv(robot, max_episode_steps=10 ** 9)
    return _ENVS[robot]


def run_task(task):
    """Run one (robot, algorithm, seed, steps) task; algorithm 'gait' runs the reference."""
    robot, algorithm, seed, steps = task
    env = _env(robot)
    if algorithm == 'gait':
        return task, run_reference_gait(env, steps)
    return task, run_learner(env, algorithm, seed, steps)


def task_cost(task):
    """Return the estimated CPU cost (ms) of one (robot, algorithm, seed, steps) task."""
    robot, algorithm, _, steps = task
    return steps * (STEP_COST_MS[robot] + STEP_COST_MS[algorithm])


@contextlib.contextmanager
def _environ(values):
    """Set the environment variables ``values`` inside the block, then restore them."""
    saved = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def run_sweep(robots, algorithms, seeds, steps, jobs):
    """Run every task, ``jobs`` worker processes (1 = in this process); return {task: curve}.

    Tasks start longest first, so the workers finish together. Workers are fresh ('spawn')
    processes with single-threaded BLAS (:data:`WORKER_ENV`); each run is seeded by its task,
    so the result does not depend on the process layout.
    """
    tasks = [(r, 'gait', 0, steps) for r in robots]
    tasks += [(r, a, s, steps) for s in seeds for r in robots for a in algorithms]
    tasks.sort(key=task_cost, reverse=True)  # stable: equal costs keep their order
    if jobs == 1:
        return dict(map(run_task, tasks))
    with ProcessPoolExecutor(max_workers=jobs,
                             mp_context=multiprocessing.get_context('spawn')) as pool:
        with _environ(WORKER_ENV):  # the workers start (and read it) while map submits
            curves = pool.map(run_task, tasks, chunksize=1)
        return dict(curves)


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


def summarise(results, robots, algorithms, seeds, steps, cm_per_pulse):
    """Return the summary lines (distances in cm)."""
    last = min(LAST, steps)
    lines = [f'distance over the last {last} steps (cm), mean +- sd over {len(seeds)} seeds '
             f'[min, max]:']
    for r in robots:
        gait = results[(r, 'gait', 0, steps)] * cm_per_pulse
        g_last = gait[-1] - (gait[-last - 1] if last < steps else 0.0)
        lines.append(f'  robot {r} gait   {g_last:8.1f}  (hand-written, deterministic)')
        for a in algorithms:
            d = np.array([results[(r, a, s, steps)] for s in seeds]) * cm_per_pulse
            d_last = d[:, -1] - (d[:, -last - 1] if last < steps else 0.0)
            lines.append(f'  robot {r} {a:6s} {d_last.mean():8.1f} +- {d_last.std():6.1f} '
                         f'[{d_last.min():.1f}, {d_last.max():.1f}]; total at step {steps}: '
                         f'{d[:, -1].mean():.1f}')
    lines.append(f'gait speed at step t = distance over the trailing {SPEED_WINDOW} steps / '
                 f'{SPEED_WINDOW}; reference = mean speed of the hand-written gait over the run')
    for r in robots:
        gait = results[(r, 'gait', 0, steps)] * cm_per_pulse
        ref = gait[-1] / steps
        lines.append(f'  robot {r}: hand-written gait {ref:.3f} cm/step; half = {ref / 2:.3f}')
        for a in algorithms:
            d = np.array([results[(r, a, s, steps)] for s in seeds]) * cm_per_pulse
            mean_hit = first_step_above(d.mean(axis=0), ref / 2)
            hits = [first_step_above(c, ref / 2) for c in d]
            got = sorted(h for h in hits if h is not None)
            median = f'{int(np.median(got))}' if got else 'n/a'
            lines.append(f'    {a:6s} mean curve first beats half at step '
                         f'{mean_hit if mean_hit is not None else "never"}; per seed: '
                         f'{len(got)}/{len(seeds)} do, median step {median}')
    return lines


def write_csv(path, results, robots, algorithms, seeds, steps, cm_per_pulse):
    """Write distance.csv: robot,algorithm,seed,step,distance_cm (step 1..steps)."""
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['robot', 'algorithm', 'seed', 'step', 'distance_cm'])
        keys = [(r, 'gait', 0, steps) for r in robots]
        keys += [(r, a, s, steps) for r in robots for a in algorithms for s in seeds]
        for key in keys:
            r, a, s, _ = key
            cm = results[key] * cm_per_pulse
            w.writerows((r, a, s, t + 1, f'{d:.4f}') for t, d in enumerate(cm))


def plot(path, results, robots, algorithms, seeds, steps, cm_per_pulse):
    """Save the Fig. 14 analogue: accumulated distance vs step, one panel per robot."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    colours = {'btac': 'tab:blue', 'flat': 'tab:red', 'random': 'tab:grey'}
    labels = {'btac': 'binary-tree AC', 'flat': 'flat AC', 'random': 'random actions'}
    fig, axes = plt.subplots(1, len(robots), figsize=(5.5 * len(robots), 4), squeeze=False)
    t = np.arange(1, steps + 1)
    for ax, r in zip(axes[0], robots):
        for a in algorithms:
            d = np.array([results[(r, a, s, steps)] for s in seeds]) * cm_per_pulse
            lo, hi = np.percentile(d, [10, 90], axis=0)
            ax.fill_between(t, lo, hi, color=colours[a], alpha=0.2, lw=0)
            ax.plot(t, d.mean(axis=0), color=colours[a],
                    label=f'{labels[a]} (mean, 10-90 % of {len(seeds)} seeds)')
        ax.plot(t, results[(r, 'gait', 0, steps)] * cm_per_pulse, 'k--', lw=1,
                label='hand-written gait')
        ax.set_title(f'Robot {r.upper()} (PyBullet)')
        ax.set_xlabel('step (0.2 s)')
        ax.set_ylabel('accumulated distance (cm)')
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc='upper left')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _parse_list(text, allowed, name):
    items = [x.strip() for x in text.split(',') if x.strip()]
    bad = [x for x in items if x not in allowed]
    if not items or bad or len(set(items)) != len(items):
        raise ValueError(f'--{name} must be a comma list of distinct {"/".join(allowed)}, '
                         f'got {text!r}')
    return tuple(items)


def run(args):
    try:
        for name in ('steps', 'runs', 'jobs'):
            if getattr(args, name) < 1:
                raise ValueError(f'--{name} must be >= 1, got {getattr(args, name)}')
        if args.seed < 0:
            raise ValueError(f'--seed must be >= 0, got {args.seed}')
        robots = _parse_list(args.robots, ROBOTS, 'robots')
        algorithms = _parse_list(args.algorithms, ALGORITHMS + REFERENCES, 'algorithms')
        out = pathlib.Path(args.out)
        if out.exists() and not out.is_dir():
            raise ValueError(f'--out {out} exists and is not a folder')
    except ValueError as exc:
        print(f'btac robot: error: {exc}', file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    seeds = [args.seed + k for k in range(args.runs)]
    jobs = min(args.jobs, os.cpu_count() or 1, len(seeds) * len(robots) * len(algorithms))
    start = time.perf_counter()
    results = run_sweep(robots, algorithms, seeds, args.steps, max(jobs, 1))
    wall = time.perf_counter() - start
    cm_per_pulse = CM_PER_PULSE
    write_csv(out / 'distance.csv', results, robots, algorithms, seeds, args.steps, cm_per_pulse)
    if not args.no_plot:
        plot(out / 'distance.png', results, robots, algorithms, seeds, args.steps, cm_per_pulse)
    n_steps = args.steps * (len(seeds) * len(robots) * len(algorithms) + len(robots))
    print(f'btac robot: {len(robots)} robot(s) x {len(algorithms)} algorithm(s) x '
          f'{len(seeds)} seed(s) x {args.steps} steps (+ gait) in {wall:.1f} s with '
          f'{jobs} job(s): {n_steps / wall:.0f} simulated steps/s')
    for line in summarise(results, robots, algorithms, seeds, args.steps, cm_per_pulse):
        print(line)
    print(f'wrote {out / "distance.csv"}' + ('' if args.no_plot else
                                              f' and {out / "distance.png"}'))
    return 0
