"""Shared main of the nodes: ``--help`` without ROS, one-line config errors, clean stop."""
import signal
import sys

from btac_ros.control.checkpoint import CheckpointError
from btac_ros.control.config import ConfigError, from_values


def spin_until_stopped(executor, is_done):
    """Spin until SIGINT/SIGTERM or ``is_done()``; Python handlers so both always work."""
    stop = []

    def handler(signum, frame):
        stop.append(signum)

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        while not stop and not is_done():
            executor.spin_once(timeout_sec=0.1)
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def run_node(argv, name, params, config_cls, build, prog):
    """Shared main of both nodes: --help, rclpy init, config errors as one line, spin, close."""
    from btac_ros.ros.params import declare, help_text, wants_help
    if wants_help(argv[1:]):
        yaml_name = f'{name}.yaml'
        sys.stdout.write(help_text(prog, params, yaml_name, build.__doc__.splitlines()[0]))
        return 0
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = wrapper = None
    try:
        node = rclpy.create_node(name)
        try:
            cfg = from_values(config_cls, declare(node, params))
            wrapper = build(node, cfg)
        except (ConfigError, CheckpointError, ValueError) as exc:
            sys.stderr.write(f'{name}: {exc}\n')
            return 2
        executor = EventsExecutor()
        executor.add_node(node)
        spin_until_stopped(executor, lambda: wrapper.done)
        return 0
    finally:
        if wrapper is not None:
            wrapper.close()
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
