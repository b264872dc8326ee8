"""Parameters files and -p overrides checked against a node's table, without ROS."""
import pathlib
import re

import pytest
import yaml

from btac_ros.control.learner_config import LEARNER_PARAMS
from btac_ros.control.params_file import check_ros_args, matches, node_values, ParamsFileError
from btac_ros.core.settings import from_values, param_yaml
from btac_ros.control.learner_config import LearnerConfig

ROOT = pathlib.Path(__file__).resolve().parents[1]


def write(tmp_path, text, name='p.yaml'):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def error(path, **kw):
    with pytest.raises(ParamsFileError) as info:
        node_values(path, 'learner', LEARNER_PARAMS, **kw)
    text = str(info.value)
    assert '\n' not in text
    return text


def test_the_issues_typos_are_named_with_the_closest_parameter(tmp_path):
    path = write(tmp_path, 'learner:\n  ros__parameters:\n    alpah_v: 0.1\n')
    assert error(path) == f"{path}: 'alpah_v' is not a learner parameter; did you mean " \
                          "'alpha_v'?"
    path = write(tmp_path, 'learner:\n  ros__parameters:\n    joint_lo: [-0.3, -0.3]\n')
    assert "'joint_lo' is not a learner parameter; did you mean 'joint_low'?" in error(path)
    path = write(tmp_path, 'lerner:\n  ros__parameters:\n    alpha_v: 0.1\n')
    assert error(path) == f"{path}: section 'lerner' matches no node; did you mean 'learner'?"


def test_a_key_far_from_every_parameter_gets_no_guess(tmp_path):
    path = write(tmp_path, 'learner:\n  ros__parameters:\n    zzzqqq: 1\n')
    assert error(path).endswith("'zzzqqq' is not a learner parameter")


def test_missing_unreadable_and_malformed_files_are_one_line(tmp_path):
    assert error(str(tmp_path / 'nonexist.yaml')).endswith('nonexist.yaml: no such parameters '
                                                           'file')
    assert 'cannot read' in error(str(tmp_path))  # a folder
    path = write(tmp_path, 'learner:\n  ros__parameters:\n    joints: [a, b\n')
    assert 'not valid YAML at line 4, column 1' in error(path)
    assert 'from line 3, column 13' in error(path)  # where the [ opened
    for text in ('', '- 1\n', 'learner: 3\n', 'learner:\n  ros__parameters: [1]\n',
                 'ros__parameters:\n  a: 1\n'):
        assert error(write(tmp_path, text)).startswith(str(tmp_path))


def test_sections_as_rcl_matches_them(tmp_path):
    assert matches('/**', '/learner') and matches('/**', '/r1/learner')
    assert matches('learner', '/learner') and matches('/learner', '/learner')
    assert not matches('learner', '/r1/learner')
    assert matches('/r1/learner', '/r1/learner') and matches('/*/learner', '/r1/learner')
    assert matches('/**/learner', '/a/b/learner') and not matches('/*/learner', '/a/b/learner')
    path = write(tmp_path, 'r1:\n  learner:\n    ros__parameters:\n      seed: 4\n')
    assert node_values(path, 'learner', LEARNER_PARAMS, namespace='/r1') == {'seed': 4}
    assert "does not apply to the node /learner: write '/learner:'" in error(path)
    path = write(tmp_path, '/**:\n  ros__parameters:\n    seed: 3\n'
                           'learner:\n  ros__parameters:\n    seed: 4\n')
    assert node_values(path, 'learner', LEARNER_PARAMS) == {'seed': 4}


def test_other_nodes_sections_are_left_to_them_but_one_must_be_ours(tmp_path):
    text = ('learner:\n  ros__parameters:\n    seed: 1\n'
            'simulator:\n  ros__parameters:\n    robot: c\n')
    assert node_values(write(tmp_path, text), 'learner', LEARNER_PARAMS) == {'seed': 1}
    path = write(tmp_path, 'simulator:\n  ros__parameters:\n    robot: c\n')
    assert 'no section for the node /learner' in error(path)


