"""Node parameter helpers: --help detection and text, declaration from the tables."""
from btac_ros.control.config import LEARNER_PARAMS
from btac_ros.ros.params import help_text, wants_help


def test_wants_help_only_before_ros_args():
    assert wants_help(['--help']) and wants_help(['-h'])
    assert not wants_help([])
    assert not wants_help(['--ros-args', '-p', 'x:=--help', '--help'])


def test_help_text_lists_every_parameter_with_its_default():
    text = help_text('learner', LEARNER_PARAMS, 'learner.yaml', 'Learner.')
    for p in LEARNER_PARAMS:
        assert f'  {p.name} ' in text and repr(p.default) in text
    assert text.startswith('usage: learner ')
