"""Recorder node: topics into a rosbag2 bag (format 9, MCAP storage), without ``ros2 bag``.

Subscribes each topic with a serialized (raw) subscription and hands the CDR bytes, with
the wall-clock receive time, to :class:`btac_ros.control.bag.Recording` (bounded queue,
one writer thread). The default topics (``btac_ros.control.bag.DEFAULT_TOPICS``) have known
types and are subscribed at once; any other topic is subscribed when the ROS graph shows a
publisher of it, with a QoS that matches every publisher (as ``ros2 bag record``). Each
topic's offered QoS profiles are recorded. SIGINT/SIGTERM close the bag (summary and
``metadata.yaml``); after a kill -9, ``btac record --recover`` restores the bag up to its
last written chunk.
"""
import importlib
import os
import sys
import time

from btac_ros.control import contract as c
from btac_ros.control.bag import adapted_qos, BagWriter, DEFAULT_TOPICS, IMAGE_TOPICS, \
    known_type, qos_profile, RecorderStatus, Recording
from btac_ros.control.recorder_config import RecorderConfig
from btac_ros.core.settings import param_table

NAME = c.RECORDER_NODE
THROTTLE = 5.0
RECORDER_PARAMS = param_table(RecorderConfig)
MATCH_PERIOD = 0.05  # s between looks at the subscriptions' publisher counts


def message_class(msgtype):
    """Return the Python class of ``pkg/msg/Name`` (ImportError/AttributeError if absent)."""
    pkg, _, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


def offered_profiles(infos, msgtype):
    """Return the rosbags Qos of each publisher endpoint in ``infos`` of ``msgtype``."""
    out = []
    for info in infos:
        if info.topic_type != msgtype:
            continue
        q = info.qos_profile
        out.append(qos_profile(q.history, q.depth, q.reliability, q.durability,
                               q.deadline.nanoseconds, q.lifespan.nanoseconds, q.liveliness,
                               q.liveliness_lease_duration.nanoseconds,
                               q.avoid_ros_namespace_conventions))
    return out


class RecorderNode:
    """The recorder: a thin ROS shell around :class:`btac_ros.control.bag.Recording`."""

    def __init__(self, node, cfg):
        from rclpy.clock import Clock, ClockType
        self.node = node
        self.cfg = cfg
        self.log = node.get_logger()
        if cfg.nice:
            os.nice(cfg.nice)
        self.done = False
        self.on_done = None
        self.recording = Recording(BagWriter(cfg.out, cfg.chunk_bytes, cfg.flush_interval),
                                   cfg.queue_size)
        self.types = {}  # topic -> message type, once subscribed
        self.added = set()  # topics whose connection is in the bag
        self.subs = []
        self.unmatched = {}  # topic -> subscription without a publisher so far
        self._dropped_logged = 0
        self.status = RecorderStatus(cfg.status_path)
        known = {**DEFAULT_TOPICS, **IMAGE_TOPICS}
        names = (cfg.topics or tuple(DEFAULT_TOPICS)) + (tuple(IMAGE_TOPICS) if cfg.images
                                                         else ())
        self.pending = []
        for name in names:
            topic = node.resolve_topic_name(name)
            if topic in known and topic not in self.types:
                msgtype, reliable = known[topic]
                self._subscribe(topic, msgtype, reliable, False)
            elif topic not in self.pending:
                self.pending.append(topic)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        node.create_timer(cfg.discovery_period, self._on_timer, clock=steady)
        node.create_timer(MATCH_PERIOD, self._on_match_timer, clock=steady)
        self._cpu0 = time.process_time()
        self.status.start()
        self.log.info(f'recording to {cfg.out}: {len(self.types)} topics subscribed, '
                      f'{len(self.pending)} waiting for a publisher (pid {os.getpid()})')

    def _subscribe(self, topic, msgtype, reliable, transient_local):
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        try:
            cls = message_class(msgtype)
        except (ImportError, AttributeError, ValueError):
            self.log.warning(f'{topic}: type {msgtype} is not installed; not recorded')
            return False
        if not known_type(msgtype):
            self.log.warning(f'{topic}: type {msgtype} has no definition in rosbags; '
                             'not recorded')
            return False
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=1000,
            reliability=ReliabilityPolicy.RELIABLE if reliable
            else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if transient_local
            else DurabilityPolicy.VOLATILE)
        sub = self.node.create_subscription(
            cls, topic, lambda data, topic=topic: self._on_message(topic, data), qos, raw=True)
        self.subs.append(sub)
        self.unmatched[topic] = sub
        self.types[topic] = msgtype
        self.status.add('subscribed', topic)
        self.log.info(f'recording {topic} ({msgtype}, '
                      f'{"reliable" if reliable else "best effort"})')
        return True

    def _on_message(self, topic, data):
        stamp = time.time_ns()
        if topic not in self.added:
            # The first message: the graph knows its publishers now; record their QoS.
            msgtype = self.types[topic]
            self.recording.add_topic(topic, msgtype, offered_profiles(
                self.node.get_publishers_info_by_topic(topic), msgtype))
            self.added.add(topic)
            self.status.add('received', topic)
        self.recording.put(topic, stamp, data)

    def _on_match_timer(self):
        for topic, sub in list(self.unmatched.items()):
            count = sub.get_publisher_count()
            if count:
                del self.unmatched[topic]
                self.status.add('matched', topic)
                self.log.info(f'{topic}: {count} publisher(s) matched')

    def _on_timer(self):
        if self.recording.dropped > self._dropped_logged:
            self._dropped_logged = self.recording.dropped
            self.log.warning(f'writer queue full: {self.recording.dropped} messages dropped '
                             'so far', throttle_duration_sec=THROTTLE)
        for topic in list(self.pending):
            infos = self.node.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            types = sorted({i.topic_type for i in infos})
            if len(types) > 1:
                self.log.warning(f'{topic}: publishers of several types {types}; not recorded',
                                 throttle_duration_sec=THROTTLE)
                continue
            reliable, transient = adapted_qos(offered_profiles(infos, types[0]))
            self.pending.remove(topic)
            self._subscribe(topic, types[0], reliable, transient)

    def waiting(self):
        """Return what the recorder waits for while no message arrived (a graph to record)."""
        if self.added:
            return []
        return [f'a message on any of {", ".join(sorted({*self.unmatched, *self.pending}))}']

    def close(self):
        """Write what is queued, close the bag (summary, metadata.yaml), log the counts."""
        import resource
        counts = self.recording.close()
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux
        self.log.info(f'bag closed: {sum(counts.values())} messages on {len(counts)} topics '
                      f'in {self.cfg.out}; {self.recording.dropped} dropped; CPU '
                      f'{time.process_time() - self._cpu0:.3f} s since start-up; peak '
                      f'memory {peak:.1f} MB')


SUMMARY = 'Topic recorder writing a rosbag2 bag, MCAP storage (btac_ros).'


def make(node, cfg):
    """Return the recorder node's shell on ``node``."""
    return RecorderNode(node, cfg)


def main(argv=None):
    argv = sys.argv if argv is None else argv
    from btac_ros.ros.runner import run_node
    return run_node(argv, NAME, RECORDER_PARAMS, RecorderConfig, make, 'recorder', SUMMARY)


if __name__ == '__main__':
    sys.exit(main())
