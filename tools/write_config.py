"""Write config/*.yaml from the nodes' config dataclasses (the one source of every default).

``learner.yaml``, ``simulator.yaml`` and ``servo_driver.yaml`` hold every parameter of their
node; ``robot_<name>.yaml`` holds the learner parameters that match one simulated robot
(``btac_ros/robots/models.py``), to load with ``--params-file`` on top of the defaults. Run
``real_robot.yaml`` sets what a real robot through its driver needs (``mode: realtime``).
Run ``python tools/write_config.py`` after changing a config dataclass or a robot;
test/test_config_files.py fails while a file is out of date.
"""
import pathlib
import sys

from btac_ros.control.learner_config import LEARNER_PARAMS, robot_params
from btac_ros.core.settings import PAPER_ROBOT, Param, param_table, param_yaml, RATE_NAMES, \
    TUNED_ROBOT
from btac_ros.control.driver_config import ServoDriverConfig
from btac_ros.control.gamepad_config import GAMEPAD_PARAMS
from btac_ros.control.simulator_config import SIMULATOR_PARAMS
from btac_ros.control.tracker_config import TRACKER_PARAMS
from btac_ros.robots.models import MODELS

ROOT = pathlib.Path(__file__).resolve().parents[1]
TUNED = ', '.join(f'{k} {getattr(TUNED_ROBOT, k):g}' for k in RATE_NAMES
                  if getattr(TUNED_ROBOT, k) != getattr(PAPER_ROBOT, k))
LEARNER_HEADER = f"""Learner node defaults; `learner --help` lists the same.
[live]: settable while running.

The rates below are the paper's (sec. 5), `btac robot --settings paper`. Start a real robot
with them: they are what the paper ran on its hobby-servo robots. The 'tuned' profile,
`--settings tuned`:
  {TUNED}
learned faster on the simulated robots (docs/tuning.md, a departure from the paper); try it
when learning is too slow, by setting those parameters."""
FILES = {
    'learner': (LEARNER_PARAMS, LEARNER_HEADER),
    'simulator': (SIMULATOR_PARAMS, 'Simulator node defaults; `simulator --help` lists the '
                                    'same.'),
    'marker_tracker': (TRACKER_PARAMS, 'marker_tracker node defaults (docs/camera_progress.md): '
                                       "the simulator's camera set-up; `marker_tracker "
                                       "--help` lists the same."),
    'gamepad': (GAMEPAD_PARAMS, 'gamepad node defaults (docs/hands_on.md); `gamepad --help` '
                                'lists the same.'),
    'servo_driver': (param_table(ServoDriverConfig),
                     'servo_driver node defaults (docs/driver_contract.md); `servo_driver '
                     '--help` lists the same.'),
}


def texts():
    """Return {path: text} of every generated config file."""
    out = {ROOT / 'config' / f'{node}.yaml': param_yaml(node, params, header)
           for node, (params, header) in FILES.items()}
    for robot, m in MODELS.items():
        out[ROOT / 'config' / f'robot_{robot}.yaml'] = param_yaml(
            'learner', robot_params(m),
            f'Learner parameters for simulated Robot {robot.upper()} ({m.title}): '
            f'`--params-file config/robot_{robot}.yaml`.')
    docs = {p.name: p.description for p in LEARNER_PARAMS}
    out[ROOT / 'config' / 'real_robot.yaml'] = param_yaml(
        'learner', (Param('mode', 'realtime', docs['mode']),),
        'Learner parameters for a real robot through its driver (servo_driver, ros2_control):\n'
        'one step per control_period of the wall clock. Lockstep is for the btac_ros\n'
        "simulator only. Load it after the robot's own file:\n"
        '  learner --ros-args --params-file config/robot_a.yaml '
        '--params-file config/real_robot.yaml')
    return out


def main():
    for path, text in texts().items():
        path.write_text(text)
        print(f'wrote {path.relative_to(ROOT)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
