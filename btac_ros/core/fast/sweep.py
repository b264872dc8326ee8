"""The puddle-world sweep on the numba kernels: seeds, tasks, threads, learning curves.

A sweep runs every (algorithm, m, run) of the paper's sec. 4 experiment. Run r
of algorithm A with m actions gets its own ``SeedSequence(seed, spawn_key=(A, m,
r))``: the kernel's generator state comes from it, and so does the leaf
permutation of ``btac-random``. Runs are therefore independent of one another,
of the task split and of ``jobs``: the same seed gives the same costs, bit for
bit, with 1 or 8 threads. Tasks are chunks of runs of one (algorithm, m); the
kernels release the GIL, so threads run them in parallel.
"""
from concurrent.futures import as_completed, ThreadPoolExecutor
from dataclasses import dataclass
import math

import numpy as np

from btac_ros.core.envs.puddle_world import MAX_EPISODE_STEPS
from btac_ros.core.fast import kernels
from btac_ros.core.tile_coding import TileCoder
from btac_ros.core.tree_policy import ordered_tree, random_tree

ALGORITHMS = ('btac', 'btac-random', 'flat', 'q', 'sarsa')
"""Algorithm names, in the order of the paper's figures (7, 10, 8, 11, 12)."""
_ALGORITHM_KEY = {name: i for i, name in enumerate(ALGORITHMS)}
_EMPTY = np.empty(0)


@dataclass(frozen=True)
class Settings:
    """Learner parameters (the paper's sec. 4 values) and the episode cap."""

    gamma: float = 1.0
    alpha_v: float = 0.1
    alpha_pi: float = 0.01
    lambda_v: float = 0.9
    lambda_pi: float = 0.9
    q_alpha: float = 0.5
    q_epsilon: float = 0.1
    sarsa_alpha: float = 0.1
    sarsa_epsilon: float = 0.1
    sarsa_lambda: float = 0.9
    max_steps: int = MAX_EPISODE_STEPS
    prune: float = kernels.DEFAULT_PRUNE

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


_TILES = TileCoder()
_GRIDS = np.array(_TILES.grids, dtype=np.int64)
_OFFSETS = np.array(_TILES.offsets, dtype=np.int64)
_VALUES = np.array(_TILES.values, dtype=np.float64)
N_FEATURES = _TILES.n_features


def check_algorithm(name):
    """Return ``name`` if it is one of ``ALGORITHMS``, else raise ValueError."""
    if name not in _ALGORITHM_KEY:
        raise ValueError(f'unknown algorithm {name!r}; choose from {", ".join(ALGORITHMS)}')
    return name


def run_seed_sequence(seed, algorithm, m, run):
    """Return the SeedSequence of one run: entropy ``seed``, key (algorithm, m, run)."""
    return np.random.SeedSequence(int(seed), spawn_key=(_ALGORITHM_KEY[algorithm], int(m),
                                                        int(run)))


def run_one(algorithm, m, run, n_trials, seed, settings=Settings()):
    """Run one learning run; return (costs float64[n_trials], env steps, parameters dict)."""
    check_algorithm(algorithm)
    ss = run_seed_sequence(seed, algorithm, m, run)
    kernel_seed = np.uint64(ss.generate_state(1, np.uint64)[0])
    costs = np.zeros(n_trials)
    s = settings
    if algorithm in ('btac', 'btac-random', 'flat'):
        tree = algorithm != 'flat'
        if algorithm == 'btac-random':
            children = random_tree(m, np.random.default_rng(ss.spawn(1)[0])).children
        elif tree:
            children = ordered_tree(m).children
        else:
            children = np.zeros((1, 2), dtype=np.int64)
        rows = m - 1 if tree else m
        w = np.zeros(N_FEATURES)
        theta = np.zeros(rows * N_FEATURES)
        steps = kernels.run_actor_critic(
            tree, m, np.ascontiguousarray(children, dtype=np.int64), kernel_seed, n_trials,
            s.gamma, s.alpha_v, s.alpha_pi, s.lambda_v, s.lambda_pi, s.max_steps, s.prune,
            _GRIDS, _OFFSETS, _VALUES, w, theta, costs, _EMPTY, _EMPTY, _EMPTY)
        theta = theta.reshape(rows, N_FEATURES) if tree else theta.reshape(N_FEATURES, m).T
        params = {'w': w, 'theta': theta}
    elif algorithm == 'q':
        w = np.zeros(m * N_FEATURES)
        steps = kernels.run_q_learning(
            m, kernel_seed, n_trials, s.gamma, s.q_alpha, s.q_epsilon, s.max_steps,
            _GRIDS, _OFFSETS, _VALUES, w, costs, _EMPTY, _EMPTY, _EMPTY)
        params = {'w': w.reshape(N_FEATURES, m).T}
    else:
        w = np.zeros(m * N_FEATURES)
        steps = kernels.run_sarsa(
            m, kernel_seed, n_trials, s.gamma, s.sarsa_alpha, s.sarsa_epsilon, s.sarsa_lambda,
            s.max_steps, s.prune, _GRIDS, _OFFSETS, _VALUES, w, costs, _EMPTY, _EMPTY, _EMPTY)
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


def run_sweep(algorithms, actions, n_runs, n_trials, seed, jobs=1, settings=Settings(),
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
