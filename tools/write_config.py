"""Write config/*.yaml from the nodes' config dataclasses (the one source of every default).

Run ``python tools/write_config.py`` after changing a config dataclass; test/test_config_files.py
fails while a file is out of date.
"""
import pathlib
import sys

from btac_ros.control.config import LEARNER_PARAMS
from btac_ros.core.settings import param_table, param_yaml
from btac_ros.drivers.config import ServoDriverConfig
from btac_ros.robots.config import SIMULATOR_PARAMS

ROOT = pathlib.Path(__file__).resolve().parents[1]
FILES = {
    'learner': (LEARNER_PARAMS, 'Learner node defaults; `learner --help` lists the same. '
                                '[live]: settable while running.'),
    'simulator': (SIMULATOR_PARAMS, 'Simulator node defaults; `simulator --help` lists the '
                                    'same.'),
    'servo_driver': (param_table(ServoDriverConfig),
                     'servo_driver node defaults (docs/driver_contract.md); `servo_driver '
                     '--help` lists the same.'),
}


def texts():
    """Return {path: text} of every generated config file."""
    return {ROOT / 'config' / f'{node}.yaml': param_yaml(node, params, header)
            for node, (params, header) in FILES.items()}


def main():
    for path, text in texts().items():
        path.write_text(text)
        print(f'wrote {path.relative_to(ROOT)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
