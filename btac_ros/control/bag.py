"""Recording ROS 2 messages as a rosbag2 bag (format version 9, MCAP storage), ROS-free.

The recorder node (:mod:`btac_ros.ros.recorder_node`) hands serialized (CDR) messages to a
:class:`Recording`: a bounded queue and one writer thread, so a slow disk never stalls the
ROS callbacks (a full queue drops the message and counts it). The bag is written with the
``rosbags`` library: ``metadata.yaml`` and ``<name>.mcap``, each topic with its type, its
message definition and hash, and the publishers' offered QoS profiles, so ``ros2 bag
info``/``play``, Foxglove and the rosbags reader open it.

Crash safety. Messages collect in an MCAP chunk that goes to disk (and the file is flushed
to the operating system) when it holds ``chunk_bytes`` or its first message is
``flush_interval`` s old. After a kill -9 the ``.mcap`` is therefore complete up to its last
chunk (at most ``flush_interval`` s of messages are lost) but has no summary, footer or
``metadata.yaml``; :func:`recover` keeps every complete chunk and rewrites the bag whole.
"""
import collections
from dataclasses import dataclass
import os
import pathlib
import shutil
import struct
import threading
import time

from btac_ros.control import contract
from btac_ros.core.settings import check, is_finite_number, setting

# Topics recorded by default: the robot contract (relative names, resolved in the root
# namespace), the simulator's /clock, /diagnostics and the learner's per-step values.
# Per topic: type and whether the recorder subscribes reliably. Sensor topics are
# subscribed best effort, so a driver publishing with sensor-data QoS is recorded too, and
# so is /clock (a stream like them): no acknowledgements for the robot's side to serve.
DEFAULT_TOPICS = {t.absolute(): (t.type, reliable) for t, reliable in (
    (contract.JOINT_STATES, False), (contract.WHEEL_ENCODER, False),
    (contract.COMMANDS, True), (contract.CLOCK, False), (contract.DIAGNOSTICS, True),
    (contract.REWARD, True), (contract.DISTANCE, True))}
CHUNK_BYTES = 256 * 1024
FLUSH_INTERVAL = 0.5  # s
MCAP_MAGIC = b'\x89MCAP0\r\n'


@dataclass(frozen=True)
class RecorderConfig:
    """Recorder node settings."""

    out: str = setting('', 'bag folder to create (must not exist yet)')
    topics: tuple = setting((), 'topics to record (absolute or relative names); empty: the '
                                'contract topics, /clock, /diagnostics, /learner/reward and '
                                '/learner/distance')
    queue_size: int = setting(10000, 'messages waiting for the writer thread at most; more '
                                     'are dropped and counted')
    chunk_bytes: int = setting(CHUNK_BYTES, 'MCAP chunk size in bytes: a full chunk is '
                                            'written to disk')
    flush_interval: float = setting(FLUSH_INTERVAL, 'a chunk whose first message is this '
                                                    'many s old is written to disk (the most '
                                                    'a kill -9 loses)')
    discovery_period: float = setting(0.5, 'wall-clock s between looks at the ROS graph for '
                                           'the types of topics not recorded by default')
    nice: int = setting(10, 'niceness added to the recorder process (0-19): where the CPU is '
                            'short it yields to the learner and the driver, and catches up '
                            'from its queue')

    def __post_init__(self):
        check(isinstance(self.out, str) and self.out, 'out', 'must name the bag folder')
        check(not os.path.exists(self.out), 'out', f'{self.out!r} exists already')
        topics = tuple(self.topics or ())
        check(all(isinstance(t, str) and t.strip('/') for t in topics), 'topics',
              f'must be topic names, got {list(topics)!r}')
        object.__setattr__(self, 'topics', topics)
        for name, low, high in (('queue_size', 1, None), ('chunk_bytes', 1024, None),
                                ('nice', 0, 19)):
            value = getattr(self, name)
            check(isinstance(value, int) and not isinstance(value, bool) and value >= low
                  and (high is None or value <= high), name,
                  f'must be an integer >= {low}' + (f' and <= {high}' if high else '')
                  + f', got {value!r}')
        for name in ('flush_interval', 'discovery_period'):
            value = getattr(self, name)
            check(is_finite_number(value) and value > 0, name,
                  f'must be a finite number > 0, got {value!r}')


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


