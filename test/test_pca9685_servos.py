"""Servos on the mock PCA9685, register by register from mock_log; config validation."""
import dataclasses
import math
import pathlib

import pytest
import yaml

from btac_ros.core.settings import ConfigError, from_values, param_table, param_yaml
from btac_ros.drivers import pca9685_servos as sv
from btac_ros.drivers import servo_group as sg
from btac_ros.control.driver_config import ServoDriverConfig
from btac_ros.drivers.hardware import open_board
from btac_ros.drivers.fake_pca9685 import FakePca9685, read_log

ROOT = pathlib.Path(__file__).resolve().parents[1]
HEADER = ('servo_driver node defaults (docs/driver_contract.md); `servo_driver --help` lists '
          'the same.')
LED = {ch: 0x06 + 4 * ch for ch in range(16)}           # LEDn_ON_L, hand-written


def counts(pulse_us):
    """LEDn_OFF at 50 Hz (PRE_SCALE 121), by hand: us * 25 MHz / (4096 * 122) * 4096."""
    return round(pulse_us * 25 / 122)


def block(channel, off):
    """Return the four LEDn writes of one target: ON = 0, OFF = ``off``."""
    return [(LED[channel], 0), (LED[channel] + 1, 0), (LED[channel] + 2, off & 0xFF),
            (LED[channel] + 3, off >> 8)]


def full_off(channel):
    return [(LED[channel] + 3, 0x10)]


def rig(tmp_path, **fields):
    """Servos of a config on a started mock board; return (servos, log path)."""
    log = tmp_path / 'mock.csv'
    cfg = ServoDriverConfig(hardware='mock', mock_log=str(log), encoder='none', **fields)
    bus = FakePca9685(cfg.mock_log)
    servos = sv.Pca9685Servos(cfg, open_board(cfg, bus), now=0.0)
    servos.start(0.0)
    return servos, log, bus


def new_rows(log, seen):
    rows = read_log(log)
    return rows[seen:], len(rows)


def test_start_up_writes_the_sequence_then_the_middle_of_the_range(tmp_path):
    servos, log, _ = rig(tmp_path, channels=(3, 7))
    rows = read_log(log)
    assert rows[:5] == [(0, 0x30), (1, 0x04), (0xFD, 0x10), (0xFE, 121), (0, 0x20)]
    assert rows[5:] == block(3, counts(1500)) + block(7, counts(1500))   # 0 rad = 1500 us
    assert counts(1500) == 307 and servos.angles == [0.0, 0.0]


def test_a_command_writes_its_counts_and_nothing_else(tmp_path):
    servos, log, _ = rig(tmp_path, channels=(0, 4), pulse_low_us=(1000.0, 500.0),
                         pulse_high_us=(2000.0, 2500.0))
    _, seen = new_rows(log, 0)
    # joint1: -0.25 rad is a quarter of [-0.5, 0.5]: 1250 us; joint2: 0.5 rad = 2500 us.
    assert servos.command([-0.25, 0.5], now=0.1) is None
    rows, seen = new_rows(log, seen)
    assert rows == block(0, counts(1250)) + block(4, counts(2500))
    assert (counts(1250), counts(2500)) == (256, 512)
    assert servos.angles == [-0.25, 0.5]


def test_sixteen_joints_fill_the_board(tmp_path):
    n = 16
    servos, log, bus = rig(tmp_path, joints=tuple(f'j{i}' for i in range(n)),
                           channels=tuple(reversed(range(n))), joint_low=(-0.5,) * n,
                           joint_high=(0.5,) * n, pulse_low_us=(1200.0,) * n,
                           pulse_high_us=(1800.0,) * n)
    _, seen = new_rows(log, 0)
    angles = [-0.5 + i / (n - 1) for i in range(n)]
    servos.command(angles, now=0.1)
    rows, _ = new_rows(log, seen)
    expected = []
    for j, angle in enumerate(angles):
        expected += block(n - 1 - j, counts(1200 + (angle + 0.5) * 600))
    assert rows == expected
    with pytest.raises(ConfigError):
        ServoDriverConfig(joints=tuple(f'j{i}' for i in range(17)))


