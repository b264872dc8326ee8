"""``btac pretrain``: learn on randomized simulated robots, write a checkpoint the learner loads.

1. Training: ``--learners`` K learners, each one life over ``--variants`` randomized robots
   in turn (:mod:`btac_ros.robots.variants`, training seeds 1..499, none shared), ``--steps``
   steps on each; the parameters carry over from one variant to the next (a fresh transition
   at each change). The learner is the node's own controller
   (:mod:`btac_ros.cli.robot_life`), with the node's default rates.
2. Candidates: the K learners' parameters and, for dense actors, their average (the mean of
   the K weight vectors w and theta).
3. Validation: each candidate continues learning, as it would on a robot, for
   ``--validation-steps`` steps on each of ``--validation-runs`` validation variants (seeds
   500..999; the same variants and start poses for every candidate). The candidate with the
   largest mean distance is written.
4. Chance: learners from scratch on the first ``--chance-runs`` validation variants, over the
   learner's ``transfer_check_steps`` (200); their mean distance is the record's chance, what
   the learner's transfer check compares a pretrained policy's first steps with.

``DIR/checkpoint.npz`` is an ordinary learner checkpoint at step 0, with the joint layout,
the rates and the pretraining record (``extra/pretrained``); ``learner -p
checkpoint_path:=DIR/checkpoint.npz`` and ``btac robot --checkpoint`` load it. A robot with
another layout gets a one-line error. ``DIR/pretrain.json`` has every candidate's validation
score. ``DIR/parts/`` keeps each finished run: an interrupted pretraining resumes from them
(the same arguments), and the result is the same. Variant seeds 1000 and up (held out) are
never used. Every run is seeded by its task, so ``--executor local|ray`` write the same bytes.
"""
import hashlib
import json
import pathlib
import sys
import time
from typing import NamedTuple

import numpy as np

from btac_ros.control import pretrained
from btac_ros.control.checkpoint import save_checkpoint
from btac_ros.control.learner_config import LIVE_PARAMS
from btac_ros.cli import executors
from btac_ros.cli.args import add_robot_argument, fail, nonnegative_int, positive_int
from btac_ros.cli.robot_cli import add_executor_arguments, default_steps, make_out
from btac_ros.cli.robot_life import live, make_controller, robot_config
from btac_ros.robots.models import label, model
from btac_ros.robots.variants import training_seed, validation_seed

AVERAGE = 'average'
CHANCE = 'chance'  # the chance runs' name: learners from scratch
SHORT_VARIANTS, SHORT_STEPS = 9, 1000  # the training of a robot with up to 2 joints
LONG_VARIANTS = 6  # more joints: 6 variants of half a run's steps each


class Run(NamedTuple):
    """One run of the pretraining: a learner's training life or a candidate's validation."""

    kind: str          # 'train' or 'validate'
    robot: str
    name: str          # 'learner<k>' or the candidate's name
    variants: tuple    # variant seeds, in turn
    steps: int         # steps on each variant
    seed: int          # the run's seed (start poses, the learner's sampling)
    params: object = None  # validate: the candidate's state dict


def add_arguments(parser):
    add_robot_argument(parser)
    parser.add_argument('--out', default='runs/pretrain', help='output folder (runs/pretrain)')
    parser.add_argument('--learners', type=positive_int, default=4,
                        help='K learners trained in parallel, then combined (4)')
    parser.add_argument('--variants', type=positive_int, default=None,
                        help='randomized robots each learner learns on, in turn (9 up to 2 '
                             'joints, Robots A and B; 6 above, C)')
    parser.add_argument('--steps', type=positive_int, default=None,
                        help='steps on each variant (1000 up to 2 joints; 2500 on C and on a '
                             'robot file with more than 2 joints)')
    parser.add_argument('--validation-runs', type=positive_int, default=4,
                        help='validation variants per candidate (4)')
    parser.add_argument('--validation-steps', type=positive_int, default=1000,
                        help='steps of each validation run (1000)')
    parser.add_argument('--chance-runs', type=positive_int, default=20,
                        help='validation variants a learner from scratch runs on to measure '
                             "chance for the learner's transfer check (20)")
    parser.add_argument('--seed', type=nonnegative_int, default=0, help='base seed (0)')
    parser.add_argument('--no-progress', action='store_true', help='no progress bar')
    add_executor_arguments(parser)