def _chunked_writer_class(chunk_bytes):
    """Return a rosbags Writer class whose MCAP chunks are ``chunk_bytes`` and flushed."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.storage_mcap import McapWriter

    class ChunkedMcapWriter(McapWriter):
        # Departure from rosbags' writer (1 MiB chunks, left in Python's file buffer):
        # smaller chunks, each flushed to the OS once written, so a killed recorder leaves
        # every written chunk on disk.
        def write(self, connection, timestamp, data):
            super().write(connection, timestamp, data)
            if self.chunk.bio.tell() >= chunk_bytes:
                self.close_chunk()

        def close_chunk(self):
            super().close_chunk()
            self.bio.flush()

    class ChunkedWriter(Writer):
        STORAGE_PLUGINS = {**Writer.STORAGE_PLUGINS, StoragePlugin.MCAP: ChunkedMcapWriter}

    return ChunkedWriter


class BagWriter:
    """A rosbag2 v9 MCAP bag being written; topics are added before their first message."""

    def __init__(self, path, chunk_bytes=CHUNK_BYTES, flush_interval=FLUSH_INTERVAL,
                 clock=time.monotonic):
        from rosbags.rosbag2 import StoragePlugin
        self.path = pathlib.Path(path)
        self.flush_interval = float(flush_interval)
        self.clock = clock
        self.writer = _chunked_writer_class(int(chunk_bytes))(
            self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.connections = {}
        self.counts = {}
        self.chunk_started = None

    @property
    def mcap_path(self):
        return self.path / f'{self.path.name}.mcap'

    def add_topic(self, topic, msgtype, offered=(), msgdef=None, rihs01=None):
        """Add ``topic`` of ``msgtype`` with the publishers' ``offered`` rosbags Qos list."""
        if topic in self.connections:
            return
        store = _store() if msgdef is None else None
        self.connections[topic] = self.writer.add_connection(
            topic, msgtype, typestore=store, msgdef=msgdef, rihs01=rihs01,
            offered_qos_profiles=list(offered))
        self.counts[topic] = 0

    def write(self, topic, timestamp_ns, data):
        """Write one serialized message of an added topic, received at ``timestamp_ns``."""
        if self.chunk_started is None:
            self.chunk_started = self.clock()
        self.writer.write(self.connections[topic], int(timestamp_ns), data)
        self.counts[topic] += 1
        if not self.writer.storage.chunk.msgs:  # the write completed a chunk
            self.chunk_started = None

    def flush_due(self):
        """Write the open chunk to disk if its first message is ``flush_interval`` s old."""
        if self.chunk_started is not None \
                and self.clock() - self.chunk_started >= self.flush_interval:
            self.writer.storage.close_chunk()
            self.chunk_started = None

    def close(self):
        """Write the last chunk, the MCAP summary and ``metadata.yaml``."""
        self.writer.close()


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


# -- recovery of a bag whose recorder was killed -----------------------------------------

def _string(buf, pos):
    (n,) = struct.unpack_from('<I', buf, pos)
    return bytes(buf[pos + 4:pos + 4 + n]).decode(), pos + 4 + n


def _records(buf, pos=0):
    """Yield (opcode, body) of each complete MCAP record from ``pos``; stop at a cut one."""
    while pos + 9 <= len(buf):
        op = buf[pos]
        (size,) = struct.unpack_from('<Q', buf, pos + 1)
        end = pos + 9 + size
        if end > len(buf):
            return
        yield op, buf[pos + 9:end]
        pos = end


