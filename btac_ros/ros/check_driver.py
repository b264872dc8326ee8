"""``btac check-driver``: check a running robot driver against the btac_ros topic contract.

For a bounded time it listens to whatever publishes ``joint_states`` and ``wheel_encoder``
(relative names, in ``--namespace``) with the learner's own subscription QoS, inspects the
publishers and the ``forward_position_controller/commands`` subscribers through the ROS
graph, and optionally (``--move``, since it moves the robot) commands a small move inside
the joint limits and waits for it to show in ``joint_states``. It prints one row per check
and exits 1 if any check fails. The contract is written out in docs/driver_contract.md.

It checks real-time drivers. A lockstep simulator publishes only after a command, so it
fails the rate checks; run the simulator in real-time mode to check it.
"""
import math
import re
import sys
import time
from dataclasses import dataclass

JOINT_STATES = 'joint_states'
WHEEL_ENCODER = 'wheel_encoder'
COMMANDS = 'forward_position_controller/commands'
JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'
ENCODER_TYPE = 'std_msgs/msg/Int32'
COMMAND_TYPE = 'std_msgs/msg/Float64MultiArray'
DEFAULT_JOINTS = ('joint1', 'joint2')
ENCODER_BITS = (16, 32, 64)
# Arrival jitter allowed on top of --max-pulse-rate when judging an encoder jump, s.
JITTER_S = 0.1
PROG = 'btac check-driver'


@dataclass(frozen=True)
class Config:
    """Validated options of one check-driver run."""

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


@dataclass(frozen=True)
class Check:
    """One row of the result table; ``ok`` is None for a skipped check."""

    name: str
    ok: object
    reason: str


def add_arguments(parser):
    parser.add_argument('--params-file', metavar='YAML',
                        help='learner parameter file (e.g. config/learner.yaml): joints, '
                             'joint_low, joint_high, angle_tolerance, encoder_bits, '
                             'max_pulses_per_step and control_period are read from it')
    parser.add_argument('--joints', metavar='NAMES',
                        help='comma-separated joint names (default: from --params-file, '
                             'else joint1,joint2)')
    parser.add_argument('--limits', metavar='LOW:HIGH[,LOW:HIGH...]',
                        help='joint angle range in rad, one pair for all joints or one per '
                             'joint; write --limits=-0.8:0.8 for negative values (default: '
                             'from --params-file, else no range check)')
    parser.add_argument('--duration', type=float, default=2.0, metavar='S',
                        help='listening time in s, after discovery (default 2.0)')
    parser.add_argument('--discovery-timeout', type=float, default=5.0, metavar='S',
                        help='time allowed for the driver topics to appear in the ROS graph '
                             '(default 5.0)')
    parser.add_argument('--min-rate', type=float, default=10.0, metavar='HZ',
                        help='lowest usable rate of joint_states and wheel_encoder in Hz '
                             '(default 10)')
    parser.add_argument('--namespace', default='', metavar='NS',
                        help='namespace of the driver topics (default: none)')
    parser.add_argument('--move', action='store_true',
                        help='also command a small move within the limits and check that '
                             'joint_states follow (moves the robot)')
    parser.add_argument('--move-size', type=float, default=0.1, metavar='RAD',
                        help='size of the commanded move per joint in rad (default 0.1)')
    parser.add_argument('--move-timeout', type=float, default=2.0, metavar='S',
                        help='time allowed for the move to show in joint_states (default 2.0)')
    parser.add_argument('--tolerance', type=float, default=0.05, metavar='RAD',
                        help='how close a joint must get to the commanded angle (default 0.05)')
    parser.add_argument('--limit-margin', type=float, metavar='RAD',
                        help='how far outside the range a reading may be (default: the '
                             "learner's angle_tolerance, else 0.05)")
    parser.add_argument('--encoder-bits', type=int, metavar='BITS',
                        help="width of the driver's pulse counter: 16, 32 or 64 (default: the "
                             "learner's encoder_bits, else 32)")
    parser.add_argument('--max-pulse-rate', type=float, metavar='PPS',
                        help='fastest physically possible encoder change in pulses/s '
                             "(default: the learner's max_pulses_per_step / control_period, "
                             'else 2000, 10 rev/s of a 200-pulse wheel)')


