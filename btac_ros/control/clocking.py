"""One learning step per control period, on any clock: the period index and sample-and-hold.

The learner's clock is ROS time in integer nanoseconds: the wall clock, or the simulated time
of ``/clock`` (``use_sim_time``). Control period k covers [k P, (k + 1) P), aligned to
multiples of P, so a driver and the learner agree on the periods without talking.

* :class:`PeriodClock` says when a period is due: at the first event (a wall-clock tick, a
  ``/clock`` message, a sensor message) whose time lies in a period not stepped yet. A period
  is marked done only when a step (or a hold) really happened, so a simulator that stops its
  clock at the boundary until a command arrives is answered as soon as the data is there; no
  period is ever stepped twice, and a late event steps the current period, never a past one.
* :class:`SimClock` merges the time hints (``/clock``, sensor stamps) into one sim time that
  never goes back, except when ``/clock`` itself goes back (a simulator reset).
* :class:`SampleHold` keeps the last few joint states by stamp and the encoder readings
  (tagged with the stamp of the joint state received before them, the order drivers publish
  in). The observation of a step at time t is the newest joint state stamped <= t (never one
  from the future) with the newest encoder reading tagged at or before it; its age t - stamp
  is returned. Older than one period means a gap: the step starts a fresh transition.
"""
import collections

NS = 1_000_000_000


def seconds_to_ns(seconds):
    """Return ``seconds`` as integer nanoseconds."""
    return int(round(seconds * NS))


class PeriodClock:
    """Which control period is due at ROS time ``t`` (ns); each one is stepped at most once."""

    def __init__(self, period_s):
        if not period_s > 0:
            raise ValueError(f'period must be > 0, got {period_s!r}')
        self.period_ns = seconds_to_ns(period_s)
        self.last = None  # index of the last period done
        self.done_periods = 0
        self.missed = 0  # periods that passed with no step (time jumped over them, a stall)
        self.restarts = 0  # time went back (a simulator reset)

    def index(self, t_ns):
        """Return the period index k = floor(t / P)."""
        return t_ns // self.period_ns

    def due(self, t_ns):
        """Return the index of the period of ``t_ns`` if it has not been done, else None.

        Time going back to an earlier period (a simulator reset) starts the count afresh.
        """
        k = t_ns // self.period_ns
        if self.last is None or k > self.last:
            return k
        if k < self.last:
            self.restarts += 1
            self.last = None
            return k
        return None

    def done(self, k):
        """Mark period ``k`` as done (stepped or held)."""
        if self.last is not None and k > self.last + 1:
            self.missed += k - self.last - 1
        self.last = k
        self.done_periods += 1


class SimClock:
    """Sim time from two kinds of hint, ``/clock`` messages and sensor stamps; never back.

    The hints come through different topics, so either may lag the other: the time is the
    newest of them. Only the ``/clock`` stream itself (in order) can say that the simulator
    was reset: a ``/clock`` earlier than the previous one starts the time again from it.
    """

    def __init__(self):
        self.now = None
        self.last_clock = None
        self.resets = 0

    def clock(self, t_ns):
        """Take a ``/clock`` time; return the current sim time (ns)."""
        if self.last_clock is not None and t_ns < self.last_clock:
            self.resets += 1
            self.now = t_ns
        elif self.now is None or t_ns > self.now:
            self.now = t_ns
        self.last_clock = t_ns
        return self.now

    def stamp(self, t_ns):
        """Take a sensor stamp (it only ever moves the time on); return the sim time (ns)."""
        if self.now is None or t_ns > self.now:
            self.now = t_ns
        return self.now


class SampleHold:
    """The latest sensor data by stamp; :meth:`sample` picks the observation of a step."""

    NEW, DUPLICATE, BACKWARDS = 'new', 'duplicate', 'backwards'

    def __init__(self, depth=32):
        self._joints = collections.deque(maxlen=depth)  # (stamp, angles), stamps ascending
        self._counts = collections.deque(maxlen=depth)  # (tag stamp or None, count)

    def joint_state(self, stamp, angles):
        """Record a joint state stamped ``stamp`` (ns); return NEW, DUPLICATE or BACKWARDS.

        An older stamp than the newest kept means time went back (a reset): the kept data is
        dropped and this message starts anew.
        """
        kind = self.NEW
        if self._joints:
            newest = self._joints[-1][0]
            if stamp == newest:
                return self.DUPLICATE
            if stamp < newest:
                self._joints.clear()
                self._counts.clear()
                kind = self.BACKWARDS
        self._joints.append((stamp, angles))
        return kind

    def encoder(self, count):
        """Record an encoder reading, tagged with the newest joint state's stamp."""
        tag = self._joints[-1][0] if self._joints else None
        self._counts.append((tag, count))

    @property
    def newest_stamp(self):
        """Return the newest joint state's stamp (ns), or None."""
        return self._joints[-1][0] if self._joints else None

    def sample(self, t_ns):
        """Return (stamp, angles, count, age_ns) of the observation at time ``t_ns``, or None.

        None when no joint state is stamped <= ``t_ns`` or no encoder reading goes with it.
        """
        joint = None
        for item in reversed(self._joints):
            if item[0] <= t_ns:
                joint = item
                break
        if joint is None:
            return None
        stamp = joint[0]
        for tag, count in reversed(self._counts):
            if tag is None or tag <= stamp:
                return stamp, joint[1], count, t_ns - stamp
        return None


class Pacer:
    """Physics at the wall clock's rate: how many physics steps are due now.

    After a stall it catches up at most one second of physics (``rate`` steps) at once.
    """

    def __init__(self, rate, clock=None):
        import time
        self.rate, self.clock = float(rate), clock or time.monotonic
        self.restart()

    def restart(self):
        """Count from now (a reset): no step is due."""
        self._t0, self._done = self.clock(), 0

    def due(self):
        """Return the physics steps to run now (0 when none is due)."""
        due = int((self.clock() - self._t0) * self.rate)
        n = due - self._done
        if n <= 0:
            return 0
        self._done = due
        return min(n, int(self.rate))
