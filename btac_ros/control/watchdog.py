"""Staleness of the sensor streams (joint states and the progress): WAITING -> OK <-> STALE."""
from btac_ros.control.contract import SENSOR_TOPICS

STREAMS = tuple(t.name for t in SENSOR_TOPICS)

WAITING, OK, STALE = 'WAITING', 'OK', 'STALE'


class Watchdog:
    """State of the sensor feeds on a monotonic clock (s): joint states and the progress.

    ``feed(stream, now)`` records a message; ``check(now)`` returns the state: WAITING until
    every stream has been seen, STALE when one is older than ``timeout``, else OK.
    ``streams``: the joint states and the encoder by default; odometry or a pose instead of
    the encoder when the reward comes from them.
    ``check`` also reports whether the state just changed, so the caller can act on the
    edge (stop learning on OK -> STALE, start a fresh transition on STALE -> OK).
    """

    def __init__(self, timeout, streams=STREAMS):
        if not timeout > 0:
            raise ValueError(f'timeout must be > 0, got {timeout!r}')
        self.timeout = float(timeout)
        self.last = dict.fromkeys(streams)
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
