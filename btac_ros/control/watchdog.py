"""Staleness of the two sensor streams: WAITING -> OK <-> STALE."""
from btac_ros.control.contract import SENSOR_TOPICS

WAITING, OK, STALE = 'WAITING', 'OK', 'STALE'


class Watchdog:
    """State of the joint-state and encoder feeds on a monotonic clock (s).

    ``feed(stream, now)`` records a message; ``check(now)`` returns the state: WAITING until
    both streams have been seen, STALE when either is older than ``timeout``, else OK.
    ``check`` also reports whether the state just changed, so the caller can act on the
    edge (stop learning on OK -> STALE, start a fresh transition on STALE -> OK).
    """

    STREAMS = tuple(t.name for t in SENSOR_TOPICS)

    def __init__(self, timeout):
        if not timeout > 0:
            raise ValueError(f'timeout must be > 0, got {timeout!r}')
        self.timeout = float(timeout)
        self.last = dict.fromkeys(self.STREAMS)
        self.state = WAITING
        self.stale_events = 0

    def feed(self, stream, now):
        """Record a message of ``stream`` at time ``now``."""
        self.last[stream] = now

    def stale_streams(self, now):
        """Return the streams older than the timeout (or never seen)."""
        return [s for s, t in self.last.items() if t is None or now - t > self.timeout]

    def check(self, now):
        """Return (state, changed) at time ``now``."""
        old = self.state
        stale = self.stale_streams(now)
        if old == WAITING and stale:
            new = WAITING
        else:
            new = STALE if stale else OK
        if new == STALE and old != STALE:
            self.stale_events += 1
        self.state = new
        return new, new != old
