"""Recording ROS 2 messages as a rosbag2 bag (format version 9, MCAP storage), ROS-free.

The recorder node (:mod:`btac_ros.ros.recorder_node`) hands serialized (CDR) messages to a
:class:`Recording`: a bounded queue and one writer thread, so a slow disk never stalls the
ROS callbacks (a full queue drops the message and counts it). The journal is written with
the ``mcap`` package and the bag with ``rosbags``' public writer: ``metadata.yaml`` and
``<name>.mcap``, each topic with its type, its message definition and hash, and the
publishers' offered QoS profiles, so ``ros2 bag info``/``play``, Foxglove and the rosbags
reader open it.

Crash safety. While recording, ``<name>.mcap`` is a journal: messages collect in an MCAP
chunk that goes to disk (and the file is flushed to the operating system) when it holds
``chunk_bytes`` or its first message is ``flush_interval`` s old. After a kill -9 the
journal is therefore complete up to its last chunk (at most ``flush_interval`` s of messages
are lost) but has no summary and there is no ``metadata.yaml``; :func:`recover` keeps every
complete chunk and writes the bag, as closing does.
"""
import collections
import json
import os
import pathlib
import shutil
import struct
import threading
import time

from btac_ros.control import contract

# Topics recorded by default (contract.BAG_TOPICS): the robot contract (relative names,
# resolved in the root namespace), the simulator's /clock, /diagnostics and the learner's
# per-step values; per topic its type and whether the recorder subscribes reliably, from the
# contract's reader QoS. Sensor topics and /clock are subscribed best effort, so a driver
# publishing with sensor-data QoS is recorded too, and no acknowledgements burden the robot.
DEFAULT_TOPICS = {t.absolute(): (t.type, t.qos.reliable) for t in contract.BAG_TOPICS}
# With ``images``: the camera too (about 230 KB a 320x240 frame).
IMAGE_TOPICS = {t.absolute(): (t.type, t.qos.reliable) for t in (contract.CAMERA_IMAGE,)}
CHUNK_BYTES = 256 * 1024
FLUSH_INTERVAL = 0.5  # s


class RecorderStatus:
    """The recorder's readiness as a JSON file, rewritten whole (atomically) on each change.

    ``subscribed``, ``matched`` (a publisher matched) and ``received`` (a first message in
    the bag) list topics; ``btac record`` and ``btac graph --bag`` wait on it. The file
    first appears at :meth:`start`, once the recorder's default subscriptions exist.
    """

    def __init__(self, path):
        self.path = pathlib.Path(path) if path else None
        self.topics = {'subscribed': [], 'matched': [], 'received': []}
        self.started = False

    def add(self, kind, topic):
        """Record that ``topic`` is now ``kind`` (subscribed, matched or received)."""
        if topic not in self.topics[kind]:
            self.topics[kind].append(topic)
            self.write()

    def start(self):
        """Write the file for the first time: the recorder is ready."""
        self.started = True
        self.write()

    def write(self):
        if self.path is None or not self.started:
            return
        tmp = self.path.with_name(self.path.name + '.tmp')
        tmp.write_text(json.dumps({**self.topics, 'pid': os.getpid()}))
        os.replace(tmp, self.path)


def read_status(path):
    """Return the status dict of a :class:`RecorderStatus` file, or None before it exists."""
    try:
        return json.loads(pathlib.Path(path).read_text())
    except FileNotFoundError:
        return None


def qos_profile(history, depth, reliability, durability, deadline_ns, lifespan_ns,
                liveliness, lease_ns, avoid_ros_namespace_conventions):
    """Return a rosbags Qos from the values of a ROS QoS profile (enums as integers).

    rclpy's policy enums and rosbag2's metadata (format 9) use the same integers; durations
    are nanoseconds (2**63 - 1 is rclpy's 'infinite', stored as rosbag2 stores it).
    """
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, \
        QosReliability, QosTime

    def span(ns):
        return QosTime(*divmod(int(ns), 1_000_000_000))
    return Qos(QosHistory(int(history)), int(depth), QosReliability(int(reliability)),
               QosDurability(int(durability)), span(deadline_ns), span(lifespan_ns),
               QosLiveliness(int(liveliness)), span(lease_ns),
               bool(avoid_ros_namespace_conventions))