def run(args) -> int:
    try:
        config = config_from_args(args)
    except ValueError as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return 2
    checks = probe(config)
    print(format_table(checks))
    return 1 if any(check.ok is False for check in checks) else 0


# --- options ------------------------------------------------------------------------------

def load_learner_params(path):
    """Return the ``ros__parameters`` mapping of the first node in a ROS parameter file."""
    import yaml

    try:
        with open(path, encoding='utf-8') as stream:
            data = yaml.safe_load(stream)
    except OSError as error:
        raise ValueError(f'--params-file: cannot read {path}: {error.strerror}') from None
    except yaml.YAMLError as error:
        raise ValueError(f'--params-file: {path} is not valid YAML: '
                         f'{str(error).splitlines()[0]}') from None
    if isinstance(data, dict):
        for node_params in data.values():
            if isinstance(node_params, dict) and isinstance(
                    node_params.get('ros__parameters'), dict):
                return node_params['ros__parameters']
    raise ValueError(f'--params-file: {path} has no <node>: ros__parameters: mapping')


def limits_from_params(params, n_joints):
    """Angle range per joint from the learner's ``joint_low``/``joint_high``, or None."""
    if 'joint_low' not in params and 'joint_high' not in params:
        return None
    low = _per_joint(params.get('joint_low'), n_joints, 'joint_low')
    high = _per_joint(params.get('joint_high'), n_joints, 'joint_high')
    return low, high


def _param_number(params, field, default):
    value = params.get(field, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f'--params-file: {field} must be a number, got {value!r}')
    return value


def _per_joint(value, n_joints, field):
    values = value if isinstance(value, (list, tuple)) else [value]
    try:
        values = [float(v) for v in values]
    except (TypeError, ValueError):
        raise ValueError(f'--params-file: {field} must be a number or a list of numbers, '
                         f'got {value!r}') from None
    if len(values) == 1:
        values = values * n_joints
    if len(values) != n_joints:
        raise ValueError(f'--params-file: {field} has {len(values)} values for {n_joints} '
                         'joints')
    return tuple(values)


def parse_limits(text, n_joints):
    """Parse ``LOW:HIGH[,LOW:HIGH...]`` into per-joint (low, high) tuples."""
    pairs = []
    for item in text.split(','):
        parts = item.split(':')
        try:
            if len(parts) != 2:
                raise ValueError
            pairs.append((float(parts[0]), float(parts[1])))
        except ValueError:
            raise ValueError(f'--limits: {item!r} is not LOW:HIGH in rad') from None
    if len(pairs) == 1:
        pairs = pairs * n_joints
    if len(pairs) != n_joints:
        raise ValueError(f'--limits: {len(pairs)} ranges for {n_joints} joints')
    return tuple(p[0] for p in pairs), tuple(p[1] for p in pairs)


