"""Validated, frozen configuration of the ``servo_driver`` node.

Each field is a ROS parameter (``param_table`` gives the node's table, its ``--help`` and
``config/servo_driver.yaml``). Validation raises ``ConfigError`` naming the parameter; a
fault found while opening the hardware is a
:class:`btac_ros.drivers.hardware.StartupError`, also one line.
"""
from dataclasses import dataclass

from btac_ros.control.contract import MAX_JOINTS
from btac_ros.core.settings import check, is_finite_number, is_int, setting
from btac_ros.drivers import pca9685, vendors

HARDWARE = ('pca9685', 'mock') + vendors.NAMES
ENCODERS = ('auto', 'gpio', 'serial', 'none')
ON_TIMEOUT = ('hold', 'relax')
MAX_SERVOS = pca9685.CHANNELS   # one board


@dataclass(frozen=True)
class ServoDriverConfig:
    """Settings of the hobby-servo driver (PCA9685 board or a serial servo bus; the wheel)."""

    joints: tuple = setting(('joint1', 'joint2'),
                            "joint names, as the learner's `joints`: order of the command array")
    channels: tuple = setting((0, 1), 'PCA9685 channel (0..15) of each joint')
    joint_low: tuple = setting((-0.5, -0.5), "angle in rad at pulse_low_us, per joint (the "
                                             "learner's joint_low); commands are clamped to it")
    joint_high: tuple = setting((0.5, 0.5), "angle in rad at pulse_high_us, per joint (the "
                                            "learner's joint_high); commands are clamped to it")
    pulse_low_us: tuple = setting((1200.0, 1200.0),
                                  'servo pulse width in us at joint_low, per joint (calibration)')
    pulse_high_us: tuple = setting((1800.0, 1800.0),
                                   'pulse width in us at joint_high, per joint; below '
                                   'pulse_low_us for a reversed servo')
    pwm_frequency: float = setting(50.0, 'servo PWM frequency in Hz (hobby servos: 50)')
    i2c_bus: int = setting(1, 'I2C bus number: /dev/i2c-N (1 on a Raspberry Pi)')
    i2c_address: int = setting(0x40, '7-bit I2C address of the PCA9685 (64 = 0x40, no '
                                     'address jumpers)')
    hardware: str = setting('pca9685', "'pca9685' (smbus2 on i2c_bus), 'mock' (in-memory "
                                       "register file, runs anywhere), or a serial servo bus: "
                                       "'feetech' (STS, SCS) or 'dynamixel' (X, protocol 2.0)")
    port: str = setting('/dev/ttyUSB0', "feetech/dynamixel: the bus adapter's serial port")
    baudrate: int = setting(0, 'feetech/dynamixel: bus baud rate (0 = the vendor default: '
                               '1000000 for Feetech, 57600 for Dynamixel)')
    ids: tuple = setting((1, 2), 'feetech/dynamixel: bus id of each joint, in joints order')
    models: tuple = setting((), "feetech/dynamixel: servo model per joint, or one for all: "
                                "'sts3215', 'scs0009' (Feetech), 'xl330-m288', 'xl430-w250' "
                                "(Dynamixel); empty: sts3215 or xl430-w250")
    ticks_low: tuple = setting((1722, 1722), 'feetech/dynamixel: goal/present position in '
                                             'ticks at joint_low, per joint (btac servos '
                                             'calibrate)')
    ticks_high: tuple = setting((2374, 2374), 'feetech/dynamixel: ticks at joint_high, per '
                                              'joint; below ticks_low for a reversed servo')
    max_temperature: float = setting(70.0, 'feetech/dynamixel: a servo above this (deg C) is '
                                           'held, torque off')
    min_voltage: float = setting(4.5, 'feetech/dynamixel: a servo below this supply (V) is '
                                      'held, torque off')
    max_voltage: float = setting(12.6, 'feetech/dynamixel: a servo above this supply (V) is '
                                       'held, torque off')
    torque_limit: float = setting(1.0, "feetech/dynamixel: torque limit, 0..1 of the model's "
                                       'range')
    retries: int = setting(2, 'feetech/dynamixel: a read without a status packet is retried '
                              'this many times')
    mock_log: str = setting('', "mock: CSV file register,value of every byte written; '' = "
                                'none')
    encoder: str = setting('auto', "'gpio' (quadrature on encoder_pins), 'serial' (a counter "
                                   "on serial_port, one integer per line), 'none', or 'auto': "
                                   "gpio beside a PCA9685 (a Raspberry Pi, sec. 5), none on a "
                                   'serial bus (a PC: no GPIO; set serial for a wheel)')
    encoder_pins: tuple = setting((17, 27), 'gpio: BCM numbers of the A and B pins')
    serial_port: str = setting('/dev/ttyACM0', 'serial: port of the counting microcontroller '
                                               '(mock: a loop:// port instead)')
    serial_baud: int = setting(115200, 'serial: baud rate')
    encoder_reverse: bool = setting(False, 'count the other way (the wheel counts down when '
                                           'the robot moves forward)')
    encoder_max_jump: int = setting(1000, 'serial: a larger change between two counts is no '
                                          'motion: a counter reset if back near 0, else a glitch')
    publish_rate: float = setting(50.0, 'joint_states and wheel_encoder rate in Hz')
    command_timeout: float = setting(1.0, 's without a valid command before on_timeout applies '
                                          '(0 = never)')
    on_timeout: str = setting('hold', "after command_timeout: 'hold' the targets or 'relax' "
                                      '(PWM full off, servos limp) until the next command')
    rest_pose: tuple = setting((), 'angles in rad for start-up and shutdown, per joint; empty: '
                                   'start in the middle of the range, full off on shutdown')
    autostart: bool = setting(True, 'configure and activate at start; false: a managed node '
                                    'that waits in unconfigured for ~/change_state')

    def __post_init__(self):
        check(self.hardware in HARDWARE, 'hardware',
              f'must be one of {", ".join(map(repr, HARDWARE))}, got {self.hardware!r}')
        most = MAX_JOINTS if self.bus else MAX_SERVOS
        joints = self.joints if isinstance(self.joints, (list, tuple)) else None
        check(joints is not None and 1 <= len(joints) <= most, 'joints',
              f'must be a list of 1 to {most} joint names, got {self.joints!r}')
        check(all(isinstance(j, str) and j for j in joints) and len(set(joints)) == len(joints),
              'joints', f'must be distinct non-empty names, got {list(joints)}')
        object.__setattr__(self, 'joints', tuple(joints))
        n = len(joints)
        for name in ('joint_low', 'joint_high'):
            self._per_joint(name, is_finite_number, 'finite numbers', float)
        for j in range(n):
            check(self.joint_low[j] < self.joint_high[j], 'joint_high',
                  f'must exceed joint_low for {joints[j]}, got {self.joint_high[j]} <= '
                  f'{self.joint_low[j]}')
        if self.bus:
            self._check_bus()
        else:
            self._check_pwm()
        self._check_common()

    def _check_pwm(self):
        joints = self.joints
        n = len(joints)
        channels = self._per_joint('channels', is_int, 'PCA9685 channels')
        for c in channels:
            check(0 <= c < pca9685.CHANNELS, 'channels',
                  f'must be 0..{pca9685.CHANNELS - 1}, got {c}')
        twice = sorted({c for c in channels if channels.count(c) > 1})
        check(not twice, 'channels', f'channel {", ".join(map(str, twice))} used twice')
        for name in ('pulse_low_us', 'pulse_high_us'):
            self._per_joint(name, is_finite_number, 'finite numbers', float)
        check(is_finite_number(self.pwm_frequency) and self.pwm_frequency > 0, 'pwm_frequency',
              f'must be a finite number > 0, got {self.pwm_frequency!r}')
        scale = pca9685.prescale(self.pwm_frequency)
        check(pca9685.PRESCALE_MIN <= scale <= pca9685.PRESCALE_MAX, 'pwm_frequency',
              f'{self.pwm_frequency} Hz is outside what the PCA9685 makes (about 24..1526 Hz)')
        period_us = 1e6 / pca9685.actual_frequency(scale)
        for name in ('pulse_low_us', 'pulse_high_us'):
            for j, pulse in enumerate(getattr(self, name)):
                check(0 < pulse < period_us, name, f'{pulse} us for {joints[j]} must lie in '
                      f'(0, {period_us:.0f}) us, the PWM period')
        for j in range(n):
            check(self.pulse_low_us[j] != self.pulse_high_us[j], 'pulse_high_us',
                  f'must differ from pulse_low_us for {joints[j]}')
        check(is_int(self.i2c_bus) and self.i2c_bus >= 0, 'i2c_bus',
              f'must be an integer >= 0, got {self.i2c_bus!r}')
        check(is_int(self.i2c_address) and 0x03 <= self.i2c_address <= 0x77, 'i2c_address',
              f'must be a 7-bit address 3..119 (0x03..0x77), got {self.i2c_address!r}')

    def _check_bus(self):
        joints, protocol = self.joints, self.protocol
        vendor = protocol.name
        check(isinstance(self.port, str) and self.port, 'port', 'must be a serial port path')
        if self.baudrate == 0:
            object.__setattr__(self, 'baudrate', protocol.default_baud)
        check(is_int(self.baudrate) and self.baudrate > 0, 'baudrate',
              f'must be an integer > 0 (0 = the vendor default), got {self.baudrate!r}')
        ids = self._per_joint('ids', is_int, 'integer bus ids')
        for i in ids:
            check(0 <= i <= protocol.max_id, 'ids', f'must be 0..{protocol.max_id}, got {i}')
        twice = sorted({i for i in ids if ids.count(i) > 1})
        check(not twice, 'ids', f'id {", ".join(map(str, twice))} used twice')
        models = tuple(self.models or (protocol.default_model,))
        if len(models) == 1:
            models = models * len(joints)
        check(len(models) == len(joints), 'models',
              f'must give one model per joint ({len(joints)}) or one for all, got {len(models)}')
        for m in models:
            check(m in protocol.models, 'models', f'{m!r} is not a {vendor} model: '
                  f'{", ".join(protocol.models)}')
        object.__setattr__(self, 'models', models)
        problem = protocol.check_models([protocol.models[m] for m in models])
        check(problem is None, 'models', problem)
        for name in ('ticks_low', 'ticks_high'):
            ticks = self._per_joint(name, is_int, 'integer ticks')
            for j, t in enumerate(ticks):
                top = protocol.models[models[j]].max_ticks
                check(0 <= t <= top, name, f'{t} for {joints[j]} must lie in 0..{top} '
                      f'({models[j]})')
        for j in range(len(joints)):
            check(self.ticks_low[j] != self.ticks_high[j], 'ticks_high',
                  f'must differ from ticks_low for {joints[j]}')
        for name in ('max_temperature', 'min_voltage', 'max_voltage'):
            value = getattr(self, name)
            check(is_finite_number(value) and value > 0, name,
                  f'must be a finite number > 0, got {value!r}')
        check(self.min_voltage < self.max_voltage, 'max_voltage',
              f'must exceed min_voltage, got {self.max_voltage} <= {self.min_voltage}')
        check(is_finite_number(self.torque_limit) and 0 < self.torque_limit <= 1,
              'torque_limit', f'must lie in (0, 1], got {self.torque_limit!r}')
        check(is_int(self.retries) and self.retries >= 0, 'retries',
              f'must be an integer >= 0, got {self.retries!r}')

    def _check_common(self):
        joints = self.joints
        n = len(joints)
        for name, choices in (('encoder', ENCODERS), ('on_timeout', ON_TIMEOUT)):
            value = getattr(self, name)
            check(value in choices, name,
                  f'must be one of {", ".join(map(repr, choices))}, got {value!r}')
        if self.encoder == 'auto':
            object.__setattr__(self, 'encoder', 'none' if self.bus else 'gpio')
        for name in ('mock_log', 'serial_port'):
            check(isinstance(getattr(self, name), str), name, 'must be a string')
        pins = self.encoder_pins
        check(isinstance(pins, (list, tuple)) and len(pins) == 2 and all(map(is_int, pins))
              and all(p >= 0 for p in pins), 'encoder_pins',
              f'must be two GPIO numbers [A, B], got {pins!r}')
        object.__setattr__(self, 'encoder_pins', tuple(pins))
        check(is_int(self.serial_baud) and self.serial_baud > 0, 'serial_baud',
              f'must be an integer > 0, got {self.serial_baud!r}')
        check(isinstance(self.encoder_reverse, bool), 'encoder_reverse', 'must be true or false')
        check(is_int(self.encoder_max_jump) and self.encoder_max_jump > 0, 'encoder_max_jump',
              f'must be an integer > 0, got {self.encoder_max_jump!r}')
        check(is_finite_number(self.publish_rate) and self.publish_rate > 0, 'publish_rate',
              f'must be a finite number > 0, got {self.publish_rate!r}')
        check(is_finite_number(self.command_timeout) and self.command_timeout >= 0,
              'command_timeout', f'must be a finite number >= 0, got {self.command_timeout!r}')
        # An empty array parameter reads back as None (an empty YAML list) or [].
        rest = () if self.rest_pose is None else self.rest_pose
        check(isinstance(rest, (list, tuple)) and len(rest) in (0, n)
              and all(map(is_finite_number, rest)), 'rest_pose',
              f'must be empty or {n} finite angles in rad, got {self.rest_pose!r}')
        for j, angle in enumerate(rest):
            check(self.joint_low[j] <= angle <= self.joint_high[j], 'rest_pose',
                  f'{angle} rad for {joints[j]} is outside [{self.joint_low[j]}, '
                  f'{self.joint_high[j]}]')
        object.__setattr__(self, 'rest_pose', tuple(float(a) for a in rest))

    def _per_joint(self, name, ok, what, convert=None):
        value = getattr(self, name)
        n = len(self.joints)
        check(isinstance(value, (list, tuple)) and len(value) == n, name,
              f'must hold one value per joint ({n}: {", ".join(self.joints)}), got {value!r}')
        check(all(map(ok, value)), name, f'must be {what}, got {list(value)}')
        value = tuple(convert(v) for v in value) if convert else tuple(value)
        object.__setattr__(self, name, value)
        return value

    @property
    def bus(self):
        """Return True for a serial servo bus (Feetech or Dynamixel), False for PWM servos."""
        return self.hardware in vendors.PROTOCOLS

    @property
    def protocol(self):
        """Return the bus vendor's protocol object (:mod:`btac_ros.drivers.vendors`), or None."""
        return vendors.PROTOCOLS.get(self.hardware)

    @property
    def start_pose(self):
        """Angles at start-up: ``rest_pose``, else the middle of each joint's range."""
        if self.rest_pose:
            return self.rest_pose
        return tuple((lo + hi) / 2 for lo, hi in zip(self.joint_low, self.joint_high))

