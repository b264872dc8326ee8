"""Node parameter helpers: --help detection and text, read-only and live declaration."""
import pytest

from btac_ros.control.learner_config import LEARNER_PARAMS
from btac_ros.ros.params import declare, help_text, wants_help
from ros_helpers import fresh_domain, InProcess


def test_wants_help_only_before_ros_args():
    assert wants_help(['--help']) and wants_help(['-h'])
    assert not wants_help([])
    assert not wants_help(['--ros-args', '-p', 'x:=--help', '--help'])


def test_help_text_lists_every_parameter_with_its_default_and_marks_live_ones():
    text = help_text('learner', LEARNER_PARAMS, 'learner.yaml', 'Learner.')
    for p in LEARNER_PARAMS:
        mark = '*' if p.live else ' '
        assert f' {mark}{p.name} ' in text and repr(p.default) in text
    assert text.startswith('usage: learner ')
    assert any(p.live for p in LEARNER_PARAMS) and not all(p.live for p in LEARNER_PARAMS)


@pytest.fixture
def node():
    g = InProcess(fresh_domain())
    try:
        yield g.node('learner', alpha_pi=0.05)
    finally:
        g.close()


def test_declared_read_only_unless_live(node):
    from rclpy.parameter import Parameter
    values = declare(node, LEARNER_PARAMS)
    assert values['alpha_pi'] == 0.05 and values['joints'] == ['joint1', 'joint2']
    for p in LEARNER_PARAMS:
        assert node.describe_parameter(p.name).read_only == (not p.live)
    (result,) = node.set_parameters([Parameter('joints', value=['a'])])
    assert not result.successful and 'read-only parameter: joints' in result.reason
    assert node.get_parameter('joints').value == ['joint1', 'joint2']
    (result,) = node.set_parameters([Parameter('alpha_pi', value=0.2)])
    assert result.successful and node.get_parameter('alpha_pi').value == 0.2