def _chunk_records(body):
    from rosbags.rosbag2.storage_mcap import decompress
    _, _, size, crc = struct.unpack_from('<QQQI', body, 0)
    compression, pos = _string(body, 28)
    (length,) = struct.unpack_from('<Q', body, pos)
    data = bytes(body[pos + 8:pos + 8 + length])
    return _records(memoryview(decompress(data, compression, size, crc)))


def read_cut_mcap(path):
    """Return (schemas, channels, messages) of every complete record in a cut ``.mcap``.

    schemas: {id: (name, encoding, text)}; channels: {id: (topic, schema id, metadata)};
    messages: [(channel id, log time ns, data)], in file order. A chunk cut short (the
    recorder was killed while writing it) and everything after it are left out.
    """
    buf = memoryview(pathlib.Path(path).read_bytes())
    if bytes(buf[:8]) != MCAP_MAGIC:
        raise ValueError(f'{path}: not an MCAP file')
    schemas, channels, messages = {}, {}, []

    def take(op, body):
        if op == 0x03:
            (sid,) = struct.unpack_from('<H', body, 0)
            name, pos = _string(body, 2)
            encoding, pos = _string(body, pos)
            (n,) = struct.unpack_from('<I', body, pos)
            schemas[sid] = (name, encoding, bytes(body[pos + 4:pos + 4 + n]).decode())
        elif op == 0x04:
            cid, sid = struct.unpack_from('<HH', body, 0)
            topic, pos = _string(body, 4)
            _, pos = _string(body, pos)  # message encoding: cdr
            (n,) = struct.unpack_from('<I', body, pos)
            meta, end, pos = {}, pos + 4 + n, pos + 4
            while pos < end:
                key, pos = _string(body, pos)
                meta[key], pos = _string(body, pos)
            channels[cid] = (topic, sid, meta)
        elif op == 0x05:
            cid, _, log_time, _ = struct.unpack_from('<HIQQ', body, 0)
            messages.append((cid, log_time, bytes(body[22:])))

    for op, body in _records(buf, 8):
        if op == 0x06:
            for inner in _chunk_records(body):
                take(*inner)
        else:
            take(op, body)
    return schemas, channels, messages


def recover(bag):
    """Rewrite a bag whose recorder was killed: keep every complete chunk; return counts.

    The cut ``.mcap`` is kept beside the new one as ``<name>.mcap.cut``; the new bag has
    its summary and ``metadata.yaml`` (as ``ros2 bag reindex`` would give).
    """
    from rosbags.rosbag2.metadata import parse_qos
    from rosbags.typesys import get_types_from_msg, get_typestore, Stores
    bag = pathlib.Path(bag)
    cut = sorted(bag.glob('*.mcap'))
    if (bag / 'metadata.yaml').exists() or len(cut) != 1:
        raise ValueError(f'{bag}: not a cut bag (expected one .mcap and no metadata.yaml)')
    cut = cut[0]
    schemas, channels, messages = read_cut_mcap(cut)
    tmp = bag / '.recover'
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    writer = BagWriter(tmp / cut.stem)
    for cid, (topic, sid, meta) in sorted(channels.items()):
        name, _, text = schemas[sid]
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(text, name))
        writer.add_topic(topic, name, parse_qos(meta.get('offered_qos_profiles', '')),
                         msgdef=text, rihs01=store.hash_rihs01(name))
    topic_of = {cid: ch[0] for cid, ch in channels.items()}
    for cid, log_time, data in messages:
        writer.write(topic_of[cid], log_time, data)
    writer.close()
    os.replace(cut, cut.with_suffix('.mcap.cut'))
    os.replace(writer.mcap_path, bag / cut.name)
    os.replace(writer.path / 'metadata.yaml', bag / 'metadata.yaml')
    shutil.rmtree(tmp)
    return dict(writer.counts)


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
