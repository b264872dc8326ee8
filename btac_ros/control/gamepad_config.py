"""Validated, frozen configuration of the ``gamepad`` node (ROS-free).

``GAMEPAD_PARAMS`` (the node's parameters, ``--help``, ``config/gamepad.yaml``) is derived
from the dataclass. The defaults are ``joy_node``'s where it has the same parameter.
"""
from dataclasses import dataclass

from btac_ros.control.contract import JOY_FRAME
from btac_ros.core.settings import check, is_finite_number, param_table, setting


@dataclass(frozen=True)
class GamepadConfig:
    """gamepad node settings; each field's metadata holds its meaning."""

    device: str = setting('', "the pad's evdev device (e.g. /dev/input/event5, or a "
                              "/dev/input/by-id/ name); '' = the first gamepad found")
    keyboard: bool = setting(False, "the terminal's keys instead of a pad (over SSH, no "
                                    'display needed): b e-stop, s resume, p pause, x carry '
                                    'back, r intervene on/off, arrows the d-pad')
    autorepeat_rate: float = setting(20.0, 'Hz at which the state is published again while '
                                           'anything is held (joy_node: 20)')
    deadzone: float = setting(0.05, 'an axis within this of 0 reads 0 (joy_node: 0.05)')
    frame_id: str = setting(JOY_FRAME, "header.frame_id of the messages (joy_node: 'joy')")

    def __post_init__(self):
        for name in ('device', 'frame_id'):
            check(isinstance(getattr(self, name), str), name, 'must be a string')
        check(isinstance(self.keyboard, bool), 'keyboard', 'must be true or false')
        check(is_finite_number(self.autorepeat_rate) and self.autorepeat_rate > 0,
              'autorepeat_rate', f'must be a finite number > 0, got {self.autorepeat_rate!r}')
        check(is_finite_number(self.deadzone) and 0 <= self.deadzone < 1, 'deadzone',
              f'must lie in [0, 1), got {self.deadzone!r}')


GAMEPAD_PARAMS = param_table(GamepadConfig)
