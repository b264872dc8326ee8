"""Robot files: A, B and C as three of them, a user's URDF / xacro as a robot, and bad input."""
import pathlib
import shutil
import struct
import textwrap

import numpy as np
import pytest
import yaml

from btac_ros import cli
from btac_ros.robots.crawler import CrawlerSim
from btac_ros.robots.models import model, MODELS, ROBOTS
from btac_ros.robots.robot_file import load_robot_file

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / 'examples' / 'hexapod.yaml'
A_URDF = MODELS['a'].urdf


def box_stl(path):
    """Write a binary STL unit cube (12 triangles) at ``path``."""
    v = [(x, y, z) for x in (-.5, .5) for y in (-.5, .5) for z in (-.5, .5)]
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1), (2, 3, 7),
             (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, 'wb') as f:
        f.write(b'\0' * 80 + struct.pack('<I', len(faces)))
        for face in faces:
            f.write(struct.pack('<12fH', 0, 0, 0, *(c for i in face for c in v[i]), 0))


def arm_urdf(mesh_uri, effort=100, velocity=100, extra=''):
    """Return robot A's URDF with a mesh on the body (and ``extra`` inside <robot>)."""
    text = A_URDF.read_text()
    geometry = f'<geometry><mesh filename="{mesh_uri}" scale="0.1 0.1 0.01"/></geometry>'
    visual = f'<visual>{geometry}</visual><collision>{geometry}</collision>'
    text = text.replace('<link name="body">', f'<link name="body">{visual}', 1)
    text = text.replace('effort="', f'effort="{effort}" old_effort="').replace(
        'velocity="', f'velocity="{velocity}" old_velocity="')
    return text.replace('</robot>', extra + '</robot>')


