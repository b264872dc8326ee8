"""viewer node: the robot's graph, live, in Rerun (``btac view``, ``ros2 run btac_ros viewer``).

Subscribes, best effort (it never holds up the learner), to ``joint_states``, the commands,
``learner/step``, ``odom`` or ``pose``, ``camera/image_raw`` and ``/diagnostics`` in
``--namespace``, and hands each message to :class:`btac_ros.view.live.LiveView`. The
options are :func:`btac_ros.view.session.add_arguments`'; ``--ros-args`` follow them. A
malformed message is counted, logged (at most once per 5 s) and skipped.
"""
import argparse
import sys
import time

from btac_ros.control import contract as c
from btac_ros.control.params_file import check_ros_args, ParamsFileError
from btac_ros.control.status import Counters, Throttle

NAME = c.VIEWER_NODE
OPTIONAL = ('measured_joints', 'commands', 'odometry')  # read only while worth it
NICE = 10  # the viewer's scheduling niceness (os.nice), as the recorder's
SUMMARY = 'Live view of a btac_ros graph in Rerun (web viewer, .rrd file or a viewer).'


class ViewerNode:
    """Subscriptions to the graph; every message goes to the LiveView.

    A learner's ``learner/step`` carries the measured and commanded angles, so while it
    comes the viewer has no reader of its own on ``joint_states`` and the commands (each
    reader costs their publishers a delivery on the learner's hot path), and reads ``odom``
    only when another node does (the simulator computes it only for its readers). Without a
    learner publishing steps for ``ANGLE_WAIT`` s (a driver alone, or the learner stopped),
    it reads them all.
    """

    ANGLE_WAIT = 2.0

    def __init__(self, node, view, namespace):
        from rclpy.clock import Clock, ClockType
        from btac_ros.view import session
        self.node, self.view = node, view
        self.log = node.get_logger()
        self.counters = Counters(('messages', 'bad_messages'))
        self.throttle = Throttle(5.0)
        self.done = False
        topics = c.viewer_topics(namespace)
        self.handlers = session.dispatch(view, topics)
        self.step_topic = c.resolve(c.LEARNER_STEP, namespace)
        self._names = {method: topic for topic, _, method in topics}
        self.subs = [self._subscribe(*t) for t in topics if t[2] not in OPTIONAL]
        self._optional_topics = [t for t in topics if t[2] in OPTIONAL]
        self.optional = {}  # method -> subscription, while it is worth it
        self.started = self.last_step = time.monotonic()
        node.create_timer(0.5, self._check_optional_readers,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._cpu0 = time.process_time()
        self.log.info(f'viewing {len(self.subs)} topics in namespace {namespace or "/"}')

    def _subscribe(self, topic, msg_type, method):
        import importlib
        from btac_ros.ros.qos import VIEWER_QOS
        package, kind, name = msg_type.split('/')
        return self.node.create_subscription(
            getattr(importlib.import_module(f'{package}.{kind}'), name), topic,
            self._handler(self.handlers[topic], method), VIEWER_QOS)

    def _handler(self, handle, method):
        def on_message(msg):
            try:
                handle(time.time(), msg)
                self.counters.add('messages')
                if method == 'learner_step':
                    self.last_step = time.monotonic()
            except (ValueError, IndexError, TypeError) as exc:
                self.counters.add('bad_messages')
                if self.throttle.due('bad'):
                    self.log.warning(f'message skipped: {exc} (bad so far: '
                                     f'{self.counters["bad_messages"]})')
        return on_message

    def _wanted(self, method, steps):
        """Return whether a reader on this topic is worth its cost to the publisher now."""
        if not steps:
            return True  # no learner/step: the angles and the pose come from here
        if method == 'odometry':  # the simulator computes it only for its readers
            topic = self._names[method]
            return self.node.count_subscribers(topic) > (method in self.optional)
        return False  # learner/step carries the measured and commanded angles

    def _check_optional_readers(self):
        now = time.monotonic()
        if now - self.started < self.ANGLE_WAIT:
            return
        steps = bool(self.node.count_publishers(self.step_topic)) and \
            now - self.last_step < self.ANGLE_WAIT
        for topic, msg_type, method in self._optional_topics:
            wanted = self._wanted(method, steps)
            if wanted and method not in self.optional:
                self.optional[method] = self._subscribe(topic, msg_type, method)
                self.log.info(f'reading {self._names[method]}')
            elif not wanted and method in self.optional:
                self.node.destroy_subscription(self.optional.pop(method))
                self.log.info(f'not reading {self._names[method]}: learner/step carries '
                              'what the view needs from it' if method != 'odometry' else
                              f'not reading {self._names[method]}: nobody else does')

    def waiting(self):
        """Return what the viewer waits for: any message (a graph to show)."""
        return [] if self.counters['messages'] else [
            f'a message on {self.step_topic} or {self._names["measured_joints"]}']

    def close(self):
        self.view.close()
        self.log.info(f'viewed {self.counters["messages"]} messages '
                      f'({self.counters["bad_messages"]} bad), CPU '
                      f'{time.process_time() - self._cpu0:.3f} s')


def main(argv=None):
    argv = sys.argv if argv is None else argv
    from btac_ros.view import session
    parser = argparse.ArgumentParser(prog='viewer', description=SUMMARY)
    session.add_arguments(parser)
    ours = argv[1:argv.index('--ros-args')] if '--ros-args' in argv else argv[1:]
    args = parser.parse_args(ours)
    try:
        # The viewer has options, no parameters: a parameters file has nothing for it.
        check_ros_args(argv[len(ours) + 1:], NAME, ())
    except ParamsFileError as exc:
        sys.stderr.write(f'viewer: {exc}\n')
        return 2
    try:
        rec, view = session.open_view(args)
        if args.bag:
            n = session.replay(args.bag, view, c.viewer_topics(args.namespace))
            view.close()
            print(f'viewer: replayed {n} messages of {args.bag}')
            return 0
    except session.ViewError as exc:
        sys.stderr.write(f'viewer: {exc}\n')
        return 2
    return serve(argv, rec, view, args.namespace)


def serve(argv, rec, view, namespace):
    """Run the node until SIGINT/SIGTERM (the shared runner's spin and clean stop)."""
    import os
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions
    from btac_ros.ros.runner import say_while_waiting, spin_until_stopped
    # The viewer runs only on CPU time that nothing else wants (Linux SCHED_IDLE), so it
    # never slows the learner or the simulator; elsewhere it is niced.
    try:
        os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
    except (AttributeError, OSError):
        os.nice(NICE)
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(NAME, namespace='/' + namespace.strip('/'))
    wrapper = ViewerNode(node, view, namespace)
    try:
        executor = EventsExecutor()
        executor.add_node(node)
        say_while_waiting(node, wrapper)
        spin_until_stopped(executor, wrapper)
    finally:
        wrapper.close()
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
