"""The puddle-world sweep on the numba kernels: seeds, tasks, threads, learning curves.

A sweep runs every (algorithm, m, run) of the paper's sec. 4 experiment. Run r
of algorithm A with m actions gets its own ``SeedSequence(seed, spawn_key=(A, m,
r))``: the kernel's generator state comes from it, and so does the leaf
permutation of ``btac-random``. Runs are therefore independent of one another,
of the task split and of ``jobs``: the same seed gives the same costs, bit for
bit, with 1 or 8 threads. Tasks are chunks of runs of one (algorithm, m); the
kernels release the GIL, so threads run them in parallel. The learners' values come from
``PuddleSettings`` (sec. 4) through ``SweepSettings``.
"""
from concurrent.futures import as_completed, ThreadPoolExecutor
from dataclasses import dataclass
import math

import numpy as np

from btac_ros.core.settings import PuddleSettings, setting
from btac_ros.core.tile_coding import TileCoder
from btac_ros.core.tree_policy import ordered_tree, random_tree
from btac_ros.puddle import ALGORITHMS, kernels, traces
from btac_ros.puddle.env import MAX_EPISODE_STEPS

_ALGORITHM_KEY = {name: i for i, name in enumerate(ALGORITHMS)}


@dataclass(frozen=True)
class SweepSettings(PuddleSettings):
    """The learners' values (``PuddleSettings``, sec. 4) and the kernels' episode cap and pruning.

    The deferred traces need 0 < gamma * lambda <= 1 (they divide by c = gamma * lambda).
    """

    max_steps: int = setting(MAX_EPISODE_STEPS, 'episode step cap (truncation); the paper '
                                                'runs every trial to the goal')
    prune: float = setting(traces.DEFAULT_PRUNE, 'drop decayed traces below this at a fold '
                                                 '(0 keeps all)')

    def __post_init__(self):
        for name in ('gamma', 'lambda_v', 'lambda_pi', 'sarsa_lambda'):
            v = getattr(self, name)
            if not 0.0 < v <= 1.0:
                raise ValueError(f'{name} must be in (0, 1] for the fast kernels, got {v!r}')
        if not 0.0 < self.gamma * min(self.lambda_v, self.lambda_pi, self.sarsa_lambda):
            raise ValueError('gamma * lambda must be > 0 for the deferred traces')
        for name in ('alpha_v', 'alpha_pi', 'q_alpha', 'sarsa_alpha', 'prune'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f'{name} must be a finite number >= 0, got {v!r}')
        for name in ('q_epsilon', 'sarsa_epsilon'):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f'{name} must be in [0, 1], got {v!r}')
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int) \
                or self.max_steps < 1:
            raise ValueError(f'max_steps must be a positive integer, got {self.max_steps!r}')


PAPER_SWEEP = SweepSettings()
"""``PAPER_PUDDLE``'s values with the default step cap and pruning."""


_CODER = TileCoder()
_TILES = kernels.tiles_of(_CODER)
N_FEATURES = _CODER.n_features


def check_algorithm(name):
    """Return ``name`` if it is one of ``ALGORITHMS``, else raise ValueError."""
    if name not in _ALGORITHM_KEY:
        raise ValueError(f'unknown algorithm {name!r}; choose from {", ".join(ALGORITHMS)}')
    return name


def run_seed_sequence(seed, algorithm, m, run):
    """Return the SeedSequence of one run: entropy ``seed``, key (algorithm, m, run)."""
    return np.random.SeedSequence(int(seed), spawn_key=(_ALGORITHM_KEY[algorithm], int(m),
                                                        int(run)))


def actor_critic_rates(settings):
    """Return the kernels' ``ActorCriticRates`` of ``settings``."""
    return kernels.ActorCriticRates(settings.gamma, settings.alpha_v, settings.alpha_pi,
                                    settings.lambda_v, settings.lambda_pi)


