"""The DP floor: value iteration agrees with Monte-Carlo rollouts of its own greedy policy."""
import numpy as np
import pytest

from btac_ros.puddle import dp


@pytest.fixture(scope='module')
def coarse():
    return {m: dp.PuddleSolution(m, n=41) for m in (4, 16)}


def test_dp_value_matches_greedy_rollout(coarse):
    for m, sol in coarse.items():
        costs = sol.rollout(n_episodes=1500, seed=m)
        mc = costs.mean()
        se = costs.std(ddof=1) / np.sqrt(costs.size)
        # Coarse grid: a few percent of bias is allowed, plus sampling noise.
        assert abs(mc - sol.floor) < 0.05 * sol.floor + 3 * se, (m, sol.floor, mc, se)
        assert sol.residual < 1e-6


def test_floor_is_plausible_and_decreases_with_more_directions(coarse):
    # Straight-line distance from a uniform start to the goal needs >= ~12 steps
    # of 0.05 on average; axis-only moves (m = 4) cost more than 16 directions.
    assert 12.0 < coarse[16].floor < coarse[4].floor < 40.0


def test_q_values_see_the_puddle(coarse):
    sol = coarse[4]
    # Just left of the vertical puddle's axis: moving right (a = 0) goes deeper in.
    q = sol.q_values(0.33, 0.6)
    assert q[0] > q[2] + 5.0


def test_cache_round_trip(tmp_path, monkeypatch):
    calls = []
    real = dp.PuddleSolution

    def counting(m, n):
        calls.append(m)
        return real(m, n)

    monkeypatch.setattr(dp, 'PuddleSolution', counting)
    first = dp.optimal_costs([4, 6], n=21, cache_dir=tmp_path)
    second = dp.optimal_costs([6, 4], n=21, cache_dir=tmp_path)
    assert calls == [4, 6]
    assert first == pytest.approx(second, rel=1e-6)
    csv_file, = tmp_path.glob('puddle_optimum_n21_*.csv')
    assert dp.SOURCE_STAMP.hex()[:16] in csv_file.name
    assert csv_file.read_text().startswith('actions,optimal_cost')


def test_bad_arguments():
    with pytest.raises(ValueError, match='number of actions'):
        dp.PuddleSolution(1)
    with pytest.raises(ValueError, match='grid size'):
        dp.PuddleSolution(4, n=5)
