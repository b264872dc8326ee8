"""The puddle sweep driver: golden costs and parameters, seeding, settings."""
import dataclasses
import hashlib

import numpy as np
import pytest

from btac_ros.core.settings import PAPER_PUDDLE, PuddleSettings
from btac_ros.puddle import sweep
from btac_ros.puddle.env import MAX_EPISODE_STEPS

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


def test_prune_does_not_change_costs():
    a = sweep.run_one('btac', 16, 0, 30, 3)
    b = sweep.run_one('btac', 16, 0, 30, 3, sweep.SweepSettings(prune=0.0))
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_allclose(a[2]['theta'], b[2]['theta'], rtol=1e-12, atol=1e-15)


def test_runs_are_seeded_and_distinct():
    a = sweep.run_one('sarsa', 8, 0, 5, 11)
    b = sweep.run_one('sarsa', 8, 0, 5, 11)
    c = sweep.run_one('sarsa', 8, 1, 5, 11)
    np.testing.assert_array_equal(a[0], b[0])
    assert not np.array_equal(a[0], c[0])


def test_sweep_is_independent_of_jobs_and_chunks():
    one = sweep.run_sweep(['btac', 'q'], [4, 8], 3, 3, 5, jobs=1, chunk=5)
    two = sweep.run_sweep(['btac', 'q'], [4, 8], 3, 3, 5, jobs=2, chunk=1)
    assert one.costs.keys() == two.costs.keys()
    for key in one.costs:
        np.testing.assert_array_equal(one.costs[key], two.costs[key])
    assert one.steps == two.steps and one.total_steps == sum(one.steps.values())


def test_settings_default_to_the_paper():
    for f in dataclasses.fields(PuddleSettings):
        assert getattr(sweep.PAPER_SWEEP, f.name) == getattr(PAPER_PUDDLE, f.name), f.name
    assert sweep.PAPER_SWEEP.max_steps == MAX_EPISODE_STEPS


@pytest.mark.parametrize('field, value', [
    ('gamma', 0.0), ('lambda_v', 1.5), ('alpha_pi', -0.1), ('q_epsilon', 2.0),
    ('max_steps', 0), ('max_steps', 2.5), ('prune', float('nan'))])
def test_bad_settings(field, value):
    with pytest.raises(ValueError, match=field):
        sweep.SweepSettings(**{field: value})


def test_bad_algorithm_and_actions():
    with pytest.raises(ValueError, match='unknown algorithm'):
        sweep.run_one('dqn', 4, 0, 1, 0)
    with pytest.raises(ValueError, match='number of actions'):
        sweep.run_sweep(['btac'], [1], 1, 1, 0)
