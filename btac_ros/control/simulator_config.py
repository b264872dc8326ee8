"""Validated, frozen configuration of the simulator node (ROS-free).

``SIMULATOR_PARAMS`` (the node's parameters, ``--help``) is derived from the dataclass, and
``config/simulator.yaml`` is checked against it in a test.
"""
from dataclasses import dataclass

from btac_ros.control.contract import MODES
from btac_ros.core.settings import check, is_finite_number, PAPER_TASK, param_table, setting
from btac_ros.robots.camera_layout import default_area
from btac_ros.drivers import vendors
from btac_ros.robots.models import model, ROBOTS
from btac_ros.robots.variants import check_scale


@dataclass(frozen=True)
class SimulatorConfig:
    """Simulator node settings; each field's metadata holds its meaning."""

    robot: str = setting('a', f'robot: {", ".join(map(repr, ROBOTS))}, or the absolute path of '
                              'a robot file (docs/your_robot.md)')
    mode: str = setting('lockstep', "'lockstep': one control period per command; 'realtime': "
                                    'wall-clock physics')
    control_period: float = setting(PAPER_TASK.control_period,
                                    'simulated s per command in lockstep')
    physics_hz: float = setting(0.0, "physics rate in Hz (0 = the robot's own: 240 for A and B, "
                                     '120 for C)')
    servo_speed: float = setting(0.0, "servo speed limit in rad/s (0 = the robot's default)")
    seed: int = setting(0, 'seed of the start pose')
    variant: int = setting(0, 'randomized robot (btac_ros/robots/variants.py): 0 = as built; '
                              'seeds 1000 and up are held out for measurement')
    variant_scale: float = setting(1.0, 'a held-out variant (1000 and up) with every range '
                                        'widened K times: out of distribution (1 = as drawn)')
    publish_rate: float = setting(50.0, 'realtime: joint_states and encoder rate in Hz')
    encoder_bits: int = setting(32, 'emulated counter width of wheel_encoder: 16 or 32')
    idle_republish: float = setting(0.5, 'lockstep: wall-clock s between re-publications of '
                                         'the last observation when idle')
    start_index: tuple = setting((), 'joint position indices of the start pose at the next '
                                     '~/reset (empty: drawn with the seed)', live=True)
    camera: bool = setting(False, 'publish camera/image_raw and camera/camera_info of a fixed '
                                  'camera over a marked floor area (rendered only while '
                                  'subscribed)')
    camera_area: tuple = setting(default_area(), 'the marked area x0, y0, x1, y1 (m): floor '
                                                 'markers at its corners, the camera over it')
    carry_back: bool = setting(True, 'camera: carry the robot back to the area centre when it '
                                     'has left the area, between two control periods')
    truth_csv: str = setting('', "camera: log the body's true position per observation "
                                 "(stamp_ns,x,y); '' = none")
    bus: str = setting('', "'feetech' or 'dynamixel': the robot's servos on a serial bus on a "
                           'pty (ids 1..N) and its wheel as a serial counter on a second pty, '
                           "for servo_driver, instead of joint_states (realtime mode); '' = "
                           'off')
    bus_port: str = setting('', "bus: a symlink to make to the bus's pty ('' = none; the log "
                                'names the pty)')
    encoder_port: str = setting('', "bus: a symlink to make to the wheel counter's pty")

    @property
    def servo(self):
        """Return the robot's servo settings with ``servo_speed`` applied (0: the robot's)."""
        import dataclasses
        servo = model(self.robot).servo
        return dataclasses.replace(servo, max_speed=self.servo_speed) if self.servo_speed > 0 \
            else servo

    def __post_init__(self):
        try:
            model(self.robot)
        except ValueError as exc:
            check(False, 'robot', str(exc))
        if self.physics_hz == 0:
            object.__setattr__(self, 'physics_hz', model(self.robot).physics_hz)
        check(self.mode in MODES, 'mode',
              f'must be one of {", ".join(map(repr, MODES))}, got {self.mode!r}')
        for name in ('control_period', 'physics_hz', 'publish_rate', 'idle_republish'):
            value = getattr(self, name)
            check(is_finite_number(value) and value > 0, name,
                  f'must be a finite number > 0, got {value!r}')
        n_sub = self.control_period * self.physics_hz
        check(abs(n_sub - round(n_sub)) < 1e-6 and round(n_sub) >= 1, 'control_period',
              f'times physics_hz must be a whole number of physics steps, got {n_sub:g}')
        check(is_finite_number(self.servo_speed) and self.servo_speed >= 0, 'servo_speed',
              f"must be a finite number >= 0 (0 = the robot's default), got "
              f'{self.servo_speed!r}')
        check(isinstance(self.seed, int) and not isinstance(self.seed, bool)
              and self.seed >= 0, 'seed', f'must be an integer >= 0, got {self.seed!r}')
        check(isinstance(self.variant, int) and not isinstance(self.variant, bool)
              and self.variant >= 0, 'variant', f'must be an integer >= 0, got {self.variant!r}')
        try:
            check_scale(self.variant_scale, self.variant)
        except ValueError as exc:
            check(False, 'variant_scale', str(exc))
        object.__setattr__(self, 'start_index', check_start_index(self.start_index,
                                                                  model(self.robot)))
        check(self.bus in ('',) + vendors.NAMES, 'bus',
              f"must be '' or one of {', '.join(map(repr, vendors.NAMES))}, got {self.bus!r}")
        check(not self.bus or self.mode == 'realtime', 'bus',
              "needs mode 'realtime' (the servo bus runs on the wall clock)")
        for name in ('bus_port', 'encoder_port'):
            check(isinstance(getattr(self, name), str), name, 'must be a path or empty')
        area = tuple(self.camera_area or ())
        check(len(area) == 4 and all(map(is_finite_number, area)) and area[2] > area[0]
              and area[3] > area[1], 'camera_area',
              f'must be x0, y0, x1, y1 with x1 > x0 and y1 > y0, got {list(area)}')
        object.__setattr__(self, 'camera_area', tuple(float(v) for v in area))
        for name in ('camera', 'carry_back'):
            check(isinstance(getattr(self, name), bool), name, 'must be true or false')
        check(isinstance(self.truth_csv, str), 'truth_csv', 'must be a string')
        check(self.encoder_bits in (16, 32) and not isinstance(self.encoder_bits, bool),
              'encoder_bits', f'must be one of 16, 32, got {self.encoder_bits!r}')


def check_start_index(index, robot_model):
    """Return ``index`` as a tuple of N position indices (or empty); ConfigError if bad."""
    index = tuple(index or ())
    n, p = len(robot_model.joint_names), robot_model.servo.positions
    check(not index or (len(index) == n and all(
        isinstance(i, int) and not isinstance(i, bool) and 0 <= i < p for i in index)),
        'start_index', f'must be empty or {n} integers in 0..{p - 1}, got {list(index)}')
    return index


SIMULATOR_PARAMS = param_table(SimulatorConfig)
