"""config/*.yaml are generated from the config dataclasses (tools/write_config.py)."""
import dataclasses
import importlib.util
import pathlib

import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location('write_config', ROOT / 'tools' / 'write_config.py')
write_config = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(write_config)


@pytest.mark.parametrize('path, text', sorted(write_config.texts().items()))
def test_config_file_is_current(path, text):
    assert path.read_text() == text, f'{path.name} is out of date: run tools/write_config.py'


def test_generated_yaml_holds_the_dataclass_defaults():
    from btac_ros.control.learner_config import LearnerConfig
    from btac_ros.control.driver_config import ServoDriverConfig
    from btac_ros.control.simulator_config import SimulatorConfig
    from btac_ros.control.tracker_config import TrackerConfig
    for node, cls in (('learner', LearnerConfig), ('simulator', SimulatorConfig),
                      ('servo_driver', ServoDriverConfig), ('marker_tracker', TrackerConfig)):
        ros = yaml.safe_load((ROOT / 'config' / f'{node}.yaml').read_text())[node][
            'ros__parameters']
        fields = {f.name: list(f.default) if isinstance(f.default, tuple) else f.default
                  for f in dataclasses.fields(cls)}
        assert ros == fields
        assert all(f.metadata.get('doc') for f in dataclasses.fields(cls))
        cls()  # the defaults are valid