def config_from_args(args):
    """Validate the parsed options; raise ValueError naming the bad one."""
    params = load_learner_params(args.params_file) if args.params_file else {}
    if args.joints is not None:
        joints = tuple(name.strip() for name in args.joints.split(','))
    elif 'joints' in params:
        joints = params['joints']
        if not isinstance(joints, list) or not all(isinstance(j, str) for j in joints):
            raise ValueError(f'--params-file: joints must be a list of names, got {joints!r}')
        joints = tuple(joints)
    else:
        joints = DEFAULT_JOINTS
    if not joints or not all(joints) or len(set(joints)) != len(joints):
        raise ValueError(f'--joints: need distinct non-empty names, got {",".join(joints)!r}')
    if args.limits is not None:
        limits = parse_limits(args.limits, len(joints))
    else:
        limits = limits_from_params(params, len(joints))
    if limits is None:
        low, high = (-math.inf,) * len(joints), (math.inf,) * len(joints)
    else:
        low, high = limits
        for name, lo, hi in zip(joints, low, high):
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ValueError(f'--limits: range of {name} must be finite with low < high, '
                                 f'got {lo}:{hi}')
    if args.max_pulse_rate is not None:
        max_pulse_rate = args.max_pulse_rate
    elif 'max_pulses_per_step' in params:
        period = _param_number(params, 'control_period', 0.2)
        if not period > 0:
            raise ValueError(f'--params-file: control_period must be > 0, got {period}')
        max_pulse_rate = _param_number(params, 'max_pulses_per_step', 0) / period
    else:
        max_pulse_rate = 2000.0
    limit_margin = (args.limit_margin if args.limit_margin is not None
                    else _param_number(params, 'angle_tolerance', 0.05))
    encoder_bits = (args.encoder_bits if args.encoder_bits is not None
                    else params.get('encoder_bits', 32))
    for option, value in (('--duration', args.duration), ('--min-rate', args.min_rate),
                          ('--discovery-timeout', args.discovery_timeout),
                          ('--move-size', args.move_size),
                          ('--move-timeout', args.move_timeout),
                          ('--tolerance', args.tolerance),
                          ('--max-pulse-rate', max_pulse_rate)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f'{option} must be a positive number, got {value}')
    if not (math.isfinite(limit_margin) and limit_margin >= 0):
        raise ValueError(f'--limit-margin must be >= 0, got {limit_margin}')
    if encoder_bits not in ENCODER_BITS:
        raise ValueError(f'--encoder-bits must be 16, 32 or 64, got {encoder_bits}')
    if args.move and limits is None:
        raise ValueError('--move needs the joint limits (--limits or --params-file)')
    if args.move and args.move_size <= args.tolerance:
        raise ValueError(f'--move-size ({args.move_size}) must exceed --tolerance '
                         f'({args.tolerance}), or a motionless driver would pass')
    namespace = args.namespace.strip()
    if namespace and not namespace.startswith('/'):
        namespace = '/' + namespace
    namespace = namespace.rstrip('/')
    if not re.fullmatch(r'(/[A-Za-z_][A-Za-z0-9_]*)*', namespace):
        raise ValueError(f'--namespace: {args.namespace!r} is not a valid ROS namespace')
    return Config(joints=joints, low=tuple(low), high=tuple(high), duration=args.duration,
                  discovery_timeout=args.discovery_timeout, min_rate=args.min_rate,
                  namespace=namespace, move=args.move,
                  move_size=args.move_size, move_timeout=args.move_timeout,
                  tolerance=args.tolerance, limit_margin=limit_margin,
                  encoder_bits=encoder_bits, max_pulse_rate=max_pulse_rate)


# --- pure helpers -------------------------------------------------------------------------

def counter_delta(previous, current, bits):
    """Signed change of a ``bits``-wide pulse counter that wraps around.

    The difference taken modulo 2**bits and mapped into [-2**(bits-1), 2**(bits-1)).
    """
    modulus = 1 << bits
    delta = (current - previous) % modulus
    return delta - modulus if delta >= modulus >> 1 else delta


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
        self.joints, self.low, self.high, self.margin = joints, low, high, margin
        self.stamps = []
        self.names_seen = set()
        self.missing = 0          # messages lacking a configured joint
        self.malformed = 0        # name and position arrays of different lengths
        self.non_finite = {}      # joint -> messages with NaN/inf
        self.out_of_range = {}    # joint -> worst reading outside the range
        self.latest = None        # latest complete, finite positions in joint order

    def add(self, stamp, names, positions):
        self.stamps.append(stamp)
        self.names_seen.update(names)
        if len(names) != len(positions):
            self.malformed += 1
            return
        by_name = dict(zip(names, positions))
        if not all(j in by_name for j in self.joints):
            self.missing += 1
            return
        values = [float(by_name[j]) for j in self.joints]
        finite = True
        for j, value, lo, hi in zip(self.joints, values, self.low, self.high):
            if not math.isfinite(value):
                self.non_finite[j] = self.non_finite.get(j, 0) + 1
                finite = False
            elif value < lo - self.margin or value > hi + self.margin:
                worst = self.out_of_range.get(j)
                if worst is None or abs(value - (lo + hi) / 2) > abs(worst - (lo + hi) / 2):
                    self.out_of_range[j] = value
        if finite:
            self.latest = values


