"""The live view: the learner's step message, a recording read back, bag replay, bad input."""
import argparse
import math
import socket
import subprocess
import sys
import time
import types

import numpy as np
import pytest

from btac_ros.cli import main as btac
from btac_ros.view import paths, session, step_message
from ros_helpers import fresh_domain

pytest.importorskip('rerun', reason="pip install '.[view]'")
pytestmark = pytest.mark.timeout(180)
JOINTS = ('joint1', 'joint2')
SCALARS = (paths.REWARD, paths.TD_ERROR, paths.VALUE, paths.DISTANCE)


def read_rrd(path):
    """Return {entity path: [row dict]} of a recording (static rows too; no time stamps)."""
    import pyarrow as pa
    from rerun.chunk import RrdReader
    out = {}
    for chunk in RrdReader(str(path)).store().stream():
        batch = chunk.to_record_batch()
        rows = batch.select([name for name, kind in zip(batch.schema.names, batch.schema.types)
                             if not pa.types.is_timestamp(kind)]).to_pylist()
        out.setdefault(chunk.entity_path, []).extend(rows)
    return out


def by_step(rows):
    """Return {step: scalar} of Scalars rows logged on the step timeline."""
    return {r['step']: r['Scalars:scalars'][0] for r in rows if r.get('step') is not None
            and r.get('Scalars:scalars')}


def test_step_message_round_trips_and_refuses_a_bad_layout():
    values = {'step': 7, 'reward': -3, 'td_error': 0.5, 'value': 1.25, 'distance_cm': 12.0,
              'action': [1, 6], 'policy': [0.25, 0.5], 'measured': [0.1, -0.2],
              'commanded': [0.2, -0.3]}
    data = step_message.pack(values, 2)
    dims = step_message.layout(2)
    assert [label for label, _ in dims] == ['step', 'reward', 'td_error', 'value',
                                            'distance_cm', 'action', 'policy', 'measured',
                                            'commanded']
    assert step_message.unpack(dims, data) == {**values, 'step': 7.0, 'reward': -3.0,
                                               'action': [1.0, 6.0]}
    with pytest.raises(ValueError, match='runs past'):
        step_message.unpack(dims, data[:-1])
    with pytest.raises(ValueError, match='after the last segment'):
        step_message.unpack(dims, [*data, 0.0])


def test_step_report_is_the_agents_own_numbers():
    from btac_ros.control.controller import LearningController
    from btac_ros.cli.robot_life import robot_config
    for robot in ('a', 'c'):
        ctl = LearningController(robot_config(robot))
        n = len(ctl.positions)
        ctl.act(0, np.zeros(n))
        ctl.act(9, np.zeros(n))
        report = ctl.step_report()
        assert report['td_error'] == ctl.agent.delta != 0.0
        assert report['value'] == ctl.agent.critic.value_sparse(*ctl.x)
        assert report['action'] == ctl.action_indices(ctl.action)
        assert report['commanded'] == ctl.command.tolist() and len(report['measured']) == n
        assert all(0.0 < p <= 1.0 for p in report['policy']) and len(report['policy']) == n


def fake(**fields):
    return types.SimpleNamespace(**fields)


def test_live_view_logs_images_and_warnings_and_refuses_a_bad_image(tmp_path):
    parser = argparse.ArgumentParser()
    session.add_arguments(parser)
    rec, view = session.open_view(parser.parse_args(['--rrd', str(tmp_path / 'v.rrd')]),
                                  say=lambda line: None)
    image = fake(encoding='rgb8', width=4, height=2, step=12, data=bytes(range(24)))
    view.image(1.0, image)
    with pytest.raises(ValueError, match='an image of 4x2'):
        view.image(1.1, fake(encoding='rgb8', width=4, height=2, step=12, data=bytes(5)))
    ok, warn = fake(level=b'\x00', name='learner: /learner', message='fine'), \
        fake(level=b'\x01', name='learner: /learner', message='STALE joint_states')
    view.statuses(1.2, fake(status=[ok, warn]))
    view.base_pose(1.3, fake(position=fake(x=0.1, y=0.0, z=0.02),
                        orientation=fake(x=0.0, y=0.0, z=0.0, w=1.0)))
    view.close()
    rec.disconnect()
    rows = read_rrd(tmp_path / 'v.rrd')
    assert any('EncodedImage:blob' in r for r in rows[paths.CAMERA])
    (log,) = [r for r in rows['/diagnostics/learner'] if r.get('TextLog:text')]
    assert log['TextLog:text'] == ['STALE joint_states'] and log['TextLog:level'] == ['WARN']
    assert rows[paths.base_pose()][0]['Transform3D:child_frame'] == ['body']


