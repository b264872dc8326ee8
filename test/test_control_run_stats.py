"""Run statistics: latency, command-to-command interval, rate, CPU, per-joint range."""
import numpy as np

from btac_ros.control.run_stats import CPU_EVERY, percentiles_ms, RunStats


class FakeTime:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_intervals_latency_and_rate():
    wall, cpu = FakeTime(), FakeTime()
    stats = RunStats(3, clock=wall, cpu=cpu)
    for k in range(11):
        wall.t = 0.2 * k + (0.004 if k == 5 else 0.0)
        cpu.t = 0.001 * k
        stats.command(wall.t - 0.0005, wall.t, np.array([k, -k, 0.5]))
        if k:
            stats.learning_step(wall.t)
    out = stats.summary()
    assert out['interval_ms']['n'] == 10
    assert abs(out['interval_ms']['p50'] - 200.0) < 1e-6
    assert abs(out['interval_ms']['max'] - 204.0) < 1e-6
    assert abs(out['latency_ms']['p50'] - 0.5) < 1e-9 and out['latency_ms']['n'] == 11
    assert abs(out['stepping_s'] - 1.8) < 1e-9 and abs(out['steps_per_s'] - 9 / 1.8) < 1e-9
    assert out['cpu_steps'] == 0 and out['cpu_stepping_s'] == 0.0  # read every CPU_EVERY
    assert out['command_min'] == [0.0, -10.0, 0.5] and out['command_max'] == [10.0, 0.0, 0.5]


def test_cpu_is_read_every_cpu_every_steps():
    cpu = FakeTime()
    stats = RunStats(1, clock=FakeTime(), cpu=cpu)
    for k in range(3 * CPU_EVERY + 5):
        cpu.t = 0.001 * k
        stats.learning_step(0.0)
    out = stats.summary()
    assert out['cpu_steps'] == 3 * CPU_EVERY
    assert abs(out['cpu_stepping_s'] - 0.001 * 3 * CPU_EVERY) < 1e-12


def test_empty_run():
    out = RunStats(1).summary()
    assert out['steps_per_s'] is None and out['interval_ms']['n'] == 0
    assert percentiles_ms([]) == {'p50': None, 'p99': None, 'max': None, 'n': 0}
    assert percentiles_ms([0.001, 0.003])['max'] == 3.0
