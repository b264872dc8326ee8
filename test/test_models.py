"""Robot definitions: one name list, each robot's URDF, joints, servo ranges and gait agree."""
import xml.etree.ElementTree as ET

import pytest

from btac_ros.robots.models import check_robot, model, MODELS, RobotModel, ROBOTS
from btac_ros.robots.servo_model import ServoConfig


def test_one_name_list():
    assert ROBOTS == ('a', 'b', 'c') == tuple(MODELS)
    assert [model(r).n_joints for r in ROBOTS] == [2, 2, 8]
    with pytest.raises(ValueError, match="'a', 'b', 'c'"):
        check_robot('d')
    with pytest.raises(ValueError, match='robot'):
        model('A')


@pytest.mark.parametrize('robot', ROBOTS)
def test_urdf_has_the_joints_within_limits(robot):
    m = model(robot)
    joints = {j.get('name'): j for j in ET.parse(m.urdf).getroot().iter('joint')}
    for name, low, high in zip(m.joint_names, m.servo.low, m.servo.high):
        assert joints[name].get('type') == 'revolute'
        limit = joints[name].find('limit')
        assert float(limit.get('lower')) <= low < high <= float(limit.get('upper'))
    assert all(len(pose) == m.n_joints for pose in m.gait)


def test_bad_definitions():
    servo = ServoConfig(low=(-0.5, -0.5), high=(0.5, 0.5))
    urdf = MODELS['a'].urdf
    with pytest.raises(ValueError, match='joints'):
        RobotModel('x', 'x', urdf, ('j1', 'j2', 'j3'), servo, ((0, 0, 0),))
    with pytest.raises(ValueError, match='indices'):
        RobotModel('x', 'x', urdf, ('j1', 'j2'), servo, ((0, 8),))
    with pytest.raises(ValueError, match='indices'):
        RobotModel('x', 'x', urdf, ('j1', 'j2'), servo, ((0, 0, 0),))
