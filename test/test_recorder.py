"""Recording: a 500-step `btac graph --bag` run read back, `btac plot` on it, SIGTERM, kill -9."""
import contextlib
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

from btac_ros.cli import main as btac
from btac_ros.control import bag
from btac_ros.cli import bag_plot as plot, graph, hosts
from btac_ros.control import contract as c
from ros_helpers import child_env, fresh_domain, InProcess, node_argv, wait_for

pytestmark = pytest.mark.timeout(180)
STEPS = 500
COMMANDS = c.COMMANDS.absolute()


def isolated():
    """Return a namespace of its own where possible.

    The recorder records every process of its domain: another session on the machine with
    the same domain would be in the bag.
    """
    return hosts.OneHost() if hosts.unavailable() is None else contextlib.nullcontext()


@pytest.fixture(scope='module')
def run500(tmp_path_factory):
    out = tmp_path_factory.mktemp('graph_bag')
    with isolated() as net:
        code, _ = graph.run_graph(graph.GraphRun(
                'a', STEPS, 5, out, progress=False, domain_id=fresh_domain(),
                bag=True, net=net))
    assert code == 0, (out / 'learner.log').read_text()
    return out


def test_bag_of_a_graph_run_has_topics_types_and_counts(run500):
    info = yaml.safe_load((run500 / 'bag' / 'metadata.yaml').read_text())
    info = info['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert all((run500 / 'bag' / f).exists() for f in info['relative_file_paths'])
    meta = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert set(meta) == set(bag.DEFAULT_TOPICS)
    for topic in meta:
        assert meta[topic]['topic_metadata']['type'] == bag.DEFAULT_TOPICS[topic][0], topic
        assert meta[topic]['topic_metadata']['serialization_format'] == 'cdr'
    # The publishers' QoS as offered: reliable commands, the simulator's reliable sensors.
    for topic in (COMMANDS, c.JOINT_STATES.absolute()):
        (qos,) = meta[topic]['topic_metadata']['offered_qos_profiles']
        assert qos['reliability'] == 'reliable' and qos['durability'] == 'volatile'

    topics = bag.read_topics(run500 / 'bag')
    for topic, (msgtype, msgs) in topics.items():
        assert msgtype == bag.DEFAULT_TOPICS[topic][0]
        assert len(msgs) == meta[topic]['message_count'], topic
    summary = json.loads((run500 / 'summary.json').read_text())
    counters = summary['counters']
    # One command per step, one before the first step (no reward yet), plus the re-sends,
    # which repeat the tag of the observation they answer.
    commands = [m for _, m in topics[COMMANDS][1]]
    tags = [c.layout.dim[0].label for c in commands]
    assert len(set(tags)) == STEPS + 1
    assert len(commands) == STEPS + 1 + counters['resent_commands'] \
        + counters.get('held_periods', 0)
    # Every observation of the simulator, from the first (t = 0) to the last (after the
    # STEPS + 1 commands advanced it), one control period apart, with its encoder count.
    period_ns = round(0.2e9)
    for topic, stamp in ((c.JOINT_STATES.absolute(), lambda m: m.header.stamp),
                         (c.CLOCK.name, lambda m: m.clock)):
        ns = sorted({stamp(m).sec * 10**9 + stamp(m).nanosec for _, m in topics[topic][1]})
        assert ns == [k * period_ns for k in range(STEPS + 2)], topic
    assert len(topics[c.WHEEL_ENCODER.absolute()][1]) == len(topics[c.JOINT_STATES.absolute()][1])
    assert any(s.name.startswith('learner') for _, d in topics[c.DIAGNOSTICS.name][1]
               for s in d.status)


def test_bag_rewards_and_distances_equal_the_step_log(run500):
    step, reward, distance_cm = graph.read_steps(run500 / 'steps.csv')
    topics = bag.read_topics(run500 / 'bag', [c.REWARD.absolute(), c.DISTANCE.absolute()])
    rewards = np.array([m.data for _, m in topics[c.REWARD.absolute()][1]])
    distances = np.array([m.data for _, m in topics[c.DISTANCE.absolute()][1]])
    assert len(step) == STEPS
    np.testing.assert_array_equal(rewards, reward)
    np.testing.assert_allclose(distances * 100, distance_cm, atol=1e-4)


def test_plot_of_the_bag_ends_at_the_summary_distance(run500, capsys):
    png = run500 / 'plot.png'
    assert btac(['plot', str(run500 / 'bag'), '--out', str(png)]) == 0
    printed = capsys.readouterr().out
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    summary = json.loads((run500 / 'summary.json').read_text())
    step, distance_cm, reward = plot.curve(run500 / 'bag')
    assert step[-1] == STEPS == summary['steps'] and len(reward) == STEPS
    assert distance_cm[-1] == pytest.approx(summary['distance_m'] * 100, abs=1e-9)
    assert f'distance {summary["distance_m"] * 100:.4f} cm at step {STEPS}' in printed


def test_sigterm_to_btac_record_closes_the_bag_of_a_topic_found_in_the_graph(tmp_path):
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_msgs.msg import Float64
    domain = fresh_domain()
    out = tmp_path / 'bag'
    log = open(tmp_path / 'record.log', 'w')
    proc = subprocess.Popen([sys.executable, '-m', 'btac_ros.cli', 'record', '--out', str(out),
                             '/btac_test/values'], env=child_env(domain, tmp_path), stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)
    log.close()
    g = InProcess(domain)
    try:
        # Transient local: the recorder adapts, so even values sent before it subscribed
        # (up to the depth) are recorded.
        pub = g.node('values').create_publisher(
            Float64, '/btac_test/values',
            QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        for i in range(40):
            pub.publish(Float64(data=float(i)))
        wait_for(lambda: pub.get_subscription_count() > 0, 30, g.spin, 'the recorder')
        for i in range(40, 100):
            pub.publish(Float64(data=float(i)))
        g.spin_for(1.0)
        os.killpg(proc.pid, signal.SIGTERM)
        assert proc.wait(timeout=20) == 0, (tmp_path / 'record.log').read_text()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        g.close()
    got = bag.read_topics(out)['/btac_test/values']
    assert got[0] == 'std_msgs/msg/Float64'
    assert [m.data for _, m in got[1]] == [float(i) for i in range(100)]
    info = yaml.safe_load((out / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    (qos,) = info['topics_with_message_count'][0]['topic_metadata']['offered_qos_profiles']
    assert qos['durability'] == 'transient_local'


def test_kill_9_leaves_a_bag_readable_up_to_its_last_chunk(tmp_path):
    from std_msgs.msg import Float64
    domain = fresh_domain()
    out = tmp_path / 'bag'
    flush = 0.3
    argv = node_argv('recorder_node', out=out, flush_interval=flush,
                     topics="['/btac_test/kill9']")
    log = open(tmp_path / 'recorder.log', 'w')
    proc = subprocess.Popen(argv, env=child_env(domain, tmp_path), stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)
    log.close()
    g = InProcess(domain)
    try:
        pub = g.node('values').create_publisher(Float64, '/btac_test/kill9', 10)
        wait_for(lambda: pub.get_subscription_count() > 0, 30, g.spin, 'the recorder')
        g.spin_for(0.5)
        for i in range(100):
            pub.publish(Float64(data=float(i)))
            time.sleep(0.002)
        # Older than the flush interval: this batch must be on disk.
        g.spin_for(4 * flush)
        for i in range(100, 200):
            pub.publish(Float64(data=float(i)))
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        g.close()
    assert not (out / 'metadata.yaml').exists()
    mcap = out / 'bag.mcap'
    with pytest.raises(Exception):  # noqa: B017 - no footer: the plain reader refuses it
        from rosbags.rosbag2.storage_mcap import McapReader
        McapReader(mcap).open()
    assert btac(['plot', str(out)]) == 2  # points to --recover
    assert btac(['record', '--recover', str(out)]) == 0
    got = [m.data for _, m in bag.read_topics(out)['/btac_test/kill9'][1]]
    assert 100 <= len(got) <= 200
    assert got == [float(i) for i in range(len(got))]
    info = yaml.safe_load((out / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['message_count'] == len(got)


def test_record_cli_bad_options(tmp_path, capsys):
    assert btac(['record']) == 2
    assert 'error: --out DIR is required' in capsys.readouterr().err
    assert btac(['record', '--out', str(tmp_path)]) == 2
    assert 'exists already' in capsys.readouterr().err
    assert btac(['record', '--recover', str(tmp_path)]) == 2
    assert 'not a cut bag' in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        btac(['record', '--out', str(tmp_path / 'b'), '--duration', '0'])
    assert exc.value.code == 2
    assert 'must be a finite number > 0' in capsys.readouterr().err


def test_images_records_the_camera_frames(tmp_path):
    """The recorder with ``images`` beside a realtime simulator with its camera."""
    from btac_ros.cli import record
    from ros_helpers import Children
    env = child_env(fresh_domain(), tmp_path)
    kids = Children(env, tmp_path)
    image = c.CAMERA_IMAGE.absolute()
    try:
        kids.start('simulator', node_argv('simulator_node', mode='realtime', camera='true',
                                          publish_rate=10.0))
        recorder, status = record.start_recorder(tmp_path / 'bag', env,
                                                 tmp_path / 'recorder.log', images=True)
        kids.procs.append(recorder)
        record.wait_ready(recorder, status, received=[image])
        time.sleep(0.5)
    finally:
        kids.close()
    assert recorder.returncode == 0, kids.log('recorder')
    msgtype, frames = bag.read_topics(tmp_path / 'bag', [image])[image]
    assert msgtype == c.CAMERA_IMAGE.type and len(frames) >= 2
    first = frames[0][1]
    assert (first.width, first.height, first.encoding) == (320, 240, 'rgb8')
    assert len(first.data) == 320 * 240 * 3


def test_btac_record_and_graph_pass_images_to_the_recorder(monkeypatch, tmp_path):
    from btac_ros.cli import record
    assert 'images:=true' in record.recorder_argv(tmp_path / 'b', images=True)
    assert 'images:=true' not in ' '.join(record.recorder_argv(tmp_path / 'b'))
    seen = {}
    monkeypatch.setattr(record, 'start_recorder',
                        lambda *a, **kw: seen.update(kw) or (_ for _ in ()).throw(OSError))
    with pytest.raises(OSError):
        graph.run_graph(graph.GraphRun('a', 5, 0, tmp_path, progress=False, bag=True,
                                       bag_images=True, domain_id=fresh_domain()))
    assert seen['images'] is True
