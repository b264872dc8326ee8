"""The bag writer without ROS: format, chunk policy, QoS, bounded queue, recovery of a cut bag."""
import contextlib
import io
import struct
import threading
import time

import pytest
import yaml

from btac_ros.control import bag
from btac_ros.control.recorder_config import RecorderConfig
from btac_ros.core.settings import ConfigError

FLOAT64 = 'std_msgs/msg/Float64'
INFINITE = 2**63 - 1


def serialized(value):
    store = bag._store()
    return bytes(store.serialize_cdr(store.types[FLOAT64](data=float(value)), FLOAT64))


def reliable_qos():
    return bag.qos_profile(1, 10, 1, 2, INFINITE, INFINITE, 1, INFINITE, False)


def write_bag(path, n, chunk_bytes=2048, **kw):
    writer = bag.BagWriter(path, chunk_bytes=chunk_bytes, **kw)
    writer.add_topic('/values', FLOAT64, [reliable_qos()])
    for i in range(n):
        writer.write('/values', 1_000_000_000 + i, serialized(i))
    return writer


def values(path):
    return [m.data for _, m in bag.read_topics(path)['/values'][1]]


def test_bag_is_rosbag2_v9_mcap_with_types_qos_and_counts(tmp_path):
    write_bag(tmp_path / 'b', 300).close()
    info = yaml.safe_load((tmp_path / 'b' / 'metadata.yaml').read_text())
    info = info['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['b.mcap'] and (tmp_path / 'b' / 'b.mcap').exists()
    (topic,) = info['topics_with_message_count']
    assert topic['message_count'] == 300 and info['message_count'] == 300
    meta = topic['topic_metadata']
    assert meta['name'] == '/values' and meta['type'] == FLOAT64
    assert meta['serialization_format'] == 'cdr'
    assert meta['type_description_hash'].startswith('RIHS01_')
    (qos,) = meta['offered_qos_profiles']
    assert qos['reliability'] == 'reliable' and qos['durability'] == 'volatile'
    assert qos['depth'] == 10 and qos['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
    assert values(tmp_path / 'b') == [float(i) for i in range(300)]


def test_chunks_are_written_when_full_and_when_old(tmp_path):
    now = [0.0]
    writer = write_bag(tmp_path / 'b', 0, chunk_bytes=10_000, flush_interval=0.5,
                       clock=lambda: now[0])
    size0 = writer.mcap_path.stat().st_size
    writer.write('/values', 1, serialized(1))
    writer.flush_due()
    assert writer.mcap_path.stat().st_size == size0  # young chunk: still in memory
    now[0] = 0.6
    writer.flush_due()
    size1 = writer.mcap_path.stat().st_size
    assert size1 > size0  # old enough: on disk
    for i in range(400):  # 17 kB: a chunk closes by size without the clock moving
        writer.write('/values', 2 + i, serialized(i))
    assert writer.mcap_path.stat().st_size > size1 + 8000
    writer.close()


def complete_chunk_messages(journal, cut):
    """Return how many messages lie in the journal's chunks that end before byte ``cut``.

    The chunk ends come from walking the records' 9-byte headers by hand; the messages per
    chunk from the mcap package's reader.
    """
    from mcap.exceptions import EndOfFile
    from mcap.records import Chunk, Message
    from mcap.stream_reader import breakup_chunk, StreamReader
    ends, pos = [], 8
    while pos + 9 <= len(journal):
        (size,) = struct.unpack_from('<Q', journal, pos + 1)
        if journal[pos] == 0x06:
            ends.append(pos + 9 + size)
        pos += 9 + size
    chunks = []
    with contextlib.suppress(EndOfFile):  # an open journal has no footer yet
        for record in StreamReader(io.BytesIO(journal), emit_chunks=True).records:
            if isinstance(record, Chunk):
                chunks.append(record)
    assert len(chunks) == len(ends) > 3
    return sum(isinstance(r, Message) for c, end in zip(chunks, ends) if end <= cut
               for r in breakup_chunk(c))


@pytest.mark.parametrize('cut_at', [0.05, 0.3, 0.55, 0.8])
def test_recover_keeps_every_complete_chunk(tmp_path, cut_at):
    writer = write_bag(tmp_path / 'full', 1000)    # killed: the journal, never closed
    journal = writer.mcap_path.read_bytes()
    cut = tmp_path / 'cut'
    cut.mkdir()
    (cut / 'cut.mcap').write_bytes(journal[:int(len(journal) * cut_at)])
    expected = complete_chunk_messages(journal, int(len(journal) * cut_at))
    assert 0 < expected < 1000
    counts = bag.recover(cut)
    # Every message of every complete chunk, in order; nothing of the chunk cut short.
    assert values(cut) == [float(i) for i in range(expected)]
    assert counts == {'/values': expected}
    assert (cut / 'cut.mcap.cut').exists()
    info = yaml.safe_load((cut / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['message_count'] == expected
    qos = info['topics_with_message_count'][0]['topic_metadata']['offered_qos_profiles']
    assert qos[0]['reliability'] == 'reliable'


def test_a_file_that_is_not_mcap_is_refused(tmp_path):
    (tmp_path / 'b').mkdir()
    (tmp_path / 'b' / 'b.mcap').write_bytes(b'not a bag at all')
    with pytest.raises(ValueError, match='not an MCAP file'):
        bag.recover(tmp_path / 'b')


def test_recover_refuses_a_closed_bag(tmp_path):
    write_bag(tmp_path / 'b', 10).close()
    with pytest.raises(ValueError, match='not a cut bag'):
        bag.recover(tmp_path / 'b')


def test_adapted_qos_follows_ros2_bag():
    best_effort = bag.qos_profile(1, 5, 2, 2, INFINITE, INFINITE, 1, INFINITE, False)
    latched = bag.qos_profile(1, 1, 1, 1, INFINITE, INFINITE, 1, INFINITE, False)
    assert bag.adapted_qos([reliable_qos()]) == (True, False)
    assert bag.adapted_qos([reliable_qos(), best_effort]) == (False, False)
    assert bag.adapted_qos([latched]) == (True, True)
    assert bag.adapted_qos([latched, reliable_qos()]) == (True, False)


class BlockingWriter:
    """A writer whose first write waits for ``release``."""

    flush_interval = 0.5

    def __init__(self):
        self.release = threading.Event()
        self.counts = {}

    def add_topic(self, topic, *args):
        self.counts[topic] = 0

    def write(self, topic, t, data):
        self.release.wait(10)
        self.counts[topic] += 1

    def flush_due(self):
        pass

    def close(self):
        pass


def test_recording_never_blocks_a_full_queue_drops_and_counts():
    writer = BlockingWriter()
    rec = bag.Recording(writer, queue_size=5)
    rec.add_topic('/x', FLOAT64)
    rec.put('/x', 0, b'')
    deadline = time.monotonic() + 5
    while rec._items and time.monotonic() < deadline:  # the writer takes it, then sticks
        time.sleep(0.01)
    results = [rec.put('/x', i, b'') for i in range(1, 50)]
    assert results == [True] * 5 + [False] * 44 and rec.dropped == 44
    writer.release.set()
    assert rec.close() == {'/x': 50 - rec.dropped}


@pytest.mark.parametrize('field,value', [('out', ''), ('queue_size', 0), ('chunk_bytes', 10),
                                         ('flush_interval', 0.0), ('topics', ('',)),
                                         ('nice', -1), ('nice', 20)])
def test_bad_recorder_config_names_the_field(tmp_path, field, value):
    values_ = {'out': str(tmp_path / 'new'), field: value}
    with pytest.raises(ConfigError, match=f"'{field}'"):
        RecorderConfig(**values_)


def test_recorder_config_refuses_an_existing_bag(tmp_path):
    with pytest.raises(ConfigError, match="'out'.*exists"):
        RecorderConfig(out=str(tmp_path))


def test_closing_a_bag_takes_memory_that_does_not_grow_with_the_recording(tmp_path):
    import tracemalloc
    data = b'\0' * 2048   # a joint state's size and more; finalize copies the bytes as they are
    peaks = {}
    for n in (1500, 6000):
        writer = write_bag(tmp_path / f'b{n}', 0, chunk_bytes=64 * 1024)
        for i in range(n):
            writer.write('/values', i, data)
        writer.journal.finish()
        writer.stream.close()
        tracemalloc.start()
        counts = bag.finalize(tmp_path / f'b{n}')
        peaks[n] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert counts == {'/values': n}
    # Four times the messages: the peak stays (a list of every message grows with them).
    assert peaks[6000] < 1.2 * peaks[1500], peaks
