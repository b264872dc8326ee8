"""Wheel encoders: gpio quadrature on gpiozero's mock pins, the serial counter, resets."""
import pytest
import serial
from gpiozero.pins.mock import MockFactory

from btac_ros.drivers import encoder_inputs as encoders
from btac_ros.control.driver_config import ServoDriverConfig
from btac_ros.drivers.hardware import StartupError
from btac_ros.drivers.hardware import open_encoder

A, B = 17, 27


def quadrature(factory, cycles):
    """Drive the A/B pins through ``cycles`` full cycles (negative: backwards).

    Forward, A leads B: A low, B low, A high, B high (the inputs are pulled up, so low is
    active); backwards, B leads A.
    """
    first, second = (factory.pin(A), factory.pin(B)) if cycles > 0 else \
        (factory.pin(B), factory.pin(A))
    for _ in range(abs(cycles)):
        first.drive_low()
        second.drive_low()
        first.drive_high()
        second.drive_high()


@pytest.fixture
def factory():
    factory = MockFactory()
    yield factory
    factory.reset()


def test_gpio_counts_quadrature_cycles_forward_and_back(factory):
    encoder = encoders.GpioEncoder(A, B, pin_factory=factory)
    quadrature(factory, 5)
    assert encoder.count == 5
    quadrature(factory, -7)
    assert encoder.count == -2
    quadrature(factory, 300)                              # unbounded (gpiozero max_steps=0)
    assert encoder.count == 298
    encoder.close()


def test_gpio_half_a_cycle_is_no_step(factory):
    encoder = encoders.GpioEncoder(A, B, pin_factory=factory)
    factory.pin(A).drive_low()
    factory.pin(B).drive_low()
    factory.pin(B).drive_high()                           # back, no full cycle
    factory.pin(A).drive_high()
    assert encoder.count == 0
    encoder.close()


def test_gpio_reverse_counts_the_other_way(factory):
    encoder = encoders.GpioEncoder(A, B, reverse=True, pin_factory=factory)
    quadrature(factory, 3)
    assert encoder.count == -3
    encoder.close()


def test_mock_gpio_pin_in_use_is_a_startup_error():
    cfg = ServoDriverConfig(hardware='mock', encoder='gpio', encoder_pins=(5, 5))
    with pytest.raises(StartupError, match='^encoder_pins: GPIO pin in use'):
        open_encoder(cfg)


def loop_encoder(max_jump=1000, reverse=False):
    port = serial.serial_for_url('loop://', timeout=0)
    return port, encoders.SerialEncoder(port, max_jump, reverse=reverse)


def test_serial_reads_the_last_whole_line():
    port, encoder = loop_encoder()
    port.write(b'0\n5\r\n12\n1')                          # '1' is half a line
    assert encoder.poll() == 3 and encoder.count == 12
    port.write(b'7\n')
    assert encoder.poll() == 1 and encoder.count == 17
    assert encoder.poll() == 0 and encoder.count == 17
    assert encoder.counters[encoders.MALFORMED] == 0
    encoder.close()


def test_serial_malformed_lines_are_counted_and_skipped():
    port, encoder = loop_encoder()
    port.write(b'40\nabc\n4 2\n\n-\n\xff\xfe\n' + b'9' * 100 + b'\n41\n')
    encoder.poll()
    assert encoder.count == 41 and encoder.counters[encoders.MALFORMED] == 6
    port.write(b'8' * 200)                                # no newline at all: noise
    encoder.poll()
    assert encoder.counters[encoders.MALFORMED] == 7 and encoder.count == 41
    encoder.close()


def test_serial_counter_reset_keeps_the_output_cumulative():
    port, encoder = loop_encoder(max_jump=1000)
    port.write(b'5000\n5600\n0\n30\n')                    # the microcontroller restarted
    encoder.poll()
    assert encoder.count == 5600 + 30
    assert encoder.counters[encoders.RESETS] == 1
    port.write(b'-20\n')                                  # backwards after the reset: motion
    encoder.poll()
    assert encoder.count == 5600 - 20 and encoder.counters[encoders.RESETS] == 1
    encoder.close()


def test_serial_jump_away_from_zero_is_a_glitch_passed_on():
    port, encoder = loop_encoder(max_jump=1000)
    port.write(b'100\n90000\n90010\n')
    encoder.poll()
    assert encoder.count == 90010
    assert (encoder.counters[encoders.GLITCHES], encoder.counters[encoders.RESETS]) == (1, 0)
    encoder.close()


def test_serial_reverse_and_negative_counts():
    port, encoder = loop_encoder(reverse=True)
    port.write(b'-15\n')
    encoder.poll()
    assert encoder.count == 15
    encoder.close()


def test_serial_port_failure_is_counted_and_the_count_kept():
    port, encoder = loop_encoder()
    port.write(b'25\n')
    encoder.poll()
    port.close()                                          # reads now raise
    assert encoder.poll() == 0
    assert encoder.count == 25 and encoder.counters[encoders.SERIAL_ERRORS] == 1


def test_reset_tracker_small_changes_are_motion():
    tracker = encoders.ResetTracker(max_jump=10)
    assert [tracker.update(x) for x in (0, 3, 13, 4, 0, 500, 2)] == [0, 3, 13, 4, 0, 500, 502]
    assert (tracker.resets, tracker.glitches) == (1, 1)


def test_mock_serial_is_a_loop_port_and_a_missing_port_a_startup_error():
    encoder = open_encoder(ServoDriverConfig(hardware='mock', encoder='serial',
                                             serial_port='/dev/does-not-exist'))
    encoder.port.write(b'42\n')
    encoder.poll()
    assert encoder.count == 42
    encoder.close()
    with pytest.raises(StartupError, match='^serial_port: no serial port /dev/does-not-exist'):
        open_encoder(ServoDriverConfig(encoder='serial', serial_port='/dev/does-not-exist'))


def test_gpio_without_gpio_is_a_startup_error():
    # Off a Raspberry Pi (this machine): no pin factory loads.
    cfg = ServoDriverConfig(hardware='pca9685', encoder='gpio')
    with pytest.raises(StartupError, match='^encoder_pins: cannot open GPIO 17 and 27'):
        open_encoder(cfg).close()


@pytest.mark.parametrize('hardware, encoder', [('pca9685', 'gpio'), ('mock', 'gpio'),
                                               ('feetech', 'none'), ('dynamixel', 'none')])
def test_auto_encoder_is_gpio_beside_a_board_and_none_on_a_bus(hardware, encoder):
    assert ServoDriverConfig(hardware=hardware).encoder == encoder
    assert ServoDriverConfig(hardware=hardware, encoder='serial').encoder == 'serial'


def test_no_encoder_counts_nothing():
    encoder = open_encoder(ServoDriverConfig(encoder='none'))
    encoder.poll()
    assert encoder.count == 0