def test_nested_parameters_are_dotted_names(tmp_path):
    path = write(tmp_path, 'learner:\n  ros__parameters:\n    joints:\n      a: 1\n'
                           '    qos_overrides:\n      /joint_states:\n        depth: 5\n')
    assert "'joints.a' is not a learner parameter" in error(path)


def test_rclpy_parameters_are_known(tmp_path):
    path = write(tmp_path, 'learner:\n  ros__parameters:\n    use_sim_time: true\n'
                           '    start_type_description_service: false\n')
    assert node_values(path, 'learner', LEARNER_PARAMS)['use_sim_time'] is True


def test_command_line_overrides_remaps_and_files(tmp_path):
    good = str(ROOT / 'config' / 'robot_c.yaml')
    assert check_ros_args(['--ros-args', '--params-file', good, '-p', 'seed:=3'], 'learner',
                          LEARNER_PARAMS) == ('learner', '')
    with pytest.raises(ParamsFileError, match="^-p joint_lo:=.*did you mean 'joint_low'"):
        check_ros_args(['--ros-args', '-p', 'joint_lo:=[-0.3]'], 'learner', LEARNER_PARAMS)
    with pytest.raises(ParamsFileError, match='not valid YAML'):
        check_ros_args(['--ros-args', '-p', 'joints:=[a,'], 'learner', LEARNER_PARAMS)
    with pytest.raises(ParamsFileError, match='does not apply to the node /r1/learner'):
        check_ros_args(['--ros-args', '-r', '__ns:=/r1', '--params-file', good], 'learner',
                       LEARNER_PARAMS)
    renamed = write(tmp_path, 'left:\n  ros__parameters:\n    seed: 1\n')
    assert check_ros_args(['--ros-args', '-r', '__node:=left', '--params-file', renamed],
                          'learner', LEARNER_PARAMS) == ('left', '')
    # Arguments before --ros-args are the program's, not rclpy's.
    assert check_ros_args(['-p', 'nothing:=1'], 'learner', LEARNER_PARAMS) == ('learner', '')
    # A node-specific override of another node is not ours to check.
    check_ros_args(['--ros-args', '-p', 'simulator:robot:=c'], 'learner', LEARNER_PARAMS)


def node_tables():
    from btac_ros.control.driver_config import ServoDriverConfig
    from btac_ros.control.simulator_config import SIMULATOR_PARAMS
    from btac_ros.control.tracker_config import TRACKER_PARAMS
    from btac_ros.core.settings import param_table
    from btac_ros.control.gamepad_config import GAMEPAD_PARAMS
    from btac_ros.ros.recorder_node import RECORDER_PARAMS
    return {'gamepad': GAMEPAD_PARAMS, 'learner': LEARNER_PARAMS, 'simulator': SIMULATOR_PARAMS,
            'marker_tracker': TRACKER_PARAMS, 'servo_driver': param_table(ServoDriverConfig),
            'recorder': RECORDER_PARAMS}


def test_every_shipped_and_documented_file_passes(tmp_path):
    tables = node_tables()
    files = [str(p) for p in sorted((ROOT / 'config').glob('*.yaml'))]
    for doc in sorted([ROOT / 'README.md', *(ROOT / 'docs').glob('*.md')]):
        for k, block in enumerate(re.findall(r'```yaml\n(.*?)```', doc.read_text(), re.S)):
            if set(yaml.safe_load(block) or {}) & set(tables):
                files.append(write(tmp_path, block, f'{doc.stem}_{k}.yaml'))
    assert len(files) > 8
    for path in files:
        for node in set(yaml.safe_load(pathlib.Path(path).read_text())) & set(tables):
            assert node_values(path, node, tables[node]), path


def test_the_generated_yaml_round_trips(tmp_path):
    values = node_values(write(tmp_path, param_yaml('learner', LEARNER_PARAMS, 'x')),
                         'learner', LEARNER_PARAMS)
    assert from_values(LearnerConfig, values) == LearnerConfig()
