"""A node's health as plain data: named event counters and a level, message and values.

Every node reports one :class:`Status` on /diagnostics once a second and on each change;
:mod:`btac_ros.ros.diagnostics` turns it into a DiagnosticArray.
"""
from dataclasses import dataclass
import time

LEVELS = ('OK', 'WARN', 'ERROR', 'STALE')


class Counters(dict):
    """Named event counters; :meth:`take_new` tells whether any grew since the last call."""

    def __init__(self, names):
        super().__init__(dict.fromkeys(names, 0))
        self._seen = 0

    def add(self, name, n=1):
        """Increase counter ``name`` by ``n``."""
        self[name] = self.get(name, 0) + n

    def take_new(self):
        """Return True when the total count grew since the last call."""
        total = sum(self.values())
        grew, self._seen = total > self._seen, total
        return grew


class Throttle:
    """At most one log line of each kind per ``period`` s (wall clock)."""

    def __init__(self, period, clock=time.monotonic):
        self.period, self.clock = float(period), clock
        self.last = {}

    def due(self, kind):
        """Return True (and start a new period) when a line of ``kind`` may be logged now."""
        now = self.clock()
        last = self.last.get(kind)
        if last is not None and now - last < self.period:
            return False
        self.last[kind] = now
        return True


@dataclass(frozen=True)
class Status:
    """One node's diagnostic status: ``level`` is one of LEVELS; ``values`` a plain dict."""

    level: str
    message: str
    values: dict

    def __post_init__(self):
        if self.level not in LEVELS:
            raise ValueError(f'level must be one of {LEVELS}, got {self.level!r}')
