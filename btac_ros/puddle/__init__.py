"""The puddle-world experiment of the paper (sec. 4) on the learners of ``btac_ros.core``.

* ``env``: the puddle world (Fig. 1, sec. 2.2) as a Gymnasium env, registered on import;
* ``dp``: the optimal floor of the learning curves (value iteration);
* ``kernels``: numba kernels, one compiled learning run each (BTAC, flat actor-critic,
  Q-learning, SARSA(lambda)); ``traces``: their deferred eligibility traces;
* ``sweep``: seeds, tasks and threads of the sweep over (algorithm, m, run);
* ``jit_cache``: numba's on-disk cache keyed on every source a kernel depends on.

Importing this package loads neither numba nor Gymnasium.
"""

ALGORITHMS = ('btac', 'btac-random', 'flat', 'q', 'sarsa')
"""Algorithm names, in the order of the paper's figures (7, 10, 8, 11, 12)."""
