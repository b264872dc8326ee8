"""Run statistics of the learner: latency, command-to-command interval, rate, CPU, ages.

All times are wall-clock (``time.monotonic``) seconds except the process CPU time, which is
read every ``CPU_EVERY`` learning steps only (the call is a system call); the summary gives
milliseconds for percentiles. The command-to-command interval is taken between consecutive
step commands (holds excluded): in real time it is the period plus the jitter.
"""
import array
import time

import numpy as np

CPU_EVERY = 64


def percentiles_ms(values_s):
    """Return {'p50', 'p99', 'max', 'n'} of ``values_s`` (s) in ms (None when empty)."""
    a = np.frombuffer(values_s, dtype=np.float64) if isinstance(values_s, array.array) \
        else np.asarray(values_s, dtype=np.float64)
    if a.size == 0:
        return {'p50': None, 'p99': None, 'max': None, 'n': 0}
    ms = a * 1e3
    p50, p99 = np.percentile(ms, (50, 99))
    return {'p50': float(p50), 'p99': float(p99), 'max': float(ms.max()), 'n': int(a.size)}


class RunStats:
    """Per-step figures of one run and the command range per joint (N joints)."""

    def __init__(self, n_joints, clock=time.monotonic, cpu=time.process_time):
        self._clock, self._cpu = clock, cpu
        self.started = clock()
        self.latency = array.array('d')  # trigger to command publish, s
        self.interval = array.array('d')  # command to command, s
        self.age = array.array('d')  # step time - observation stamp, s (realtime)
        self.cmd_min = np.full(n_joints, np.inf)
        self.cmd_max = np.full(n_joints, -np.inf)
        self.last_command_at = None
        self.first_step = None  # (wall s, cpu s) of the first learning step
        self.last_step_at = None
        self.cpu_mark = None  # (learning steps after the first, cpu s)
        self.learning_steps = 0

    def command(self, t0, now, command):
        """Record a step command published at ``now`` for a trigger at ``t0``."""
        self.latency.append(now - t0)
        if self.last_command_at is not None:
            self.interval.append(now - self.last_command_at)
        self.last_command_at = now
        np.minimum(self.cmd_min, command, out=self.cmd_min)
        np.maximum(self.cmd_max, command, out=self.cmd_max)

    def observation_age(self, age_s):
        """Record the age of the observation a step used."""
        self.age.append(age_s)

    def learning_step(self, now):
        """Record a learning step (one with a TD update) at ``now``."""
        n = self.learning_steps
        if n == 0:
            self.first_step = (now, self._cpu())
        elif n % CPU_EVERY == 0:
            self.cpu_mark = (n, self._cpu())
        self.last_step_at = now
        self.learning_steps = n + 1

    def interval_ms(self):
        """Return the command-to-command interval percentiles (ms)."""
        return percentiles_ms(self.interval)

    def summary(self):
        """Return the figures as a plain dict (times in s, percentiles in ms)."""
        span = cpu = 0.0
        cpu_steps = 0
        if self.first_step is not None:
            span = self.last_step_at - self.first_step[0]
        if self.cpu_mark is not None:
            cpu_steps, cpu = self.cpu_mark[0], self.cpu_mark[1] - self.first_step[1]
        lat = percentiles_ms(self.latency)
        if lat['n']:
            lat['p90'] = float(np.percentile(np.frombuffer(self.latency) * 1e3, 90))
        return {'wall_s': self._clock() - self.started, 'stepping_s': span,
                'cpu_stepping_s': cpu, 'cpu_steps': cpu_steps,
                'steps_per_s': (self.learning_steps - 1) / span if span > 0 else None,
                'latency_ms': lat, 'interval_ms': self.interval_ms(),
                'observation_age_ms': percentiles_ms(self.age),
                'command_min': self.cmd_min.tolist(), 'command_max': self.cmd_max.tolist()}


class StepCpu:
    """The process CPU time spent over a run's steps after the first, read every few steps.

    Reading the CPU clock is a system call: :meth:`step` reads it once every ``every``
    steps (and at the first), so :meth:`line` covers the steps up to the last reading.
    """

    def __init__(self, every=64, cpu=time.process_time):
        self.every, self.cpu = int(every), cpu
        self.steps = 0
        self._first = self._last = None
        self._counted = 0

    def step(self):
        """Count one step."""
        self.steps += 1
        if self.steps % self.every == 1:
            now = self.cpu()
            if self.steps == 1:
                self._first = now
            self._last, self._counted = now, self.steps - 1

    def line(self, what='commands'):
        """Return the closing line, or None before ``every`` steps."""
        if self.steps <= self.every:
            return None
        return (f'stepped {self.steps} {what}; CPU over {self._counted} steps after the '
                f'first: {self._last - self._first:.3f} s')