class EncoderStats:
    """What the checks need to know about the wheel_encoder stream."""

    def __init__(self, bits, max_pulse_rate):
        self.bits, self.max_pulse_rate = bits, max_pulse_rate
        self.stamps = []
        self.first = self.last = None
        self.total = 0            # sum of wrapped deltas, pulses
        self.jumps = []           # (delta, dt) of impossible changes
        self.out_of_counter = []  # values that cannot come from a counter of that width

    def add(self, stamp, count):
        if self.bits == 16 and not -(1 << 15) <= count < (1 << 16):
            self.out_of_counter.append(count)
        if self.last is not None:
            delta = counter_delta(self.last, count, self.bits)
            dt = stamp - self.stamps[-1]
            if abs(delta) > self.max_pulse_rate * (dt + JITTER_S):
                self.jumps.append((delta, dt))
            self.total += delta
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
        got = ', '.join(sorted(stats.names_seen)) or 'no names'
        names = Check('joint_states names', False,
                      f'missing {", ".join(missing)}; got {got}')
    elif stats.missing or stats.malformed:
        names = Check('joint_states names', False,
                      f'{stats.missing} of {n} messages lack a configured joint, '
                      f'{stats.malformed} have name/position arrays of different lengths')
    else:
        names = Check('joint_states names', True,
                      f'{", ".join(config.joints)} in all {n} messages')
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
    if math.isinf(config.low[0]):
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
        delta, dt = stats.jumps[0]
        return Check(name, False,
                     f'{len(stats.jumps)} impossible jump(s), e.g. {delta:+d} pulses in '
                     f'{dt * 1000:.0f} ms (max {config.max_pulse_rate:g} pulses/s; wrong '
                     '--encoder-bits?)')
    return Check(name, True, f'{stats.total:+d} pulses over the run, no jump above '
                             f'{config.max_pulse_rate:g} pulses/s')


# --- QoS ------------------------------------------------------------------------------------

def _as_reported(profile):
    """Return the learner's profile with unset policies as the ROS graph reports them.

    The middleware (Fast DDS) reports an unset deadline or lease as infinite, an unset
    liveliness as automatic, unset reliability as reliable and durability as volatile;
    comparing against those values avoids false "deadline" errors.
    """
    from rclpy.duration import Duration, Infinite
    from rclpy.qos import DurabilityPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

    reported = QoSProfile(**{name.lstrip('_'): getattr(profile, name.lstrip('_'))
                             for name in QoSProfile.__slots__})
    for name in ('deadline', 'liveliness_lease_duration'):
        if getattr(reported, name) == Duration():
            setattr(reported, name, Infinite)
    if reported.liveliness == LivelinessPolicy.SYSTEM_DEFAULT:
        reported.liveliness = LivelinessPolicy.AUTOMATIC
    if reported.reliability == ReliabilityPolicy.SYSTEM_DEFAULT:
        reported.reliability = ReliabilityPolicy.RELIABLE
    if reported.durability == DurabilityPolicy.SYSTEM_DEFAULT:
        reported.durability = DurabilityPolicy.VOLATILE
    return reported


def learner_sensor_qos():
    """QoS of the learner's joint_states and wheel_encoder subscriptions (sensor data)."""
    from btac_ros.ros.qos import SENSOR_QOS

    return _as_reported(SENSOR_QOS)


def learner_command_qos():
    """QoS of the learner's command publisher: reliable, volatile."""
    from btac_ros.ros.qos import RELIABLE_QOS

    return _as_reported(RELIABLE_QOS)


