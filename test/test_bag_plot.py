"""`btac plot` on bags written by others: topics found by name and type, errors in one line."""
import pytest

from btac_ros.cli import main as btac
from btac_ros.control import bag
from btac_ros.cli import bag_plot as plot

FLOAT64 = 'std_msgs/msg/Float64'


def foreign_bag(path, topics, storage='sqlite3', version=8):
    """Write a bag as another recorder would: plain rosbags Writer, no btac_ros metadata."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    store = bag._store()
    plugin = StoragePlugin.SQLITE3 if storage == 'sqlite3' else StoragePlugin.MCAP
    with Writer(path, version=version, storage_plugin=plugin) as writer:
        conns = {t: writer.add_connection(t, FLOAT64, typestore=store) for t in topics}
        t = 10**18
        for topic, values in topics.items():
            for v in values:
                t += 1000
                msg = store.types[FLOAT64](data=float(v))
                writer.write(conns[topic], t, bytes(store.serialize_cdr(msg, FLOAT64)))
    return path


def test_namespaced_learner_in_a_sqlite3_bag(tmp_path, capsys):
    distance = [0.01 * i for i in range(1, 51)]
    foreign_bag(tmp_path / 'b', {'/robot1/learner/distance': distance,
                                 '/robot1/learner/reward': [3.0] * 49 + [-2.0],
                                 '/robot1/other': [1.0]})
    assert btac(['plot', str(tmp_path / 'b')]) == 0
    assert (tmp_path / 'b.png').stat().st_size > 10_000
    assert 'btac plot: 50 steps; distance 50.0000 cm at step 50; 50 rewards, mean 2.90' \
        in capsys.readouterr().out
    step, distance_cm, reward = plot.curve(tmp_path / 'b')
    assert list(step) == list(range(1, 51)) and distance_cm[-1] == pytest.approx(50.0)
    assert reward[-1] == -2.0


def test_topic_choice_and_errors(tmp_path, capsys):
    foreign_bag(tmp_path / 'two', {'/a/distance': [0.1], '/b/distance': [0.2],
                                   '/a/reward': [1.0]}, storage='mcap', version=9)
    assert btac(['plot', str(tmp_path / 'two')]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and "found ['/a/distance', '/b/distance']" in err
    assert '--distance-topic' in err
    assert btac(['plot', str(tmp_path / 'two'), '--distance-topic', '/b/distance',
                 '--out', str(tmp_path / 'x.png')]) == 0
    assert 'distance 20.0000 cm at step 1' in capsys.readouterr().out
    assert btac(['plot', str(tmp_path / 'two'), '--distance-topic', '/nope']) == 2
    assert 'no std_msgs/msg/Float64 topic of that name' in capsys.readouterr().err
    assert btac(['plot', str(tmp_path / 'missing')]) == 2
    assert 'metadata.yaml missing' in capsys.readouterr().err
