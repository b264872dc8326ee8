"""The verdicts of ``btac check-driver``, ROS-free: what arrived, and whether it conforms.

The rclpy probe (:mod:`btac_ros.ros.check_driver_probe`) feeds :class:`JointStateStats` and
:class:`EncoderStats` with the messages it receives and turns them into :class:`Check` rows
with the functions here. Joint states are judged by :func:`btac_ros.control.inputs.
joint_angles`, the learner's own check, so a driver passes exactly when the learner would
use its messages. Everything follows the number of joints of :class:`DriverCheckConfig`.
"""
from dataclasses import asdict, dataclass
import json
import math

from btac_ros.control import inputs, progress
from btac_ros.control.encoder import wrap_difference

# Arrival jitter allowed on top of max_pulse_rate when judging an encoder jump, s.
JITTER_S = 0.1


@dataclass(frozen=True)
class DriverCheckConfig:
    """Validated options of one check-driver run (low/high are -inf/inf without limits)."""

    joints: tuple
    low: tuple
    high: tuple
    duration: float
    discovery_timeout: float
    min_rate: float
    namespace: str
    move: bool
    move_size: float
    move_timeout: float
    tolerance: float
    limit_margin: float
    encoder_bits: int
    max_pulse_rate: float
    progress_source: str = progress.WHEEL
    progress_topic: str = ''

    @property
    def has_limits(self):
        """Return True when a joint range is known (from --limits or the learner's file)."""
        return all(map(math.isfinite, self.low + self.high))

    def to_json(self):
        """Return the options as one JSON text (the probe's command line)."""
        return json.dumps(asdict(self))

    @classmethod
    def from_json(cls, text):
        """Return the options of :meth:`to_json`'s text."""
        values = json.loads(text)
        for name in ('joints', 'low', 'high'):
            values[name] = tuple(values[name])
        return cls(**values)


@dataclass(frozen=True)
class Check:
    """One row of the result table; ``ok`` is None for a skipped check."""

    name: str
    ok: object
    reason: str


def exit_status(checks):
    """Return 1 when any check failed, else 0."""
    return 1 if any(check.ok is False for check in checks) else 0


def move_targets(start, low, high, size):
    """Targets ``size`` rad (at most a quarter of the range) from ``start``, toward the middle.

    Each target is clipped into [low, high], so the command always stays inside the limits.
    """
    targets = []
    for s, lo, hi in zip(start, low, high):
        step = min(size, (hi - lo) / 4)
        direction = 1.0 if s <= (lo + hi) / 2 else -1.0
        targets.append(min(max(s + direction * step, lo), hi))
    return targets


def format_table(checks):
    """Render the checks as a fixed-width PASS/FAIL/SKIP table."""
    width = max(len('check'), *(len(c.name) for c in checks))
    lines = [f'{"check":<{width}}  result  reason']
    for c in checks:
        result = 'SKIP' if c.ok is None else ('PASS' if c.ok else 'FAIL')
        lines.append(f'{c.name:<{width}}  {result:<6}  {c.reason}')
    failed = sum(c.ok is False for c in checks)
    lines.append('driver conforms to the btac_ros contract' if not failed
                 else f'{failed} check(s) failed')
    return '\n'.join(lines)


class JointStateStats:
    """What the checks need to know about the joint_states stream."""

    def __init__(self, joints, low, high, margin):
        self.joints, self.low, self.high, self.margin = tuple(joints), low, high, margin
        self.stamps = []
        self.names_seen = set()
        self.missing = 0          # messages lacking a configured joint
        self.malformed = 0        # name/position of different lengths, or a name twice
        self.non_finite = {}      # joint -> messages with NaN/inf
        self.out_of_range = {}    # joint -> worst reading outside the range
        self.latest = None        # latest complete, finite positions in joint order

    def add(self, stamp, names, positions):
        """Take one JointState's names and positions, received at ``stamp``."""
        names, positions = list(names), list(positions)
        self.stamps.append(stamp)
        self.names_seen.update(names)
        _, problem = inputs.joint_angles(names, positions, self.joints, self.low, self.high,
                                         self.margin)
        if problem in (inputs.EMPTY, inputs.MISSING_JOINT):
            self.missing += 1
            return
        if problem in (inputs.WRONG_LENGTH, inputs.DUPLICATE_JOINT):
            self.malformed += 1
            return
        where = {n: i for i, n in enumerate(names)}
        values = [float(positions[where[j]]) for j in self.joints]
        if problem == inputs.NON_FINITE:
            for j, value in zip(self.joints, values):
                if not math.isfinite(value):
                    self.non_finite[j] = self.non_finite.get(j, 0) + 1
            return
        if problem == inputs.OUT_OF_LIMITS:
            for j, value, lo, hi in zip(self.joints, values, self.low, self.high):
                if value < lo - self.margin or value > hi + self.margin:
                    worst = self.out_of_range.get(j)
                    mid = (lo + hi) / 2
                    if worst is None or abs(value - mid) > abs(worst - mid):
                        self.out_of_range[j] = value
        self.latest = values