def adapted_qos(offered):
    """Return (reliable, transient_local) of a subscription that matches every ``offered``.

    As ``ros2 bag record`` does: reliable only if every publisher is reliable, transient
    local only if every publisher is (so a late recorder still gets their latched data).
    """
    from rosbags.interfaces import QosDurability, QosReliability
    if not offered:
        return True, False
    return (all(q.reliability == QosReliability.RELIABLE for q in offered),
            all(q.durability == QosDurability.TRANSIENT_LOCAL for q in offered))


_STORE = []


def _store():
    """Return rosbags' typestore of ROS 2 Jazzy's message packages (made once)."""
    if not _STORE:
        from rosbags.typesys import get_typestore, Stores
        _STORE.append(get_typestore(Stores.ROS2_JAZZY))
    return _STORE[0]


def known_type(msgtype):
    """Return True when rosbags knows ``msgtype`` (ROS 2 Jazzy's message packages)."""
    return msgtype in _store().types


def qos_values(qos):
    """Return the plain integers of a rosbags Qos (the inverse of :func:`qos_profile`)."""
    def ns(span):
        return int(span.sec) * 1_000_000_000 + int(span.nsec)
    return [qos.history.value, int(qos.depth), qos.reliability.value, qos.durability.value,
            ns(qos.deadline), ns(qos.lifespan), qos.liveliness.value,
            ns(qos.liveliness_lease_duration), bool(qos.avoid_ros_namespace_conventions)]


class BagWriter:
    """A rosbag2 v9 MCAP bag being recorded; topics are added before their first message.

    While recording, ``<bag>/<name>.mcap`` is a journal written with the ``mcap`` package's
    writer: chunks of ``chunk_bytes``, each on disk (flushed to the OS) once it is full or
    its first message is ``flush_interval`` s old. :meth:`close` (or :func:`recover`, after
    a kill) turns the journal into the bag through rosbags' public writer, which adds the
    summary and ``metadata.yaml``.
    """

    def __init__(self, path, chunk_bytes=CHUNK_BYTES, flush_interval=FLUSH_INTERVAL,
                 clock=time.monotonic):
        from mcap.writer import CompressionType, Writer
        self.path = pathlib.Path(path)
        self.flush_interval = float(flush_interval)
        self.clock = clock
        self.path.mkdir(parents=True)
        self.stream = open(self.mcap_path, 'xb')
        self.journal = Writer(self.stream, chunk_size=int(chunk_bytes),
                              compression=CompressionType.NONE)
        self.journal.start(profile='ros2', library='btac_ros')
        self.schemas = {}
        self.connections = {}
        self.counts = {}
        self.chunk_started = None
        self.written = self.stream.tell()

    @property
    def mcap_path(self):
        return self.path / f'{self.path.name}.mcap'

    def add_topic(self, topic, msgtype, offered=(), msgdef=None, rihs01=None):
        """Add ``topic`` of ``msgtype`` with the publishers' ``offered`` rosbags Qos list."""
        if topic in self.connections:
            return
        if msgdef is None:
            store = _store()
            msgdef, _ = store.generate_msgdef(msgtype, ros_version=2)
            rihs01 = store.hash_rihs01(msgtype)
        if msgtype not in self.schemas:
            self.schemas[msgtype] = self.journal.register_schema(
                msgtype, 'ros2msg', msgdef.encode())
        meta = {'rihs01': rihs01 or '',
                'offered_qos_profiles': json.dumps([qos_values(q) for q in offered])}
        self.connections[topic] = self.journal.register_channel(
            topic, 'cdr', self.schemas[msgtype], meta)
        self.counts[topic] = 0

    def write(self, topic, timestamp_ns, data):
        """Write one serialized message of an added topic, received at ``timestamp_ns``."""
        if self.chunk_started is None:
            self.chunk_started = self.clock()
        self.journal.add_message(self.connections[topic], int(timestamp_ns), bytes(data),
                                 int(timestamp_ns))
        self.counts[topic] += 1
        if self.stream.tell() != self.written:  # the message completed a chunk
            self.stream.flush()
            self.written = self.stream.tell()
            self.chunk_started = None

    def flush_due(self):
        """Write the open chunk to disk if its first message is ``flush_interval`` s old."""
        if self.chunk_started is not None \
                and self.clock() - self.chunk_started >= self.flush_interval:
            self.journal.flush()
            self.written = self.stream.tell()
            self.chunk_started = None

    def close(self):
        """Finish the journal, then write the bag (summary, ``metadata.yaml``) from it."""
        self.journal.finish()
        self.stream.close()
        finalize(self.path)