def _count(n, noun):
    return f'{n} {noun}' + ('' if n == 1 else 's')


def _endpoint_name(info):
    ns = info.node_namespace.rstrip('/')
    return f'{ns}/{info.node_name}' if info.node_name else '(non-ROS endpoint)'


def endpoint_check(name, infos, expected_type, ours_is_publisher, ours, role, hint='',
                   single=False):
    """Type and QoS compatibility of every remote endpoint against the learner's QoS.

    With ``single``, more than one endpoint fails too (a cumulative count needs one source).
    """
    from rclpy.qos import QoSCompatibility, qos_check_compatible

    if not infos:
        return Check(name, False, f'no {role}s on the topic' + hint)
    problems, warnings = [], []
    if single and len(infos) > 1:
        problems.append(f'{_count(len(infos), role)} ({", ".join(map(_endpoint_name, infos))}): '
                        'the count must come from one source')
    for info in infos:
        who = _endpoint_name(info)
        if info.topic_type != expected_type:
            problems.append(f'{who} uses type {info.topic_type}, not {expected_type}')
            continue
        pub, sub = (ours, info.qos_profile) if ours_is_publisher else (info.qos_profile, ours)
        compatibility, reason = qos_check_compatible(pub, sub)
        reason = ', '.join(part.split(': ', 1)[-1].strip() for part in reason.split(';')
                           if part.strip())
        if compatibility == QoSCompatibility.ERROR:
            problems.append(f'{who} QoS incompatible with the learner: {reason}')
        elif compatibility == QoSCompatibility.WARNING:
            warnings.append(f'{who}: {reason}')
    if problems:
        return Check(name, False, '; '.join(problems))
    text = f'{_count(len(infos), role)}, type and QoS compatible with the learner'
    return Check(name, True, text + (f' (warning: {"; ".join(warnings)})' if warnings else ''))


# --- the ROS part -----------------------------------------------------------------------------