@pytest.fixture(scope='module')
def viewed_run(tmp_path_factory):
    """Run 300 lockstep steps with the viewer writing a recording, and a bag."""
    out = tmp_path_factory.mktemp('viewed')
    code = btac(['graph', '--robot', 'a', '--steps', '300', '--no-progress', '--bag',
                 '--out', str(out), '--view-rrd', str(out / 'run.rrd'),
                 '--domain', str(fresh_domain())])
    assert code == 0, (out / 'viewer.log').read_text()
    return out


def test_a_recorded_run_holds_every_entity_path_and_steps(viewed_run):
    rows = read_rrd(viewed_run / 'run.rrd')
    wanted = [*SCALARS, *(paths.policy(j) for j in JOINTS),
              *(f(j) for j in JOINTS for f in (paths.measured, paths.commanded,
                                                paths.joint_transform))]
    for path in wanted:
        assert path in rows, (path, sorted(rows))
    assert any(p.startswith(paths.MODEL + '/robot_a') for p in rows)   # the URDF
    for path in SCALARS:
        assert len(by_step(rows[path])) >= 290, path
    rewards = by_step(rows[paths.REWARD])
    steps = np.loadtxt(viewed_run / 'steps.csv', delimiter=',', skiprows=1)
    for step, reward, _ in steps:
        if int(step) in rewards:
            assert rewards[int(step)] == reward
    quaternions = {tuple(r['Transform3D:quaternion'][0]) for r in
                   rows[paths.joint_transform('joint1')] if r.get('Transform3D:quaternion')}
    assert len(quaternions) > 10                                          # the joint moves
    policy = list(by_step(rows[paths.policy('joint1')]).values())
    assert all(0 < p <= 1 for p in policy) and not all(math.isclose(p, policy[0])
                                                       for p in policy)


def test_bag_replay_gives_the_same_scalars(viewed_run, tmp_path):
    replay = tmp_path / 'replay.rrd'
    code = btac(['view', '--bag', str(viewed_run / 'bag'), '--rrd', str(replay)])
    assert code == 0
    live, again = read_rrd(viewed_run / 'run.rrd'), read_rrd(replay)
    for path in SCALARS:
        a, b = by_step(live[path]), by_step(again[path])
        assert len(b) >= 290
        common = set(a) & set(b)
        assert len(common) >= 280 and all(a[s] == b[s] for s in common), path


def one_line(argv):
    run = subprocess.run([sys.executable, '-m', 'btac_ros.cli', 'view', *argv],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1, run.stderr
    return run.stderr.strip()


def test_bad_input_is_one_line_and_exit_2(tmp_path):
    assert "argument --robot: robot must be one of 'a', 'b', 'c' or a robot file" in one_line(
        ['--robot', 'z', '--rrd', 'x'])
    with socket.socket() as busy:
        busy.bind(('127.0.0.1', 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert one_line(['--web-port', str(port)]) == \
            f'btac view: error: --web-port {port}: the port is in use on 127.0.0.1'
    bag = tmp_path / 'not_a_bag'
    bag.mkdir()
    (bag / 'x.mcap').write_bytes(b'nonsense')
    assert one_line(['--bag', str(bag), '--rrd', str(tmp_path / 'r.rrd')]).startswith(
        f'btac view: error: --bag {bag}: cannot read the bag')
    assert 'nowhere to show it' in one_line([])


def test_a_driver_without_a_learner_is_viewed_from_its_joint_states(tmp_path):
    """No learner/step: after a moment the viewer reads joint_states itself."""
    import os
    import signal
    from ros_helpers import child_env, Children, node_argv, wait_for
    kids = Children(child_env(fresh_domain(), tmp_path), tmp_path)
    rrd = tmp_path / 'driver.rrd'
    try:
        kids.start('driver', node_argv('servo_driver_node', hardware='mock', encoder='none',
                                       rest_pose=[0.25, -0.25]))
        viewer = kids.start('viewer', [sys.executable, '-m', 'btac_ros.ros.viewer_node',
                                       '--rrd', str(rrd)])
        wait_for(lambda: 'reading /joint_states' in kids.log('viewer'), 30, None,
                 'the viewer reading joint_states')
        time.sleep(1.0)
        os.killpg(viewer.pid, signal.SIGINT)
        assert viewer.wait(timeout=20) == 0, kids.log('viewer')
    finally:
        kids.close()
    rows = read_rrd(rrd)
    measured = [r['Scalars:scalars'][0] for r in rows[paths.measured('joint1')]
                if r.get('Scalars:scalars')]
    assert len(measured) > 10 and set(measured) == {0.25}


def test_the_viewer_refuses_a_parameters_file_it_has_no_parameters_for(tmp_path):
    path = tmp_path / 'viewer.yaml'
    path.write_text('viewer:\n  ros__parameters:\n    robot: c\n')
    run = subprocess.run([sys.executable, '-m', 'btac_ros.ros.viewer_node', '--rrd',
                          str(tmp_path / 'v.rrd'), '--ros-args', '--params-file', str(path)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and run.stderr.strip().splitlines() == [
        f"viewer: {path}: 'robot' is not a viewer parameter"]
