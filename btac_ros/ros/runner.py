"""Shared main of the nodes: ``--help`` without ROS, one-line config errors, clean stop.

Before rclpy sees the command line, its ``--params-file`` and ``-p`` names are checked
against the node's parameter table (:mod:`btac_ros.control.params_file`). While the node
waits for its peers (``wrapper.waiting()`` lists what it waits on) it says so every
``WAIT_NOTICE`` s, with the ROS domain; at exit it logs ``wrapper.exit_line()``. A node
that stops on its own with ``wrapper.failure`` set exits 2 with that line.
"""
import gc
import signal
import sys

from btac_ros.control.checkpoint import CheckpointError
from btac_ros.control.params_file import check_ros_args, ParamsFileError
from btac_ros.core.settings import ConfigError, from_values

WAIT_NOTICE = 5.0  # s between "waiting for" lines


def spin_until_stopped(executor, wrapper):
    """Spin until SIGINT/SIGTERM or the node is done (``wrapper.on_done`` is called).

    The executor spins in C++; Python signal handlers run at the next Python callback
    (the nodes' wall-clock timers fire at least every 1 s), complete the future and end
    the spin.
    """
    from rclpy.task import Future
    stop = Future()

    def finish(reason):
        if not stop.done():
            stop.set_result(reason)

    def handler(signum, frame):
        finish(signum)

    wrapper.on_done = lambda: finish('done')
    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        while not stop.done() and not wrapper.done:
            executor.spin_until_future_complete(stop, timeout_sec=1.0)
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def say_while_waiting(node, wrapper):
    """Every WAIT_NOTICE s, log what ``wrapper.waiting()`` lists, with the ROS domain."""
    from rclpy.clock import Clock, ClockType
    domain = node.context.get_domain_id()
    log = node.get_logger()

    def notice():
        waits = wrapper.waiting()
        if waits:
            log.info(f'waiting on ROS domain {domain} for: {"; ".join(waits)}')

    node.create_timer(WAIT_NOTICE, notice, clock=Clock(clock_type=ClockType.STEADY_TIME))


def run_node(argv, name, params, config_cls, build, prog, summary, make_node=None):
    """Shared main of the nodes: --help, rclpy init, config errors as one line, spin, close.

    ``summary`` is the one-line description ``--help`` prints (a string, not a docstring:
    ``python -OO`` drops those). ``make_node(name)``: the node to create (default
    ``rclpy.create_node``; the driver's is a lifecycle node).
    """
    from btac_ros.ros.params import declare, help_text, wants_help
    if wants_help(argv[1:]):
        yaml_name = f'{name}.yaml'
        sys.stdout.write(help_text(prog, params, yaml_name, summary))
        return 0
    try:
        check_ros_args(argv[1:], name, params)
    except ParamsFileError as exc:
        sys.stderr.write(f'{name}: {exc}\n')
        return 2
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = wrapper = None
    try:
        node = (make_node or rclpy.create_node)(name)
        try:
            cfg = from_values(config_cls, declare(node, params))
            wrapper = build(node, cfg)
        except (ConfigError, CheckpointError, ValueError) as exc:
            sys.stderr.write(f'{name}: {exc}\n')
            return 2
        # The events executor costs the least per message. Its timers do not follow sim
        # time, so the nodes use only wall-clock timers; a realtime learner under sim time
        # steps on /clock messages instead (btac_ros.control.clocking).
        executor = EventsExecutor()
        executor.add_node(node)
        say_while_waiting(node, wrapper)
        # Everything built so far (modules, the node) lives until exit: move it out of the
        # cyclic collector's generations, so the collections that run while stepping only
        # scan what the steps allocate (shorter pauses inside the per-step callbacks).
        gc.collect()
        gc.freeze()
        spin_until_stopped(executor, wrapper)
    finally:
        if wrapper is not None:
            wrapper.close()
            if hasattr(wrapper, 'exit_line'):
                node.get_logger().info(wrapper.exit_line())
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    failure = getattr(wrapper, 'failure', None)
    if failure:
        sys.stderr.write(f'{name}: {failure}\n')
        return 2
    return 0