def write_robot(folder, urdf_name, urdf_text, **keys):
    """Write a URDF (None: it is there) and its robot file (joint1, joint2, limits +-0.5)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / urdf_name).parent.mkdir(parents=True, exist_ok=True)
    if urdf_text is not None:
        (folder / urdf_name).write_text(urdf_text)
    data = {'name': 'arm', 'urdf': urdf_name, 'joints': ['joint1', 'joint2'],
            'joint_low': [-0.5, -0.5], 'joint_high': [0.5, 0.5], 'max_speed': 2.5,
            'max_torque': 0.3}
    data.update(keys)
    data = {k: v for k, v in data.items() if v is not None}
    path = folder / 'arm.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def run_cli(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_the_shipped_robots_are_robot_files_with_the_settings_they_always_had():
    # The values robots/models.py held in Python before robot files.
    a, b, c = (model(r) for r in ROBOTS)
    assert ROBOTS == ('a', 'b', 'c')
    assert (a.joint_names, a.servo.low, a.servo.high, a.gait) == (
        ('joint1', 'joint2'), (-0.5, -0.5), (0.5, 0.5), ((0, 0), (5, 0), (5, 7), (0, 7)))
    assert (b.servo.low, b.servo.high, len(b.gait)) == ((-0.2, -0.5), (0.8, 0.5), 8)
    assert (c.n_joints, c.physics_hz, c.contact_erp, c.tree_layout) == (8, 120.0, 0.5,
                                                                         'factored')
    for m in (a, b, c):
        assert (m.servo.positions, m.servo.max_speed, m.servo.max_torque) == (8, 2.5, 0.3)
        assert m.urdf.parent == m.source.parent and m.urdf.suffix == '.urdf'
    assert (a.physics_hz, a.contact_erp, a.tree_layout) == (240.0, None, 'alternating')


def test_a_robot_file_that_says_what_a_says_runs_exactly_as_a(tmp_path):
    path = write_robot(tmp_path, 'a.urdf', A_URDF.read_text(), gait=None)
    from btac_ros.robots.envs import CrawlerEnv
    mine, ref = CrawlerEnv(str(path)), CrawlerEnv('a')
    try:
        assert mine.reset(seed=4)[0].tolist() == ref.reset(seed=4)[0].tolist()
        rng = np.random.default_rng(0)
        for action in rng.integers(0, 64, 50):
            assert mine.step(int(action))[1] == ref.step(int(action))[1]
    finally:
        mine.close()
        ref.close()


@pytest.mark.parametrize('how', ['packages', 'package.xml', 'relative', 'file'])
def test_mesh_uris_resolve_and_the_robot_simulates(tmp_path, how):
    desc = tmp_path / 'desc'
    box_stl(desc / 'meshes' / 'box.stl')
    uri = {'packages': 'package://desc/meshes/box.stl',
           'package.xml': 'package://desc/meshes/box.stl',
           'relative': '../meshes/box.stl',
           'file': (desc / 'meshes' / 'box.stl').as_uri()}[how]
    if how == 'package.xml':
        (desc / 'package.xml').write_text('<package format="3"><name>desc</name></package>')
    packages = {'desc': 'desc'} if how == 'packages' else None
    path = write_robot(tmp_path, 'desc/urdf/arm.urdf', arm_urdf(uri), packages=packages)
    m = model(path)
    assert m.urdf.read_text().count(str((desc / 'meshes' / 'box.stl').resolve())) == 2
    with CrawlerSim(m) as sim:
        assert sim.step_period(sim.index_angles([5, 0])) == sim.encoder_count()


def test_xacro_is_expanded_and_the_example_hexapod_loads_with_its_meshes():
    m = model(EXAMPLE)
    text = m.urdf.read_text()
    assert m.n_joints == 12 and m.tree_layout == 'factored' and len(m.gait) == 2
    assert 'package://' not in text and '${' not in text
    assert text.count('.stl') == 12 and text.count('.obj') == 1
    with CrawlerSim(EXAMPLE) as sim:
        assert sim.joint_names == m.joint_names and len(sim.position_angles) == 12


def test_fixed_and_continuous_joints_are_skipped_by_init_and_not_driven(tmp_path, capsys):
    code, out, _ = run_cli(capsys, 'robot-file', 'init', str(
        ROOT / 'examples/hexapod_description/urdf/hexapod.urdf.xacro'),
        '--out', str(tmp_path / 'h.yaml'))
    assert code == 0
    assert 'battery_mount        skipped (fixed' in out
    assert 'antenna_swivel       skipped (continuous' in out
    data = yaml.safe_load((tmp_path / 'h.yaml').read_text())
    assert len(data['joints']) == 12 and 'antenna_swivel' not in data['joints']
    with CrawlerSim(EXAMPLE) as sim:   # the antenna is passive: no motor of the servos
        import pybullet as pb
        cid, body = sim.client
        names = [pb.getJointInfo(body, j, physicsClientId=cid)[1].decode() for j in sim._joints]
        assert 'antenna_swivel' not in names and 'battery_mount' not in names


def test_limits_come_from_the_urdf_with_one_placeholder_warning_each(tmp_path):
    tag = ('<link name="tag"><visual><geometry><sphere radius="0.01"/></geometry></visual>'
           '</link><joint name="tag_mount" type="fixed"><parent link="body"/>'
           '<child link="tag"/></joint>')
    path = write_robot(tmp_path, 'arm.urdf', arm_urdf(str(tmp_path / 'm.stl'), extra=tag),
                       joint_low=None, joint_high=None, max_speed=None, max_torque=None)
    box_stl(tmp_path / 'm.stl')
    warnings = []
    m = load_robot_file(path, warn=warnings.append)
    assert (m.servo.max_speed, m.servo.max_torque) == (100.0, 100.0)
    speed = [w for w in warnings if 'max_speed 100 ' in w]
    torque = [w for w in warnings if 'max_torque 100 ' in w]
    assert len(speed) == len(torque) == 1 and 'fusion2urdf' in speed[0]
    assert [w for w in warnings if 'no <inertial>' in w] == [
        f"URDF {path.parent / 'arm.urdf'}: link 'tag' has no <inertial>: PyBullet gives it a "
        'default mass and inertia']


def test_urdf_limits_are_read(tmp_path):
    text = A_URDF.read_text()
    path = write_robot(tmp_path, 'arm.urdf', text, joint_low=None, joint_high=None)
    import xml.etree.ElementTree as ET
    limit = ET.fromstring(text).find("joint[@name='joint1']/limit")
    m = load_robot_file(path, warn=lambda line: None)
    assert m.servo.low[0] == float(limit.get('lower'))
    assert m.servo.high[0] == float(limit.get('upper'))


def bad_files(tmp_path):
    """Return {case: (robot file, words the one-line error must hold)}."""
    good = A_URDF.read_text()
    box_stl(tmp_path / 'ok.stl')
    cases = {
        'missing mesh': (write_robot(tmp_path / 'm', 'arm.urdf', arm_urdf('gone.stl')),
                         ['gone.stl', "link 'body'"]),
        'unknown joint': (write_robot(tmp_path / 'j', 'arm.urdf', good,
                                      joints=['joint1', 'jiont2']),
                          ["unknown joint 'jiont2'", "did you mean 'joint2'"]),
        'too many joints': (write_robot(tmp_path / 'n', 'arm.urdf', good,
                                        joints=[f'j{i}' for i in range(33)]),
                            ['33 joints', 'at most 32']),
        'misspelt key': (write_robot(tmp_path / 'k', 'arm.urdf', good, postions=8),
                         ['postions', "did you mean 'positions'"]),
        'wrong type': (write_robot(tmp_path / 't', 'arm.urdf', good, positions='eight'),
                       ['positions', "must be an int >= 2, got 'eight'"]),
    }
    xacro = tmp_path / 'x'
    xacro.mkdir()
    (xacro / 'arm.urdf.xacro').write_text(textwrap.dedent("""\
        <robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">
          <link name="body"/><xacro:no_such_macro/>
        </robot>"""))
    data = {'name': 'x', 'urdf': 'arm.urdf.xacro', 'joints': ['joint1']}
    (xacro / 'arm.yaml').write_text(yaml.safe_dump(data))
    cases['xacro error'] = (xacro / 'arm.yaml', ['xacro', 'unknown macro name: '
                                                          'xacro:no_such_macro'])
    (tmp_path / 'bad.yaml').write_text('name: [a\n')
    cases['not yaml'] = (tmp_path / 'bad.yaml', ['not valid YAML at line'])
    return cases


@pytest.mark.parametrize('action', ['check', 'params'])
def test_every_bad_input_is_one_line_and_exit_2_and_writes_nothing(tmp_path, capsys, action):
    for case, (path, words) in bad_files(tmp_path).items():
        out = tmp_path / f'{case}.learner.yaml'
        extra = ['--out', str(out)] if action == 'params' else []
        code, stdout, err = run_cli(capsys, 'robot-file', action, str(path), *extra)
        assert code == 2, case
        assert len(err.strip().splitlines()) == 1 and stdout == '', (case, err)
        assert all(w in err for w in words), (case, err)
        assert not out.exists()


def test_init_of_a_bad_urdf_writes_nothing(tmp_path, capsys):
    (tmp_path / 'bad.urdf').write_text(arm_urdf('package://nowhere/box.stl'))
    code, _, err = run_cli(capsys, 'robot-file', 'init', str(tmp_path / 'bad.urdf'),
                           '--out', str(tmp_path / 'r.yaml'))
    assert code == 2 and 'no package for mesh package://nowhere/box.stl' in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / 'r.yaml').exists()


def test_every_command_takes_a_robot_file_and_rejects_a_bad_one(tmp_path, capsys):
    bad = bad_files(tmp_path)['unknown joint'][0]
    for argv in (['robot', '--robots', f'a,{bad}'], ['pretrain', '--robot', str(bad)],
                 ['graph', '--robot', str(bad)]):
        with pytest.raises(SystemExit) as exc:
            cli.main(argv + ['--out', str(tmp_path / 'out')])
        err = capsys.readouterr().err
        assert exc.value.code == 2 and "unknown joint 'jiont2'" in err, argv
    from btac_ros.control.simulator_config import SimulatorConfig
    from btac_ros.core.settings import ConfigError
    with pytest.raises(ConfigError, match="robot.*unknown joint 'jiont2'"):
        SimulatorConfig(robot=str(bad))


def test_variants_of_a_user_robot_scale_its_meshes_and_are_repeatable(tmp_path):
    from btac_ros.robots.variants import variant_urdf
    m = model(EXAMPLE)
    with CrawlerSim(EXAMPLE, variant=1001) as sim:
        text = variant_urdf(m.urdf, sim.variant)
        assert 'scale="0.016 0.02 0.014"' in m.urdf.read_text()
        assert 'scale="0.016 0.02 0.014"' not in text   # each link's length factor applies
        first = [sim.step_period(sim.index_angles(p)) for p in m.gait * 10]
    with CrawlerSim(EXAMPLE, variant=1001) as sim:
        again = [sim.step_period(sim.index_angles(p)) for p in m.gait * 10]
    with CrawlerSim(EXAMPLE) as sim:
        built = [sim.step_period(sim.index_angles(p)) for p in m.gait * 10]
    assert first == again and first != built


def test_init_then_check_on_the_example(tmp_path, capsys):
    shutil.copytree(ROOT / 'examples', tmp_path / 'examples')
    urdf = tmp_path / 'examples/hexapod_description/urdf/hexapod.urdf.xacro'
    out = tmp_path / 'mine.yaml'
    code, text, err = run_cli(capsys, 'robot-file', 'init', str(urdf), '--out', str(out))
    assert code == 0 and 'total mass 0.633 kg, base link body' in text
    assert 'max_speed 5.8 comes from the URDF' in text
    code, text, err = run_cli(capsys, 'robot-file', 'check', str(out), '--steps', '50')
    assert code == 0, err
    assert 'on the floor: body, lf_leg, lm_leg, lr_leg, rf_leg, rm_leg, rr_leg' in text
    assert '50 gait steps: no gait' in text
    assert text.count('high reached') == 12   # every knee lifts, every hip swings
    code, text, err = run_cli(capsys, 'robot-file', 'check', str(EXAMPLE), '--steps', '50')
    gait_cm = float(text.split('50 gait steps: ')[1].split(' cm')[0])
    random_cm = float(text.split('50 random steps: ')[1].split(' cm')[0])
    assert code == 0 and gait_cm > 50 and abs(random_cm) < gait_cm / 5


def test_check_names_a_robot_that_falls_over(tmp_path, capsys):
    # Robot A with a 2 kg weight held 30 cm out to its left: it rolls onto its side.
    weight = ('<link name="weight"><inertial><origin xyz="0 0.3 0"/><mass value="2"/><inertia '
              'ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>'
              '<joint name="weight_mount" type="fixed"><parent link="body"/><child '
              'link="weight"/></joint>')
    path = write_robot(tmp_path, 'arm.urdf', A_URDF.read_text().replace(
        '</robot>', weight + '</robot>'))
    code, _, err = run_cli(capsys, 'robot-file', 'check', str(path))
    assert code == 2 and 'falls over' in err and len(err.strip().splitlines()) == 1


def test_params_writes_the_learner_parameters_the_learner_takes(tmp_path, capsys):
    out = tmp_path / 'learner.yaml'
    code, _, _ = run_cli(capsys, 'robot-file', 'params', str(EXAMPLE), '--out', str(out))
    values = yaml.safe_load(out.read_text())['learner']['ros__parameters']
    assert code == 0 and values == model(EXAMPLE).learner_values()
    from btac_ros.control.learner_config import LearnerConfig
    cfg = LearnerConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})
    assert cfg.joints == model(EXAMPLE).joint_names


def test_btac_robot_on_a_robot_without_a_gait_says_no_gait(tmp_path, capsys):
    path = write_robot(tmp_path, 'a.urdf', A_URDF.read_text(), gait=None)
    code, out, _ = run_cli(capsys, 'robot', '--robots', f'a,{path}', '--runs', '1',
                           '--steps', '30', '--algorithms', 'btac', '--jobs', '1',
                           '--no-plot', '--out', str(tmp_path / 'out'))
    assert code == 0
    assert 'robot arm gait   no gait' in out and 'robot arm: no gait' in out
    rows = (tmp_path / 'out' / 'distance.csv').read_text().splitlines()
    assert not any(r.startswith('arm,gait') for r in rows)
    assert any(r.startswith('arm,btac,0,30,') for r in rows)
    assert any(r.startswith('a,gait,0,30,') for r in rows)


def test_the_wheel_odometry_and_camera_follow_a_user_robot_base():
    import math
    from btac_ros.robots.camera import FloorCamera
    from btac_ros.robots.camera_layout import MARKER_ID
    from btac_ros.vision.floor_tracker import FloorTracker
    m = model(EXAMPLE)
    with CrawlerSim(EXAMPLE) as sim:
        camera = FloorCamera(sim)
        camera.render()
        tracker = FloorTracker(camera.K, camera.floor_markers, MARKER_ID,
                               camera.marker_pose()[0][2])
        for pose in m.gait * 5:   # about 25 cm: still inside the camera area
            sim.step_period(sim.index_angles(pose))
        (x, y, _), _, _, _ = sim.odometry()
        wheel_m = sim.encoder_count() * sim.wheel.metres_per_pulse
        assert x > 0.1 and wheel_m == pytest.approx(math.hypot(x, y), rel=0.1)
        found = tracker.track(camera.render())   # the marker rides above the battery
        assert found is not None, tracker.problem
        assert math.hypot(found[0] - x, found[1] - y) < 0.005


def test_xacro_find_resolves_the_robot_files_packages_and_its_own(tmp_path):
    desc = tmp_path / 'desc'
    (desc / 'urdf').mkdir(parents=True)
    (desc / 'package.xml').write_text('<package format="3"><name>arm_desc</name></package>')
    parts = tmp_path / 'parts'
    parts.mkdir()
    import xml.etree.ElementTree as ET
    root = ET.parse(A_URDF).getroot()
    body = root.find("link[@name='body']")
    rest = ''.join(ET.tostring(e, encoding='unicode') for e in root if e is not body)
    wrap = '<robot xmlns:xacro="http://www.ros.org/wiki/xacro">{}</robot>'.format
    (parts / 'body.xacro').write_text(wrap(ET.tostring(body, encoding='unicode')))
    (desc / 'urdf' / 'rest.xacro').write_text(wrap(rest))
    (desc / 'urdf' / 'arm.urdf.xacro').write_text(
        '<robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">'
        '<xacro:include filename="$(find parts)/body.xacro"/>'
        '<xacro:include filename="$(find arm_desc)/urdf/rest.xacro"/></robot>')
    path = write_robot(tmp_path, 'desc/urdf/arm.urdf.xacro', None, packages={'parts': 'parts'})
    assert model(path).joint_names == ('joint1', 'joint2')
    import os
    assert 'btac_ament_' not in os.environ.get('AMENT_PREFIX_PATH', '')


def test_check_names_a_robot_that_sinks_or_explodes(tmp_path, capsys):
    heavy = A_URDF.read_text().replace('<mass value="0.40"/>', '<mass value="400"/>', 1)
    code, _, err = run_cli(capsys, 'robot-file', 'check',
                           str(write_robot(tmp_path, 'arm.urdf', heavy)))
    assert code == 2 and 'sinks into the floor' in err and len(err.strip().splitlines()) == 1
    import pybullet as pb
    from btac_ros.robots.robot_check import check_physics, RobotCheckError
    with CrawlerSim('a') as sim:
        check_physics(pb, sim, 'at rest')               # as built: fine
        cid, body = sim.client
        pb.resetBaseVelocity(body, [20.0, 0, 0], [0, 0, 0], physicsClientId=cid)
        with pytest.raises(RobotCheckError, match=r'exploded \(base speed 20.0 m/s'):
            check_physics(pb, sim, 'random steps')
