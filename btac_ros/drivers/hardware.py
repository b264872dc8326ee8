"""Open the servo board and the encoder of a :class:`ServoDriverConfig`; faults as one line.

Every fault found while opening raises :class:`StartupError` naming the parameter and the
cause: no I2C bus, no device at the address, a GPIO pin in use, a serial port missing.
The encoder is opened first, so a fault there leaves the servos untouched.

``hardware: mock`` replaces the I2C bus by :class:`FakePca9685`, the GPIO pins by gpiozero's
mock pin factory, and the serial port by a pyserial ``loop://`` port.
"""
import errno
import warnings

from btac_ros.core.settings import ConfigError
from btac_ros.drivers.encoder_inputs import GpioEncoder, NoEncoder, SerialEncoder
from btac_ros.drivers.fake_pca9685 import FakePca9685
from btac_ros.drivers.pca9685 import PCA9685

MOCK_SERIAL = 'loop://'


class StartupError(ConfigError):
    """A hardware fault at start-up: ``str()`` is one line naming the parameter and cause."""

    def __init__(self, name, problem):
        super().__init__(name, problem)
        self.args = (f'{name}: {problem}',)

    def __str__(self):
        return self.args[0]


def open_i2c(cfg):
    """Return the I2C bus: an ``smbus2.SMBus`` on /dev/i2c-<i2c_bus>, or the mock."""
    if cfg.hardware == 'mock':
        return FakePca9685(cfg.mock_log)
    from smbus2 import SMBus

    path = f'/dev/i2c-{cfg.i2c_bus}'
    try:
        return SMBus(cfg.i2c_bus)
    except FileNotFoundError:
        raise StartupError('i2c_bus', f'no I2C bus {path} (on a Raspberry Pi: enable I2C in '
                                      'raspi-config)') from None
    except PermissionError:
        raise StartupError('i2c_bus', f'no permission to open {path} (add the user to the '
                                      'i2c group)') from None
    except OSError as exc:
        raise StartupError('i2c_bus', f'cannot open {path}: {exc.strerror}') from None


def open_servo_bus(cfg):
    """Return the :class:`~btac_ros.drivers.bus_client.BusClient` of a Feetech or Dynamixel cfg."""
    return open_bus_port(cfg.protocol, cfg.port, cfg.baudrate, dict(zip(cfg.ids, cfg.models)),
                         cfg.retries)


def open_bus_port(protocol, port, baudrate, models, retries=2):
    """Return an open BusClient of ``protocol`` on ``port`` ({id: model}); StartupError if not."""
    try:
        from btac_ros.drivers.bus_client import BusClient
        return BusClient(protocol, port, baudrate, models, retries)
    except ImportError as exc:
        raise StartupError('hardware', f"{protocol.name} needs its SDK: pip install "
                                       f"'.[servos]' ({exc})") from None
    except Exception as exc:  # the SDKs raise pyserial's errors or their own OSError
        if getattr(exc, 'errno', None) == errno.ENOENT or 'No such file' in str(exc):
            raise StartupError('port', f'no serial port {port} (is the bus adapter '
                                       'plugged in?)') from None
        raise StartupError('port', f'cannot open {port}: {exc}') from None


def open_board(cfg, bus):
    """Return the PCA9685 at ``i2c_address``, started at ``pwm_frequency``."""
    board = PCA9685(bus, cfg.i2c_address)
    try:
        board.probe()
    except OSError as exc:
        where = f'0x{cfg.i2c_address:02x} on I2C bus {cfg.i2c_bus}'
        if exc.errno in (errno.EREMOTEIO, errno.ENXIO, errno.EIO):
            raise StartupError('i2c_address', f'no device answers at {where} (check the '
                                              'wiring and the address jumpers)') from None
        raise StartupError('i2c_address', f'cannot read {where}: {exc.strerror}') from None
    board.start(cfg.pwm_frequency)
    return board


def open_encoder(cfg):
    """Return the encoder of ``cfg.encoder``."""
    if cfg.encoder == 'none':
        return NoEncoder()
    if cfg.encoder == 'gpio':
        return _open_gpio(cfg)
    return _open_serial(cfg)


def _open_gpio(cfg):
    from gpiozero import GPIOPinInUse, GPIOZeroError, PinFactoryFallback

    factory = None
    if cfg.hardware == 'mock':
        from gpiozero.pins.mock import MockFactory
        factory = MockFactory()
    a, b = cfg.encoder_pins
    # gpiozero warns once per pin factory it could not load; they go into the one line.
    with warnings.catch_warnings(record=True) as fallbacks:
        warnings.simplefilter('always', PinFactoryFallback)
        try:
            return GpioEncoder(a, b, reverse=cfg.encoder_reverse, pin_factory=factory)
        except GPIOPinInUse as exc:
            raise StartupError('encoder_pins', f'GPIO pin in use: {exc}') from None
        except (GPIOZeroError, OSError, RuntimeError) as exc:
            # The real pin factories (lgpio, RPi.GPIO) raise their own errors for a busy pin.
            tried = '; '.join(str(w.message) for w in fallbacks
                              if issubclass(w.category, PinFactoryFallback))
            raise StartupError('encoder_pins', f'cannot open GPIO {a} and {b}: {exc}'
                               + (f' ({tried})' if tried else '')) from None


def _open_serial(cfg):
    import serial

    url = MOCK_SERIAL if cfg.hardware == 'mock' else cfg.serial_port
    try:
        port = serial.serial_for_url(url, baudrate=cfg.serial_baud, timeout=0)
    except (serial.SerialException, ValueError) as exc:
        if getattr(exc, 'errno', None) == errno.ENOENT:
            raise StartupError('serial_port', f'no serial port {url} (is the microcontroller '
                                              'plugged in?)') from None
        raise StartupError('serial_port', f'cannot open {url}: {exc}') from None
    return SerialEncoder(port, cfg.encoder_max_jump, reverse=cfg.encoder_reverse)
