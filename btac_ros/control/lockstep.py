"""The lockstep protocol between the learner and the simulator, as plain state machines.

One simulator step = one observation: a JointState stamped with the simulated time, then
the wheel encoder count (and /clock). Each command answers one observation.

* Tag. In lockstep the learner labels the command's first layout dimension
  ``lockstep:<stamp in ns>`` with the stamp of the observation it answers. A
  forward_command_controller ignores the layout, so the same command still drives a
  ros2_control robot.
* Idempotent advance (:class:`CommandGate`, simulator side). A tagged command advances the
  simulation only if its tag is the stamp of the latest published observation; any other
  tag (a re-sent or duplicated command) is ignored and the latest observation is published
  again. So the simulator can never advance twice for one command. Untagged commands
  (another publisher) always advance.
* Pairing (:class:`ObservationPairer`, learner side). The simulator's joint state carries
  the encoder count of the same instant as one more joint, ``WHEEL_JOINT`` (position = the
  count, a whole number; the driver contract ignores extra joints), so a stamped message
  holds the whole observation. After sending command k the learner waits for a joint state
  with a newer stamp and steps on it. Pairing the Int32 ``wheel_encoder`` message instead
  is not safe: messages of two topics can be handed to the learner in another order than
  they were published (seen with lost frames between two hosts, when a re-publication of
  observation k-1 and observation k arrive together), and a late encoder message of k-1
  would be taken for k's. A joint state without ``WHEEL_JOINT`` (another lockstep
  peer) is paired with the next encoder message received after it. A joint state with the
  stamp already answered is a duplicate (or the simulator's re-publication: the command
  was lost). An older stamp means the simulator was reset or restarted: that observation
  starts a fresh transition (no TD update across it).
* Lost messages. If nothing arrives within ``resend_timeout`` the learner re-sends the
  last command (same tag); the gate makes that safe. While idle the simulator re-publishes
  its latest observation every ``idle_republish`` s, so a late learner can start.
"""

import math

from btac_ros.control.contract import WHEEL_ENCODER

TAG_PREFIX = 'lockstep:'
WHEEL_JOINT = WHEEL_ENCODER.name  # the lockstep joint state's encoder count (module doc)


def make_tag(stamp_ns):
    """Return the layout label of a command answering the observation stamped ``stamp_ns``."""
    return f'{TAG_PREFIX}{int(stamp_ns)}'


def parse_tag(label):
    """Return the stamp (ns) in a command's layout label, or None for an untagged command."""
    if not label.startswith(TAG_PREFIX):
        return None
    try:
        return int(label[len(TAG_PREFIX):])
    except ValueError:
        return None


def split_wheel_count(names, positions):
    """Return (names, positions, count) of a lockstep joint state, ``WHEEL_JOINT`` taken out.

    ``count`` is None when the message has no ``WHEEL_JOINT`` (or names and positions differ
    in length: left to the joint checks); ValueError when its value is not a whole number.
    """
    if WHEEL_JOINT not in names or len(names) != len(positions):
        return names, positions, None
    names, positions = list(names), list(positions)
    value = positions.pop(names.index(WHEEL_JOINT))
    names.remove(WHEEL_JOINT)
    if not (math.isfinite(value) and value == int(value)):
        raise ValueError(f'{WHEEL_JOINT} is not a whole number: {value!r}')
    return names, positions, int(value)


def stamp_ns(sec, nanosec):
    """Return a builtin_interfaces/Time as integer nanoseconds."""
    return int(sec) * 1_000_000_000 + int(nanosec)


class CommandGate:
    """Simulator side: decide whether a command advances the simulation."""

    ADVANCE, IGNORE = 'advance', 'ignore'

    def __init__(self):
        self.published_ns = None
        self.ignored = 0

    def published(self, stamp):
        """Record that the observation stamped ``stamp`` (ns) was published."""
        self.published_ns = stamp

    def decide(self, tag):
        """Return ADVANCE or IGNORE for a command with ``tag`` (stamp ns or None)."""
        if tag is None or tag == self.published_ns:
            if tag is not None:
                self.published_ns = None  # answered: the same tag again is a duplicate
            return self.ADVANCE
        self.ignored += 1
        return self.IGNORE