def test_reversed_calibration_mirrors_the_pulses(tmp_path):
    servos, log, bus = rig(tmp_path, pulse_low_us=(1200.0, 1800.0),
                           pulse_high_us=(1800.0, 1200.0))
    _, seen = new_rows(log, 0)
    servos.command([0.5, 0.5], now=0.1)
    rows, _ = new_rows(log, seen)
    assert rows == block(0, counts(1800)) + block(1, counts(1200))
    assert bus.pulse_us(0) > 1750 and bus.pulse_us(1) < 1250


def test_out_of_range_targets_are_clamped_and_counted(tmp_path):
    servos, log, _ = rig(tmp_path)
    _, seen = new_rows(log, 0)
    assert servos.command([0.9, -3.0], now=0.1) == sg.CLAMPED
    rows, _ = new_rows(log, seen)
    assert rows == block(0, counts(1800)) + block(1, counts(1200))
    assert servos.angles == [0.5, -0.5] and servos.counters[sg.CLAMPED] == 1


@pytest.mark.parametrize('data, problem', [
    ([0.1], sg.WRONG_LENGTH), ([0.1, 0.2, 0.3], sg.WRONG_LENGTH), ([], sg.WRONG_LENGTH),
    ([0.1, math.nan], sg.NON_FINITE), ([math.inf, 0.1], sg.NON_FINITE),
])
def test_a_bad_command_writes_nothing_and_is_counted(tmp_path, data, problem):
    servos, log, _ = rig(tmp_path)
    servos.command([0.2, 0.2], now=0.1)
    _, seen = new_rows(log, 0)
    assert servos.command(data, now=0.2) == problem
    rows, _ = new_rows(log, seen)
    assert rows == [] and servos.counters[problem] == 1 and servos.angles == [0.2, 0.2]


def test_timeout_relax_sets_the_full_off_bit_until_the_next_command(tmp_path):
    servos, log, bus = rig(tmp_path, command_timeout=0.5, on_timeout='relax')
    servos.command([0.1, 0.1], now=1.0)
    _, seen = new_rows(log, 0)
    assert not servos.check_timeout(1.4)
    assert servos.check_timeout(1.5)
    rows, seen = new_rows(log, seen)
    assert rows == full_off(0) + full_off(1) and bus.channel(0)[2] and bus.channel(1)[2]
    assert not servos.check_timeout(3.0)                 # once per silence
    rows, seen = new_rows(log, seen)
    assert rows == [] and servos.relaxed and servos.angles == [0.1, 0.1]
    servos.command([0.1, 0.1], now=3.1)                  # the next command revives them
    assert not bus.channel(0)[2] and not servos.relaxed


def test_timeout_hold_writes_nothing(tmp_path):
    servos, log, _ = rig(tmp_path, command_timeout=0.5)
    _, seen = new_rows(log, 0)
    assert servos.check_timeout(0.6) and servos.timed_out
    rows, _ = new_rows(log, seen)
    assert rows == [] and servos.counters[sg.TIMEOUTS] == 1


def test_no_timeout_when_it_is_zero(tmp_path):
    servos, _, _ = rig(tmp_path, command_timeout=0.0, on_timeout='relax')
    assert not servos.check_timeout(1e6) and not servos.relaxed


def test_shutdown_goes_to_the_rest_pose(tmp_path):
    servos, log, _ = rig(tmp_path, rest_pose=(0.25, -0.5))
    assert read_log(log)[5:] == block(0, counts(1650)) + block(1, counts(1200))  # start there
    servos.command([0.0, 0.0], now=0.1)
    _, seen = new_rows(log, 0)
    servos.close()
    rows, _ = new_rows(log, seen)
    assert rows == block(0, counts(1650)) + block(1, counts(1200))


