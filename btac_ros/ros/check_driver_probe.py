"""The rclpy probe of ``btac check-driver``: listen, inspect the graph, optionally move.

``btac check-driver`` (:mod:`btac_ros.cli.check_driver_cli`) parses and validates the
options and starts this module as a child process with them as JSON:
``python -m btac_ros.ros.check_driver_probe --config-json '{...}'``. For a bounded time it listens
to whatever publishes ``joint_states`` and ``wheel_encoder`` (relative names, in the
namespace) with the learner's own subscription QoS, inspects the publishers and the
``forward_position_controller/commands`` subscribers through the ROS graph, and with
``move`` commands a small move of every joint inside its limits and waits for it to show in
``joint_states``. It prints one row per check (verdicts in
:mod:`btac_ros.control.driver_checks`) and exits 1 if any check fails.

It checks real-time drivers. A lockstep simulator publishes only after a command, so it
fails the rate checks; run the simulator in real-time mode to check it.
"""
import argparse
import sys
import time

from btac_ros.control import contract as c, driver_checks as dc
from btac_ros.control.lockstep import stamp_ns
from btac_ros.ros.qos_checks import endpoint_check, learner_command_qos, learner_sensor_qos

JOINT_STATES, WHEEL_ENCODER, COMMANDS = (c.JOINT_STATES.name, c.WHEEL_ENCODER.name,
                                         c.COMMANDS.name)
COMMAND_PERIOD = 0.05   # s between the commands of a move (20 Hz)


