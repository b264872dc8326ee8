"""The contract module is the one place for topic names, types, QoS and widths."""
import ast
import pathlib

import pytest

from btac_ros.control import contract

ROOT = pathlib.Path(__file__).resolve().parents[1]
TOPICS = [v for v in vars(contract).values() if isinstance(v, contract.Topic)]
SERVICES = [v for v in vars(contract).values() if isinstance(v, contract.Service)]
# Files that type the names on purpose: this one pins them below, and the test drivers are
# written as a third party would write them, from the ROS names, not from our contract.
OWN_NAMES = {pathlib.Path(__file__).name, 'clock_driver.py', 'fake_drivers.py'}
# The public names (docs/driver_contract.md): a renamed topic or service fails here.
PUBLIC = {
    'JOINT_STATES': 'joint_states', 'WHEEL_ENCODER': 'wheel_encoder',
    'COMMANDS': 'forward_position_controller/commands', 'CLOCK': '/clock',
    'DIAGNOSTICS': '/diagnostics', 'REWARD': '~/reward', 'DISTANCE': '~/distance',
    'ODOM': 'odom', 'POSE': 'pose', 'JOY': 'joy', 'CAMERA_IMAGE': 'camera/image_raw',
    'CAMERA_INFO': 'camera/camera_info', 'LEARNER_STEP': '~/step',
    'SAVE_CHECKPOINT': '~/save_checkpoint', 'SET_LEARNING': '~/set_learning',
    'RESET': '~/reset', 'RELAX': '~/relax', 'SET_PARAMETERS': '~/set_parameters',
    'GET_STATE': '~/get_state', 'CHANGE_STATE': '~/change_state',
}


def names_of(topic):
    """Return every spelling of a topic a module could type in: relative and absolute."""
    return {topic.name, topic.absolute(), topic.name.lstrip('/'), topic.absolute().lstrip('/')}


def string_constants(path):
    """Yield (line, value) of every string constant in a Python file (f-string parts too)."""
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            yield node.lineno, node.value


def service_names(service):
    """Return the spellings of a service a module could type in: private and on its nodes."""
    base = service.name[2:] if service.name.startswith('~/') else service.name
    return {service.name, *(f'{node}/{base}' for node in contract.NODES),
            *(f'/{node}/{base}' for node in contract.NODES)}


def test_no_topic_or_service_string_outside_the_contract():
    wanted = {name: t for t in TOPICS for name in names_of(t)} | {
        t.type: t for t in TOPICS if t.type != 'std_msgs/msg/Float64'} | {
        name: s for s in SERVICES for name in service_names(s)}
    found = []
    for folder in ('btac_ros', 'benchmarks', 'tools', 'test'):
        for path in sorted((ROOT / folder).rglob('*.py')):
            if path == ROOT / 'btac_ros' / 'control' / 'contract.py' or path.name in OWN_NAMES:
                continue
            found += [f'{path.relative_to(ROOT)}:{line}: {value!r}'
                      for line, value in string_constants(path) if value in wanted]
    assert not found, 'topic or service names typed in outside control/contract.py:\n' + \
        '\n'.join(found)


def test_the_public_names_stay_as_documented():
    assert {k: getattr(contract, k).name for k in PUBLIC} == PUBLIC
    assert set(PUBLIC) <= {k for k, v in vars(contract).items()
                           if isinstance(v, (contract.Topic, contract.Service))}
    assert contract.RELAX.on(contract.SERVO_DRIVER_NODE) == 'servo_driver/relax'
    assert contract.SET_PARAMETERS.on('simulator') == 'simulator/set_parameters'


def test_the_grep_finds_a_topic_typed_in(tmp_path):
    path = tmp_path / 'node.py'
    path.write_text("pub = node.create_publisher(Int32, 'wheel_encoder', 10)\n"
                    "x = f'/{ns}/joint_states'\n")
    values = [v for _, v in string_constants(path)]
    assert 'wheel_encoder' in values and '/joint_states' in values


@pytest.mark.parametrize('topic, node, absolute', [
    (contract.JOINT_STATES, 'learner', '/joint_states'),
    (contract.COMMANDS, 'learner', '/forward_position_controller/commands'),
    (contract.REWARD, 'learner', '/learner/reward'),
    (contract.DISTANCE, 'learner2', '/learner2/distance'),
    (contract.CLOCK, 'simulator', '/clock'),
])
def test_names_resolve_in_the_root_namespace(topic, node, absolute):
    assert topic.absolute(node) == absolute


def test_sensor_readers_are_best_effort_and_commands_reliable():
    # A best-effort reader matches reliable and best-effort writers; commands must arrive.
    assert not contract.JOINT_STATES.qos.reliable and not contract.WHEEL_ENCODER.qos.reliable
    assert contract.COMMANDS.qos.reliable
    assert contract.WHEEL_ENCODER_BITS in contract.ENCODER_BITS
    assert set(contract.MODES) == {'lockstep', 'realtime'}