def run_one(algorithm, m, run, n_trials, seed, settings=PAPER_SWEEP):
    """Run one learning run; return (costs float64[n_trials], env steps, parameters dict)."""
    check_algorithm(algorithm)
    ss = run_seed_sequence(seed, algorithm, m, run)
    draws = kernels.new_draws(np.uint64(ss.generate_state(1, np.uint64)[0]))
    costs = np.zeros(n_trials)
    s = settings
    if algorithm in ('btac', 'btac-random'):
        if algorithm == 'btac-random':
            children = random_tree(m, np.random.default_rng(ss.spawn(1)[0])).children
        else:
            children = ordered_tree(m).children
        w = np.zeros(N_FEATURES)
        theta = np.zeros((m - 1) * N_FEATURES)
        steps = kernels.run_btac(np.ascontiguousarray(children, dtype=np.int64),
                                 actor_critic_rates(s), s.max_steps, s.prune, _TILES, draws,
                                 w, theta, costs)
        params = {'w': w, 'theta': theta.reshape(m - 1, N_FEATURES)}
    elif algorithm == 'flat':
        w = np.zeros(N_FEATURES)
        theta = np.zeros(m * N_FEATURES)
        steps = kernels.run_flat_ac(m, actor_critic_rates(s), s.max_steps, s.prune, _TILES,
                                    draws, w, theta, costs)
        params = {'w': w, 'theta': theta.reshape(N_FEATURES, m).T}
    elif algorithm == 'q':
        w = np.zeros(m * N_FEATURES)
        steps = kernels.run_q_learning(m, s.gamma, s.q_alpha, s.q_epsilon, s.max_steps, _TILES,
                                       draws, w, costs)
        params = {'w': w.reshape(N_FEATURES, m).T}
    else:
        w = np.zeros(m * N_FEATURES)
        steps = kernels.run_sarsa(m, s.gamma, s.sarsa_alpha, s.sarsa_epsilon, s.sarsa_lambda,
                                  s.max_steps, s.prune, _TILES, draws, w, costs)
        params = {'w': w.reshape(N_FEATURES, m).T}
    return costs, int(steps), params


def _run_chunk(algorithm, m, runs, n_trials, seed, settings):
    costs = np.empty((len(runs), n_trials))
    steps = 0
    for i, run in enumerate(runs):
        costs[i], n, _ = run_one(algorithm, m, run, n_trials, seed, settings)
        steps += n
    return algorithm, m, runs, costs, steps


@dataclass
class SweepResult:
    """Costs of every run: ``costs[(algorithm, m)]`` is float64[n_runs, n_trials]."""

    costs: dict
    steps: dict

    @property
    def total_steps(self):
        """Environment steps of the whole sweep."""
        return sum(self.steps.values())


def run_sweep(algorithms, actions, n_runs, n_trials, seed, jobs=1, settings=PAPER_SWEEP,
              chunk=5, progress=None):
    """Run every (algorithm, m, run); return a ``SweepResult``.

    ``progress(n_runs_done)`` is called after each finished chunk of runs.
    The result does not depend on ``jobs`` or ``chunk``.
    """
    for name in algorithms:
        check_algorithm(name)
    for m in actions:
        if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 2:
            raise ValueError(f'number of actions must be an integer >= 2, got {m!r}')
    costs = {(a, int(m)): np.empty((n_runs, n_trials)) for a in algorithms for m in actions}
    steps = dict.fromkeys(costs, 0)
    tasks = []
    for a in algorithms:
        for m in actions:
            for start in range(0, n_runs, chunk):
                tasks.append((a, int(m), range(start, min(n_runs, start + chunk))))
    # Costly tasks first (flat, q and sarsa at large m) for a balanced finish.
    tasks.sort(key=lambda t: -(t[1] if t[0] in ('flat', 'q', 'sarsa') else math.log2(t[1])))

    def collect(result):
        a, m, runs, c, n = result
        costs[(a, m)][runs.start:runs.stop] = c
        steps[(a, m)] += n
        if progress is not None:
            progress(len(runs))

    if jobs <= 1:
        for task in tasks:
            collect(_run_chunk(*task, n_trials, seed, settings))
    else:
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            futures = [pool.submit(_run_chunk, *task, n_trials, seed, settings)
                       for task in tasks]
            for future in as_completed(futures):
                collect(future.result())
    return SweepResult(costs, steps)


def learning_curves(costs):
    """Return (mean, standard error) over runs for every trial of costs[n_runs, n_trials]."""
    mean = costs.mean(axis=0)
    if costs.shape[0] < 2:
        return mean, np.zeros_like(mean)
    return mean, costs.std(axis=0, ddof=1) / math.sqrt(costs.shape[0])