def default_training(robot):
    """Return (variants, steps on each) of a learner's training on ``robot``.

    Up to 2 joints (A, B) 9 variants x 1000 steps, more joints (C) 6 x half of
    :func:`default_steps` (2500): on validation variants they ended ahead of scratch on more
    seeds than 3 variants of the same steps in all (docs/pretraining.md).
    """
    if model(robot).n_joints <= 2:
        return SHORT_VARIANTS, SHORT_STEPS
    return LONG_VARIANTS, default_steps(robot) // 2


def plan_training(robot, learners, variants, steps, seed):
    """Return the K training runs: learner k on training variants k*V+1 .. k*V+V."""
    return [Run('train', robot, f'learner{k}',
                tuple(training_seed(k * variants + i) for i in range(variants)), steps,
                _seed(seed, 'train', k)) for k in range(learners)]


def plan_validation(robot, candidates, runs, steps, seed):
    """Return the validation runs of ``candidates`` ({name: params}), paired by variant."""
    return [Run('validate', robot, name, (validation_seed(j),), steps,
                _seed(seed, 'validate', j), params)
            for name, params in candidates.items() for j in range(runs)]


def plan_chance(robot, runs, seed):
    """Return the chance runs: learners from scratch over the transfer check's first steps."""
    steps = robot_config(robot).transfer_check_steps
    return [Run('validate', robot, CHANCE, (validation_seed(j),), steps,
                _seed(seed, 'validate', j)) for j in range(runs)]


def _seed(seed, kind, k):
    """Return the seed of run k of ``kind``, spawned from the base seed."""
    return int(np.random.SeedSequence([seed, 1 if kind == 'train' else 2, k])
               .generate_state(1)[0])


def run_one(run):
    """Run one :class:`Run`; return (state dict, per-variant distances in pulses)."""
    ctl = make_controller(run.robot, run.seed, params=run.params)
    distances = [int(live(ctl, run.robot, v, run.seed + i, run.steps)[-1])
                 for i, v in enumerate(run.variants)]
    return ctl.agent.state_dict(), distances


def average(states):
    """Return the mean of dense state dicts, or None when they cannot be averaged."""
    if any('theta_nodes' in s for s in states):
        return None  # a sparse store's entries differ between learners
    return {k: np.mean([s[k] for s in states], axis=0) for k in states[0]}


class Parts:
    """Finished runs on disk (``DIR/parts``), so that an interrupted pretraining resumes."""

    def __init__(self, out, key):
        self.dir = pathlib.Path(out) / 'parts'
        self.dir.mkdir(parents=True, exist_ok=True)
        self.key = key

    def _path(self, run):
        return self.dir / f'{run.kind}_{run.name}_{run.variants[0]}.npz'

    def get(self, run):
        """Return the stored result of ``run``, or None."""
        path = self._path(run)
        if not path.exists():
            return None
        with np.load(path, allow_pickle=False) as z:
            if str(z['key']) != self.key:
                return None
            state = {k[len('param/'):]: z[k] for k in z.files if k.startswith('param/')}
            return state, [int(d) for d in z['distances']]

    def put(self, run, result):
        state, distances = result
        tmp = self._path(run).with_suffix('.tmp')
        with open(tmp, 'wb') as f:
            np.savez(f, key=np.array(self.key), distances=np.array(distances),
                     **{f'param/{k}': v for k, v in state.items()})
        tmp.replace(self._path(run))


def execute(runs, parts, args, bar):
    """Return {run name and variant: result} of ``runs``, from ``parts`` or by running them."""
    results, todo = {}, []
    for run in runs:
        stored = parts.get(run)
        if stored is None:
            todo.append(run)
        else:
            results[(run.name, run.variants[0])] = stored
            bar.update(run.steps * len(run.variants))
    for run, result in executors.run(run_one, todo, args.executor, args.jobs, args.address):
        parts.put(run, result)
        results[(run.name, run.variants[0])] = result
        bar.update(run.steps * len(run.variants))
    return results