class EncoderStats:
    """What the checks need to know about the wheel_encoder stream."""

    def __init__(self, bits, max_pulse_rate):
        self.bits, self.max_pulse_rate = bits, max_pulse_rate
        self.stamps = []
        self.first = self.last = None
        self.total = 0            # sum of wrapped differences, pulses
        self.jumps = []           # (difference, dt) of impossible changes
        self.out_of_counter = []  # values that cannot come from a counter of that width

    def add(self, stamp, count):
        """Take one count received at ``stamp``."""
        if self.bits == 16 and not -(1 << 15) <= count < (1 << 16):
            self.out_of_counter.append(count)
        if self.last is not None:
            pulses = wrap_difference(count, self.last, self.bits)
            dt = stamp - self.stamps[-1]
            if abs(pulses) > self.max_pulse_rate * (dt + JITTER_S):
                self.jumps.append((pulses, dt))
            self.total += pulses
        else:
            self.first = count
        self.stamps.append(stamp)
        self.last = count


def rate_check(name, stamps, start, end, min_rate, hint=''):
    """Rate of the messages that arrived in the listening window [start, end].

    ``hint`` is added to the reason when the check fails.
    """
    window = [t for t in stamps if start <= t <= end]
    if not window:
        return Check(name, False, f'no messages in {end - start:.1f} s' + hint)
    rate = len(window) / (end - start)
    edges = [start, *window, end]
    gap = max(b - a for a, b in zip(edges, edges[1:]))
    ok = rate >= min_rate
    return Check(name, ok, f'{rate:.1f} Hz (min {min_rate:g} Hz), longest gap '
                           f'{gap * 1000:.0f} ms' + ('' if ok else hint))


def _joint_list(joints, limit=6):
    """Name the joints, shortened past ``limit`` (a 32-joint robot fits one row)."""
    if len(joints) <= limit:
        return ', '.join(joints)
    return f'{", ".join(joints[:limit - 1])}, ... ({len(joints)} joints)'


def joint_state_checks(stats, config):
    """Names, finiteness and range of the joint_states stream."""
    if not stats.stamps:
        reason = 'skipped: no joint_states'
        return [Check('joint_states names', None, reason),
                Check('joint_states finite', None, reason),
                Check('joint_states limits', None, reason)]
    missing = [j for j in config.joints if j not in stats.names_seen]
    n = len(stats.stamps)
    if missing:
        got = _joint_list(sorted(stats.names_seen)) or 'no names'
        names = Check('joint_states names', False,
                      f'missing {_joint_list(missing)}; got {got}')
    elif stats.missing or stats.malformed:
        names = Check('joint_states names', False,
                      f'{stats.missing} of {n} messages lack a configured joint, '
                      f'{stats.malformed} have name/position arrays of different lengths '
                      'or a name twice')
    else:
        names = Check('joint_states names', True,
                      f'{_joint_list(config.joints)} in all {n} messages')
    complete = n - stats.missing - stats.malformed
    if not complete:
        reason = 'skipped: no message carries all configured joints'
        return [names, Check('joint_states finite', None, reason),
                Check('joint_states limits', None, reason)]
    if stats.non_finite:
        bad = ', '.join(f'{j} ({k} of {complete})' for j, k in stats.non_finite.items())
        finite = Check('joint_states finite', False, f'NaN/inf position in {bad}')
    else:
        finite = Check('joint_states finite', True, f'{complete} messages, all finite')
    if not config.has_limits:
        limits = Check('joint_states limits', None, 'skipped: no --limits or --params-file')
    elif stats.out_of_range:
        bad = ', '.join(
            f'{j} = {v:.3f} rad outside [{config.low[i]:.3f}, {config.high[i]:.3f}]'
            for i, j in enumerate(config.joints) if (v := stats.out_of_range.get(j)) is not None)
        limits = Check('joint_states limits', False, bad)
    else:
        limits = Check('joint_states limits', True,
                       f'within the range (+/- {config.limit_margin:g} rad)')
    return [names, finite, limits]