class Recording:
    """A bag written by one thread from a bounded queue; ``put`` never blocks.

    The queue is a deque that the writer thread empties every ``poll`` s, so a message
    costs the receiving thread one append (no lock hand-over, no wake-up per message).
    """

    def __init__(self, writer, queue_size, poll=0.02):
        self.writer = writer
        self.queue_size = int(queue_size)
        self.poll = float(poll)
        self.dropped = 0
        self.error = None
        self._items = collections.deque()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name='bag-writer', daemon=True)
        self._thread.start()

    def add_topic(self, topic, msgtype, offered=(), msgdef=None, rihs01=None):
        """Queue a new topic; it is added before any message of it that is put later."""
        self._items.append(('topic', topic, msgtype, tuple(offered), msgdef, rihs01))

    def put(self, topic, timestamp_ns, data):
        """Queue a message; return False (and count it) when the queue is full."""
        if len(self._items) >= self.queue_size:
            self.dropped += 1
            return False
        self._items.append(('msg', topic, timestamp_ns, data))
        return True

    def _drain(self):
        items, writer = self._items, self.writer
        while items:
            item = items.popleft()
            try:
                if item[0] == 'msg':
                    writer.write(item[1], item[2], item[3])
                else:
                    writer.add_topic(*item[1:])
            except Exception as exc:  # noqa: BLE001 - reported by close(); keep draining
                self.error = exc

    def _run(self):
        while not self._stop.wait(self.poll):
            self._drain()
            try:
                self.writer.flush_due()
            except Exception as exc:  # noqa: BLE001 - reported by close()
                self.error = exc
        self._drain()

    def close(self):
        """Write what is queued, then close the bag; return the message counts per topic."""
        self._stop.set()
        self._thread.join()
        self.writer.close()
        if self.error is not None:
            raise self.error
        return dict(self.writer.counts)


# -- from the journal to the bag ---------------------------------------------------------

def journal_records(path):
    """Yield the complete records of a journal, cut or whole, one at a time.

    ``('channel', id, (topic, msgtype, msgdef, rihs01, [rosbags Qos]))`` before the messages
    of that channel (again in a closed journal's summary), then ``('message', channel id,
    log time ns, data)`` in file order. Read with the ``mcap`` package's stream reader, so
    memory stays one record; a record or chunk cut short by a kill, and everything after it,
    are left out.
    """
    from mcap.exceptions import EndOfFile, InvalidMagic
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    schemas = {}
    with open(path, 'rb') as f:
        try:
            for record in StreamReader(f).records:
                if isinstance(record, Schema):
                    schemas[record.id] = (record.name, record.data.decode())
                elif isinstance(record, Channel):
                    name, text = schemas[record.schema_id]
                    offered = [qos_profile(*v) for v in
                               json.loads(record.metadata.get('offered_qos_profiles', '[]'))]
                    yield 'channel', record.id, (record.topic, name, text,
                                                 record.metadata.get('rihs01') or None, offered)
                elif isinstance(record, Message):
                    yield 'message', record.channel_id, record.log_time, record.data
        except (EndOfFile, struct.error):
            return  # a record cut short by the kill: the reader stops there
        except InvalidMagic as exc:
            raise ValueError(f'{path}: not an MCAP file') from exc