def test_shutdown_without_rest_pose_is_full_off(tmp_path):
    servos, log, _ = rig(tmp_path, channels=(2, 9))
    _, seen = new_rows(log, 0)
    servos.close()
    rows, _ = new_rows(log, seen)
    assert rows == full_off(2) + full_off(9)


def test_a_failing_i2c_write_is_counted_and_the_driver_goes_on(tmp_path):
    servos, log, bus = rig(tmp_path)
    write = bus.write_i2c_block_data

    def broken(*args, **kwargs):
        raise OSError(5, 'Input/output error')
    bus.write_i2c_block_data = broken
    assert servos.command([0.1, 0.1], now=0.1) is None
    assert servos.counters[sv.I2C_ERRORS] == 2 and servos.angles == [0.1, 0.1]
    bus.write_i2c_block_data = write                     # the wire is back
    _, seen = new_rows(log, 0)
    servos.command([0.1, 0.1], now=0.2)
    assert new_rows(log, seen)[0] == block(0, counts(1560)) + block(1, counts(1560))


def test_pulse_width_is_linear_in_the_angle():
    assert sv.pulse_us(0.0, -0.5, 0.5, 1000.0, 2000.0) == 1500.0
    assert sv.pulse_us(-0.5, -0.5, 0.5, 2000.0, 1000.0) == 2000.0


# --- configuration ------------------------------------------------------------------------

def test_yaml_is_generated_from_the_dataclass():
    text = (ROOT / 'config' / 'servo_driver.yaml').read_text()
    params = param_table(ServoDriverConfig)
    assert text == param_yaml('servo_driver', params, HEADER)
    ros = yaml.safe_load(text)['servo_driver']['ros__parameters']
    assert ros == {f.name: list(f.default) if isinstance(f.default, tuple) else f.default
                   for f in dataclasses.fields(ServoDriverConfig)}
    assert all(p.description for p in params)


def test_values_as_ros_gives_them_are_accepted():
    cfg = from_values(ServoDriverConfig, {'joints': ['a', 'b', 'c'], 'channels': [0, 5, 15],
                                          'joint_low': [-1, -1, -1], 'joint_high': [1, 1, 1],
                                          'pulse_low_us': [1000, 1000, 2000],
                                          'pulse_high_us': [2000, 2000, 1000],
                                          'rest_pose': None, 'i2c_address': 0x41})
    assert cfg.joint_low == (-1.0, -1.0, -1.0) and cfg.rest_pose == ()
    assert cfg.start_pose == (0.0, 0.0, 0.0)


@pytest.mark.parametrize('fields, name', [
    ({'channels': [0]}, 'channels'),
    ({'channels': [3, 3]}, 'channels'),
    ({'channels': [0, 16]}, 'channels'),
    ({'joints': []}, 'joints'),
    ({'joints': ['a', 'a']}, 'joints'),
    ({'joint_low': [0.5, -0.5]}, 'joint_high'),
    ({'pulse_low_us': [1200.0]}, 'pulse_low_us'),
    ({'pulse_high_us': [1800.0, 30000.0]}, 'pulse_high_us'),
    ({'pulse_high_us': [1200.0, 1800.0]}, 'pulse_high_us'),
    ({'pwm_frequency': 5.0}, 'pwm_frequency'),
    ({'i2c_address': 0x80}, 'i2c_address'),
    ({'hardware': 'adafruit'}, 'hardware'),
    ({'encoder': 'usb'}, 'encoder'),
    ({'encoder_pins': [17]}, 'encoder_pins'),
    ({'on_timeout': 'stop'}, 'on_timeout'),
    ({'command_timeout': -1.0}, 'command_timeout'),
    ({'rest_pose': [0.0]}, 'rest_pose'),
    ({'rest_pose': [0.0, 0.7]}, 'rest_pose'),
    ({'publish_rate': 0.0}, 'publish_rate'),
])
def test_bad_values_name_the_parameter(fields, name):
    with pytest.raises(ConfigError) as info:
        from_values(ServoDriverConfig, fields)
    assert info.value.name == name and '\n' not in str(info.value)