class Probe:
    """One check-driver run: a node with the learner's subscriptions and command publisher."""

    def __init__(self, config, context):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray, Int32

        self.config = config
        self.node = rclpy.create_node('btac_check_driver', namespace=config.namespace or '/',
                                      context=context, enable_rosout=False,
                                      start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.joint_stats = dc.JointStateStats(config.joints, config.low, config.high,
                                              config.limit_margin)
        self.encoder_stats = dc.EncoderStats(config.encoder_bits, config.max_pulse_rate)
        self.node.create_subscription(
            JointState, JOINT_STATES,
            lambda m: self.joint_stats.add(time.monotonic(), m.name, m.position),
            learner_sensor_qos())
        self.node.create_subscription(
            Int32, WHEEL_ENCODER, lambda m: self.encoder_stats.add(time.monotonic(), m.data),
            learner_sensor_qos())
        self.pose_stats = dc.PoseStats()
        self.progress = config.progress_topic or None  # odometry or a pose, not the wheel
        if self.progress:
            from geometry_msgs.msg import PoseStamped
            from nav_msgs.msg import Odometry
            odometry = config.progress_source == 'odometry'
            self.progress_type = (c.ODOM if odometry else c.POSE).type
            self.node.create_subscription(
                Odometry if odometry else PoseStamped, self.progress,
                lambda m: self._on_pose(m.header, m.pose.pose if odometry else m.pose),
                learner_sensor_qos())
        self.command_type = Float64MultiArray
        self.command_pub = self.node.create_publisher(Float64MultiArray, COMMANDS,
                                                      learner_command_qos())
        self.topics = {t: self.node.resolve_topic_name(t)
                       for t in (JOINT_STATES, WHEEL_ENCODER, COMMANDS,
                                 *([self.progress] if self.progress else []))}
        self.own_gids = {bytes(e.endpoint_gid) for e in self._subscriptions(JOINT_STATES)
                         + self._subscriptions(WHEEL_ENCODER) + self._publishers(COMMANDS)}

    def _on_pose(self, header, pose):
        self.pose_stats.add(time.monotonic(), stamp_ns(header.stamp.sec, header.stamp.nanosec),
                            header.frame_id, pose.position.x, pose.position.y)

    def _publishers(self, topic):
        return self.node.get_publishers_info_by_topic(self.topics[topic])

    def _subscriptions(self, topic):
        return self.node.get_subscriptions_info_by_topic(self.topics[topic])

    def others(self, infos):
        """Return the endpoints in ``infos`` that are not this probe's own."""
        return [i for i in infos if bytes(i.endpoint_gid) not in self.own_gids]

    def discovered(self):
        """Return True when the driver's three endpoints are in the graph."""
        return bool(self.others(self._publishers(JOINT_STATES))
                    and self.others(self._publishers(self.progress or WHEEL_ENCODER))
                    and self.others(self._subscriptions(COMMANDS)))

    def spin_for(self, seconds, until=None):
        """Spin for ``seconds``, or until ``until()`` is true."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline and not (until and until()):
            self.executor.spin_once(timeout_sec=0.05)

    def run(self):
        """Listen, inspect the graph, optionally move; return the list of checks."""
        config = self.config
        # Discovery first (it takes seconds here), so the window measures the driver.
        self.spin_for(config.discovery_timeout, self.discovered)
        start = time.monotonic()
        self.spin_for(config.duration)
        end = time.monotonic()
        lockstep = ''
        if self.node.get_publishers_info_by_topic(c.CLOCK.name):
            lockstep = ('; /clock is published: a lockstep simulator publishes only after a '
                        'command, check it in real-time mode')
        checks = [dc.rate_check('joint_states rate', self.joint_stats.stamps, start, end,
                                config.min_rate, lockstep)]
        checks += dc.joint_state_checks(self.joint_stats, config)
        checks.append(endpoint_check(
            'joint_states publishers', self.others(self._publishers(JOINT_STATES)),
            c.JOINT_STATES.type, False, learner_sensor_qos(), 'publisher'))
        if self.progress:
            checks.append(dc.rate_check(f'{self.progress} rate', self.pose_stats.stamps,
                                        start, end, config.min_rate, lockstep))
            checks.append(endpoint_check(
                f'{self.progress} publishers', self.others(self._publishers(self.progress)),
                self.progress_type, False, learner_sensor_qos(), 'publisher', single=True))
        else:
            checks.append(dc.rate_check('wheel_encoder rate', self.encoder_stats.stamps, start,
                                        end, config.min_rate, lockstep))
            checks.append(dc.encoder_check(self.encoder_stats, config))
            checks.append(endpoint_check(
                'wheel_encoder publishers', self.others(self._publishers(WHEEL_ENCODER)),
                c.WHEEL_ENCODER.type, False, learner_sensor_qos(), 'publisher', single=True))
        checks.append(endpoint_check(
            'commands subscribers', self.others(self._subscriptions(COMMANDS)),
            c.COMMANDS.type, True, learner_command_qos(), 'subscriber',
            f' (the driver must subscribe to {COMMANDS})'))
        checks.append(self.lifecycle_check())
        checks.append(self.move_check(checks))
        if self.progress:
            # After the move: a pose that follows the robot has moved by now.
            checks += dc.progress_checks(self.pose_stats, config)
        return checks

    def lifecycle_check(self):
        """Report the lifecycle state of the joint_states publisher, if it is a managed node."""
        from lifecycle_msgs.srv import GetState
        name = 'driver lifecycle state'
        nodes = {(i.node_namespace.rstrip('/'), i.node_name)
                 for i in self.others(self._publishers(JOINT_STATES))}
        if not nodes:
            return dc.Check(name, None, 'skipped: no joint_states publisher')
        services = dict(self.node.get_service_names_and_types())
        found = []
        for namespace, node in sorted(nodes):
            service = f'{namespace}/{c.GET_STATE.on(node)}'
            if c.GET_STATE.type not in services.get(service, []):
                continue
            client = self.node.create_client(GetState, service)
            future = client.call_async(GetState.Request()) \
                if client.wait_for_service(timeout_sec=2.0) else None
            if future is not None:
                self.spin_for(2.0, future.done)
            label = future.result().current_state.label if future and future.done() \
                else 'no answer'
            found.append((f'{namespace}/{node}', label))
            self.node.destroy_client(client)
        if not found:
            return dc.Check(name, None, 'not a managed node (no ~/get_state): nothing to check')
        return dc.Check(name, all(label == 'active' for _, label in found),
                        ', '.join(f'{node}: {label}' for node, label in found))

    def move_check(self, checks):
        """Command a small move inside the limits and wait until joint_states show it."""
        config = self.config
        name = 'commanded move'
        if not config.move:
            return dc.Check(name, None, 'skipped: not asked (--move moves the robot)')
        needed = ('joint_states names', 'joint_states finite', 'commands subscribers')
        failed = [c.name for c in checks if c.name in needed and c.ok is not True]
        if failed or self.joint_stats.latest is None:
            reason = ', '.join(failed) or 'no complete joint_states'
            return dc.Check(name, None, f'skipped: {reason} did not pass')
        start = [min(max(s, lo), hi) for s, lo, hi in
                 zip(self.joint_stats.latest, config.low, config.high)]
        targets = dc.move_targets(start, config.low, config.high, config.move_size)
        pulses_before = self.encoder_stats.total
        reached = self.command_until(targets)
        final = self.joint_stats.latest
        pulses = self.encoder_stats.total - pulses_before
        # Put the robot back where it was; not judged.
        self.command_until(start)
        return dc.move_verdict(config, start, targets, reached, final, pulses)

    def command_until(self, targets):
        """Send ``targets`` at 20 Hz until joint_states are within tolerance; return the time."""
        tolerance = self.config.tolerance
        t0 = time.monotonic()
        deadline = t0 + self.config.move_timeout
        next_send = t0
        while time.monotonic() < deadline:
            now = time.monotonic()
            if now >= next_send:
                self.command_pub.publish(self.command_type(data=[float(t) for t in targets]))
                next_send = now + COMMAND_PERIOD
            self.executor.spin_once(timeout_sec=0.01)
            latest = self.joint_stats.latest
            if latest is not None and all(abs(v - t) <= tolerance
                                          for v, t in zip(latest, targets)):
                return time.monotonic() - t0
        return None


def probe(config):
    """Run one check-driver probe in a context of its own; return the checks."""
    import rclpy

    context = rclpy.Context()
    rclpy.init(args=[], context=context)
    try:
        return Probe(config, context).run()
    finally:
        context.try_shutdown()


def main(argv=None):
    """Run the probe with the options ``btac check-driver`` passes as JSON; print the table."""
    parser = argparse.ArgumentParser(
        prog='python -m btac_ros.ros.check_driver_probe',
        description='The probe of `btac check-driver` (run that instead).')
    parser.add_argument('--config-json', required=True, metavar='JSON',
                        help='the options, as DriverCheckConfig.to_json() writes them')
    args = parser.parse_args(argv)
    try:
        config = dc.DriverCheckConfig.from_json(args.config_json)
    except (ValueError, TypeError) as exc:
        parser.error(f'--config-json: {exc}')
    checks = probe(config)
    print(dc.format_table(checks), flush=True)
    return dc.exit_status(checks)


if __name__ == '__main__':
    sys.exit(main())