def encoder_check(stats, config):
    """Plausibility of the wheel_encoder counts."""
    name = 'wheel_encoder plausible'
    if not stats.stamps:
        return Check(name, None, 'skipped: no wheel_encoder')
    if stats.out_of_counter:
        return Check(name, False, f'count {stats.out_of_counter[0]} does not fit a '
                                  f'{config.encoder_bits}-bit counter')
    if stats.jumps:
        pulses, dt = stats.jumps[0]
        return Check(name, False,
                     f'{len(stats.jumps)} impossible jump(s), e.g. {pulses:+d} pulses in '
                     f'{dt * 1000:.0f} ms (max {config.max_pulse_rate:g} pulses/s; wrong '
                     '--encoder-bits?)')
    return Check(name, True, f'{stats.total:+d} pulses over the run, no jump above '
                             f'{config.max_pulse_rate:g} pulses/s')


MIN_MOTION = 0.001  # m: a progress pose must move at least this much in the check


class PoseStats:
    """What a progress topic (odometry or a pose) delivered: arrival times, stamps, path."""

    def __init__(self):
        self.stamps = []       # arrival times (s)
        self.unstamped = 0     # messages stamped 0
        self.backwards = 0     # stamps earlier than the one before
        self.frames = set()
        self.non_finite = 0
        self.low = self.high = None  # corners of the positions' bounding box
        self._last = None

    def add(self, t, stamp_ns, frame, x, y):
        """Take one message received at ``t`` (s), stamped ``stamp_ns``, at (x, y) m."""
        self.stamps.append(t)
        self.frames.add(frame)
        if stamp_ns == 0:
            self.unstamped += 1
        elif self._last is not None and stamp_ns < self._last:
            self.backwards += 1
        self._last = stamp_ns
        if not (math.isfinite(x) and math.isfinite(y)):
            self.non_finite += 1
            return
        point = (x, y)
        self.low = point if self.low is None else tuple(map(min, self.low, point))
        self.high = point if self.high is None else tuple(map(max, self.high, point))

    @property
    def motion(self):
        """Return the diagonal of the positions' bounding box (m), 0 without positions."""
        if self.low is None:
            return 0.0
        return math.hypot(self.high[0] - self.low[0], self.high[1] - self.low[1])


def progress_checks(stats, config):
    """Return the rows of the progress topic: its stamps and frame, and that it moves."""
    topic = config.progress_topic
    if not stats.stamps:
        reason = f'skipped: no {topic}'
        return [Check(f'{topic} stamped', None, reason), Check(f'{topic} moves', None, reason)]
    n = len(stats.stamps)
    if stats.unstamped or stats.backwards or len(stats.frames) != 1 or '' in stats.frames:
        stamped = Check(f'{topic} stamped', False,
                        f'{stats.unstamped} of {n} unstamped, {stats.backwards} going back, '
                        f'frames {sorted(stats.frames)} (the learner needs one named frame)')
    else:
        stamped = Check(f'{topic} stamped', True,
                        f'{n} messages, stamps in order, frame {next(iter(stats.frames))!r}')
    if stats.non_finite:
        moves = Check(f'{topic} moves', False, f'{stats.non_finite} of {n} positions are NaN/inf')
    elif stats.motion < MIN_MOTION:
        moves = Check(f'{topic} moves', False,
                      f'moved {stats.motion * 1e3:.1f} mm in the check: push the robot while it '
                      f'runs (or use --move), the pose must follow')
    else:
        moves = Check(f'{topic} moves', True, f'moved {stats.motion * 1e3:.1f} mm')
    return [stamped, moves]


def move_verdict(config, start, targets, reached, final, pulses):
    """Return the ``commanded move`` row; ``reached`` is the time taken, or None (timeout)."""
    moved = _moves(config.joints, start, targets)
    if reached is None:
        got = ', '.join(f'{j} at {v:+.3f}' for j, v, t in zip(config.joints, final, targets)
                        if abs(v - t) > config.tolerance)
        return Check('commanded move', False, f'commanded {moved} rad; after '
                     f'{config.move_timeout:g} s {got} (tolerance {config.tolerance:g} rad)')
    return Check('commanded move', True, f'{moved} rad reached in {reached:.2f} s; encoder '
                                         f'{pulses:+d} pulses meanwhile')


def _moves(joints, start, targets, limit=4):
    parts = [f'{j} {s:+.3f} -> {t:+.3f}' for j, s, t in zip(joints, start, targets)]
    if len(parts) > limit:
        parts = parts[:limit - 1] + [f'... ({len(parts)} joints)']
    return ', '.join(parts)