class ObservationPairer:
    """Learner side: pair a newer joint state with the encoder reading that follows it."""

    NEW, DUPLICATE, BACKWARDS = 'new', 'duplicate', 'backwards'

    def __init__(self):
        self.answered_ns = None
        self._joint = None
        self._count = None
        self._early = None  # a stamped reading (stamp, value) that came before its joint state
        self._encoder_fresh = False
        self.duplicates = 0
        self.backwards = 0

    def on_joint_state(self, stamp, angles, count=None):
        """Record a joint state stamped ``stamp`` (ns); return NEW, DUPLICATE or BACKWARDS.

        ``count``: the encoder count the message carries (``WHEEL_JOINT``), which completes
        the pair; None: the next encoder message does.
        """
        if self.answered_ns is not None and stamp == self.answered_ns:
            self.duplicates += 1
            return self.DUPLICATE
        if self._joint is not None and stamp == self._joint[0]:
            self.duplicates += 1
            return self.DUPLICATE
        kind = self.NEW
        if self.answered_ns is not None and stamp < self.answered_ns:
            self.backwards += 1
            kind = self.BACKWARDS
        if count is None and self._early is not None and self._early[0] == stamp:
            count = self._early[1]  # its stamped reading came first
        self._joint = (stamp, angles, kind, count)
        self._encoder_fresh = False
        return kind

    def on_encoder(self, count, stamp=None):
        """Record an encoder reading; it completes a pair only after a new joint state.

        ``stamp``: a stamped reading (a pose) completes only the joint state of its stamp.
        """
        if stamp is not None and (self._joint is None or self._joint[0] != stamp):
            self._early = (stamp, count)  # it may come before its joint state
            return
        self._count = count
        self._encoder_fresh = self._joint is not None

    def pop_unpaired(self):
        """Return the waiting joint state as (stamp, angles, None, restarted), or None.

        For a reading that never comes (a camera frame without the marker): the observation
        is answered without it.
        """
        if self._joint is None:
            return None
        stamp, angles, kind, _ = self._joint
        self._joint = None
        self._encoder_fresh = False
        self.answered_ns = stamp
        return stamp, angles, None, kind == self.BACKWARDS

    def pop(self):
        """Return (stamp, angles, count, restarted) once a pair is complete, else None."""
        if self._joint is None:
            return None
        stamp, angles, kind, count = self._joint
        if count is None:
            if not self._encoder_fresh:
                return None
            count = self._count
        self._joint = None
        self._encoder_fresh = False
        self.answered_ns = stamp
        return stamp, angles, count, kind == self.BACKWARDS


class PeerCheck:
    """Learner side: tell a lockstep peer from a driver that publishes on its own clock.

    The lockstep simulator puts ``WHEEL_JOINT`` in every joint state and advances one
    control period per command. A driver (``servo_driver``, a ros2_control robot) publishes
    at its own rate, without the count: a learner in lockstep would step on every message.
    ``observation(stamp, counted)`` takes each new observation's stamp (ns) and whether it
    carried the count; it returns the one-line reason to stop once ``close_limit`` new
    observations in a row without the count came less than half a control period apart
    (stamp time), else None. A peer that sends the count is never refused.
    """

    def __init__(self, period_ns, close_limit=2):
        self.period_ns = int(period_ns)
        self.close_limit = close_limit
        self.lockstep = False  # seen the count: the lockstep simulator
        self.close = 0
        self.last = None

    def observation(self, stamp, counted):
        """Record a new observation; return the reason to stop, or None."""
        if counted:
            self.lockstep = True
        last, self.last = self.last, stamp
        if self.lockstep or last is None:
            return None
        gap = stamp - last
        self.close = self.close + 1 if 0 < gap < self.period_ns / 2 else 0
        if self.close < self.close_limit:
            return None
        return (f'mode is lockstep, but the joint states come every {gap / 1e9:.3f} s without '
                f"the lockstep count (a joint named '{WHEEL_JOINT}'): lockstep is for the "
                'btac_ros simulator; '
                'a driver needs mode: realtime (-p mode:=realtime, or --params-file '
                'config/real_robot.yaml)')
