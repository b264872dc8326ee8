"""The puddle sweep driver: golden costs and parameters, seeding, settings."""
import hashlib

import numpy as np

from btac_ros.core.fast import sweep

GOLDEN_RUNS_SHA256 = '01f0f950c4e0e9149354bf826b4c6c37be9001f52cea3c20dae2b4e0efb85120'
"""SHA-256 of the float64 bytes of costs, w and theta of run 1 (seed 7, 6 trials) of every
algorithm at m = 4, 7, 16, computed with the kernels as they landed: bit for bit."""


def test_runs_match_golden_hash():
    digest = hashlib.sha256()
    for algorithm in sweep.ALGORITHMS:
        for m in (4, 7, 16):
            costs, _, params = sweep.run_one(algorithm, m, 1, 6, 7)
            digest.update(np.ascontiguousarray(costs).tobytes())
            for name in sorted(params):
                digest.update(np.ascontiguousarray(params[name]).tobytes())
    assert digest.hexdigest() == GOLDEN_RUNS_SHA256