def probe(config):
    """Listen, inspect the graph, optionally move; return the list of checks."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray, Int32

    context = rclpy.Context()
    rclpy.init(args=[], context=context)
    try:
        node = rclpy.create_node('btac_check_driver', namespace=config.namespace or '/',
                                 context=context, enable_rosout=False,
                                 start_parameter_services=False)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        joint_stats = JointStateStats(config.joints, config.low, config.high,
                                      config.limit_margin)
        encoder_stats = EncoderStats(config.encoder_bits, config.max_pulse_rate)
        node.create_subscription(
            JointState, JOINT_STATES,
            lambda m: joint_stats.add(time.monotonic(), list(m.name), list(m.position)),
            learner_sensor_qos())
        node.create_subscription(
            Int32, WHEEL_ENCODER, lambda m: encoder_stats.add(time.monotonic(), m.data),
            learner_sensor_qos())
        command_pub = node.create_publisher(Float64MultiArray, COMMANDS, learner_command_qos())

        topics = {t: node.resolve_topic_name(t) for t in (JOINT_STATES, WHEEL_ENCODER, COMMANDS)}
        own_gid = {bytes(e.endpoint_gid) for e in
                   node.get_subscriptions_info_by_topic(topics[JOINT_STATES])
                   + node.get_subscriptions_info_by_topic(topics[WHEEL_ENCODER])
                   + node.get_publishers_info_by_topic(topics[COMMANDS])}

        def others(infos):
            return [i for i in infos if bytes(i.endpoint_gid) not in own_gid]

        def discovered():
            return (others(node.get_publishers_info_by_topic(topics[JOINT_STATES]))
                    and others(node.get_publishers_info_by_topic(topics[WHEEL_ENCODER]))
                    and others(node.get_subscriptions_info_by_topic(topics[COMMANDS])))

        # Discovery first (it takes seconds here), so the window measures the driver.
        deadline = time.monotonic() + config.discovery_timeout
        while time.monotonic() < deadline and not discovered():
            executor.spin_once(timeout_sec=0.05)
        window_start = time.monotonic()
        while time.monotonic() < window_start + config.duration:
            executor.spin_once(timeout_sec=0.05)
        window_end = time.monotonic()

        lockstep = ''
        if node.get_publishers_info_by_topic('/clock'):
            lockstep = ('; /clock is published: a lockstep simulator publishes only after a '
                        'command, check it in real-time mode')
        checks = [rate_check('joint_states rate', joint_stats.stamps, window_start,
                             window_end, config.min_rate, lockstep)]
        checks += joint_state_checks(joint_stats, config)
        checks.append(endpoint_check(
            'joint_states publishers',
            others(node.get_publishers_info_by_topic(topics[JOINT_STATES])),
            JOINT_STATE_TYPE, False, learner_sensor_qos(), 'publisher'))
        checks.append(rate_check('wheel_encoder rate', encoder_stats.stamps, window_start,
                                 window_end, config.min_rate, lockstep))
        checks.append(encoder_check(encoder_stats, config))
        checks.append(endpoint_check(
            'wheel_encoder publishers',
            others(node.get_publishers_info_by_topic(topics[WHEEL_ENCODER])),
            ENCODER_TYPE, False, learner_sensor_qos(), 'publisher', single=True))
        checks.append(endpoint_check(
            'commands subscribers',
            others(node.get_subscriptions_info_by_topic(topics[COMMANDS])),
            COMMAND_TYPE, True, learner_command_qos(), 'subscriber',
            ' (the driver must subscribe to forward_position_controller/commands)'))
        checks.append(move_check(config, checks, joint_stats, encoder_stats, command_pub,
                                 executor, Float64MultiArray))
        return checks
    finally:
        context.try_shutdown()


def move_check(config, checks, joint_stats, encoder_stats, command_pub, executor, msg_type):
    """Command a small move inside the limits and wait until joint_states show it."""
    name = 'commanded move'
    if not config.move:
        return Check(name, None, 'skipped: not asked (--move moves the robot)')
    needed = ('joint_states names', 'joint_states finite', 'commands subscribers')
    failed = [c.name for c in checks if c.name in needed and c.ok is not True]
    if failed or joint_stats.latest is None:
        return Check(name, None, f'skipped: {", ".join(failed) or "no complete joint_states"}'
                                 ' did not pass')
    start = [min(max(s, lo), hi) for s, lo, hi in
             zip(joint_stats.latest, config.low, config.high)]
    targets = move_targets(start, config.low, config.high, config.move_size)
    pulses_before = encoder_stats.total
    reached = _command_until(targets, config, joint_stats, command_pub, executor, msg_type)
    final = joint_stats.latest
    # Put the robot back where it was; not judged.
    _command_until(start, config, joint_stats, command_pub, executor, msg_type)
    moved = ', '.join(f'{j} {s:+.3f} -> {t:+.3f}' for j, s, t in
                      zip(config.joints, start, targets))
    if reached is None:
        got = ', '.join(f'{j} at {v:+.3f}' for j, v in zip(config.joints, final))
        return Check(name, False, f'commanded {moved} rad; after {config.move_timeout:g} s '
                                  f'{got} (tolerance {config.tolerance:g} rad)')
    pulses = encoder_stats.total - pulses_before
    return Check(name, True, f'{moved} rad reached in {reached:.2f} s; encoder {pulses:+d} '
                             'pulses meanwhile')


def _command_until(targets, config, joint_stats, command_pub, executor, msg_type):
    """Send ``targets`` at 20 Hz until joint_states are within tolerance; return the time."""
    t0 = time.monotonic()
    deadline = t0 + config.move_timeout
    next_send = t0
    while time.monotonic() < deadline:
        now = time.monotonic()
        if now >= next_send:
            command_pub.publish(msg_type(data=[float(t) for t in targets]))
            next_send = now + 0.05
        executor.spin_once(timeout_sec=0.01)
        latest = joint_stats.latest
        if latest is not None and all(abs(v - t) <= config.tolerance
                                      for v, t in zip(latest, targets)):
            return time.monotonic() - t0
    return None