def run(args):
    out = make_out(args.out, 'pretrain')
    if out is None:
        return 2
    robot = args.robot
    variants, steps = default_training(robot)
    variants, steps = args.variants or variants, args.steps or steps
    try:
        training = plan_training(robot, args.learners, variants, steps, args.seed)
        validation_seed(args.validation_runs - 1)
        chance_runs = plan_chance(robot, args.chance_runs, args.seed)
    except ValueError as exc:
        return fail('pretrain', f'--learners/--variants/--validation-runs/--chance-runs: {exc}')
    # The robot's model and URDF text: a changed robot file does not reuse old parts.
    key = json.dumps([robot, repr(model(robot)), model(robot).urdf.read_text(), args.learners,
                      variants, steps, args.validation_runs, args.validation_steps,
                      args.chance_runs, args.seed])
    parts = Parts(out, hashlib.sha256(key.encode()).hexdigest()[:16])
    total = len(training) * variants * steps
    total += (args.learners + 1) * args.validation_runs * args.validation_steps
    total += sum(r.steps for r in chance_runs)
    from tqdm import tqdm
    start = time.perf_counter()
    with tqdm(total=total, unit='step', file=sys.stderr, desc=f'pretrain robot {label(robot)}',
              disable=args.no_progress) as bar:
        try:
            trained = execute(training, parts, args, bar)
            candidates = {r.name: trained[(r.name, r.variants[0])][0] for r in training}
            mean = average(list(candidates.values()))
            if mean is not None:
                candidates[AVERAGE] = mean
            validation = plan_validation(robot, candidates, args.validation_runs,
                                         args.validation_steps, args.seed)
            validated = execute(validation, parts, args, bar)
            from_scratch = execute(chance_runs, parts, args, bar)
        except executors.ExecutorError as exc:
            return fail('pretrain', exc)
    wall = time.perf_counter() - start
    scores = {name: float(np.mean([validated[(name, r.variants[0])][1][0]
                                   for r in validation if r.name == name]))
              for name in candidates}
    best = max(scores, key=lambda name: (scores[name], name == AVERAGE))
    chance = {'runs': len(chance_runs), 'steps': chance_runs[0].steps,
              'distance_m': float(np.mean([from_scratch[(CHANCE, r.variants[0])][1][0]
                                           for r in chance_runs]))
              * robot_config(robot).metres_per_pulse}
    record = write_checkpoint(out / 'checkpoint.npz', robot, candidates[best], args, training,
                              scores, best, chance)
    (out / 'pretrain.json').write_text(json.dumps(record, indent=1) + '\n')
    from btac_ros.cli.robot_cli import CM_PER_PULSE
    print(f'btac pretrain: robot {label(robot)}, {args.learners} learners x {variants} '
          f'variants x {steps} steps, validated on {args.validation_runs} x '
          f'{args.validation_steps} steps, in {wall:.1f} s ({args.jobs} {args.executor} job(s))')
    for name, score in sorted(scores.items(), key=lambda kv: -kv[1]):
        print(f'  {name:9s} validation distance {score * CM_PER_PULSE:8.1f} cm per '
              f'{args.validation_steps} steps' + ('  <- written' if name == best else ''))
    print(f'  chance    {chance["distance_m"] * 100:8.1f} cm per {chance["steps"]} steps from '
          f'scratch, mean of {chance["runs"]} validation variants (the transfer check\'s)')
    print(f'wrote {out / "checkpoint.npz"} and {out / "pretrain.json"}')
    return 0


def write_checkpoint(path, robot, params, args, training, scores, best, chance):
    """Write the pretrained checkpoint (the learner node's format, step 0); return the record."""
    cfg = robot_config(robot)
    variants, steps = len(training[0].variants), training[0].steps
    record = {'robot': robot, 'learners': args.learners, 'variants': variants,
              'steps': steps, 'training_variants': [list(r.variants) for r in training],
              'validation_runs': args.validation_runs,
              'validation_steps': args.validation_steps, 'seed': args.seed,
              'validation_pulses': scores, 'written': best, pretrained.CHANCE: chance,
              'summary': f'btac pretrain: robot {label(robot)}, {args.learners} learners x '
                         f'{variants} variants x {steps} steps, {best}'}
    save_checkpoint(path, params=params, step=0,
                    rng_state=np.random.default_rng(args.seed).bit_generator.state,
                    config_hash=cfg.learner_hash(),
                    extra={pretrained.LAYOUT: json.dumps(cfg.layout()),
                           pretrained.PRETRAINED: json.dumps(record),
                           'distance_units': np.float64(0.0)},
                    live={k: getattr(cfg, k) for k in LIVE_PARAMS})
    return record