def finalize(bag):
    """Write the bag ``bag`` from its journal through rosbags' writer; return the counts.

    The messages go in as they are (CDR bytes, receive times, the offered QoS), so the
    result opens in ``ros2 bag``, Foxglove and rosbags' reader. Streamed record by record:
    the memory it takes does not grow with the recording.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_types_from_msg, get_typestore, Stores
    bag = pathlib.Path(bag)
    journal = bag / f'{bag.name}.mcap'
    tmp = bag / '.bag'
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    counts, topics = {}, {}
    with Writer(tmp / bag.name, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {}
        for kind, cid, *rest in journal_records(journal):
            if kind == 'message':
                writer.write(connections[cid], *rest)
                counts[topics[cid]] += 1
                continue
            if cid in connections:
                continue  # the summary section repeats the channels
            topic, msgtype, text, rihs01, offered = rest[0]
            if rihs01 is None:
                store = get_typestore(Stores.EMPTY)
                store.register(get_types_from_msg(text, msgtype))
                rihs01 = store.hash_rihs01(msgtype)
            connections[cid] = writer.add_connection(topic, msgtype, msgdef=text,
                                                     rihs01=rihs01,
                                                     offered_qos_profiles=offered)
            topics[cid] = topic
            counts[topic] = 0
    os.replace(tmp / bag.name / f'{bag.name}.mcap', journal)
    os.replace(tmp / bag.name / 'metadata.yaml', bag / 'metadata.yaml')
    shutil.rmtree(tmp)
    return counts


def recover(bag):
    """Finish a bag whose recorder was killed: keep every complete chunk; return counts.

    The cut journal is kept beside the bag as ``<name>.mcap.cut``; the bag has its summary
    and ``metadata.yaml`` (as ``ros2 bag reindex`` would give).
    """
    bag = pathlib.Path(bag)
    cut = sorted(bag.glob('*.mcap'))
    if (bag / 'metadata.yaml').exists() or len(cut) != 1:
        raise ValueError(f'{bag}: not a cut bag (expected one .mcap and no metadata.yaml)')
    journal = bag / f'{bag.name}.mcap'
    if cut[0] != journal:
        os.replace(cut[0], journal)
    shutil.copyfile(journal, journal.with_suffix('.mcap.cut'))
    return finalize(bag)


# -- reading -----------------------------------------------------------------------------

def read_topics(bag, topics=None):
    """Return {topic: (msgtype, [(receive time ns, message), ...])} of a bag (rosbags).

    ``topics``: names to read (default: all). Works on any rosbag2 bag, e.g. one
    recorded by ``ros2 bag record``.
    """
    from rosbags.highlevel import AnyReader
    out = {}
    with AnyReader([pathlib.Path(bag)], default_typestore=_store()) as reader:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        for c in conns:
            out.setdefault(c.topic, (c.msgtype, []))
        for conn, t, raw in reader.messages(connections=conns):
            out[conn.topic][1].append((t, reader.deserialize(raw, conn.msgtype)))
    return out


def mcap_bytes(bag):
    """Return the size in bytes of the bag's storage files."""
    return sum(p.stat().st_size for p in pathlib.Path(bag).glob('*.mcap'))


def looks_like_bag(path):
    """Return True for a folder with metadata.yaml or a .mcap file."""
    path = pathlib.Path(path)
    return path.is_dir() and ((path / 'metadata.yaml').exists() or any(path.glob('*.mcap')))
