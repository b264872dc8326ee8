"""The in-memory PCA9685: datasheet behaviour the driver relies on, and the mock_log CSV."""
import errno

import pytest

from btac_ros.drivers import pca9685 as reg
from btac_ros.drivers.fake_pca9685 import LOG_HEADER, FakePca9685, read_log


def test_power_on_state_is_the_datasheets():
    bus = FakePca9685()
    assert bus.read_byte_data(0x40, reg.MODE1) == reg.SLEEP | reg.ALLCALL
    assert bus.read_byte_data(0x40, reg.MODE2) == reg.OUTDRV
    assert bus.read_byte_data(0x40, reg.PRE_SCALE) == 30
    assert all(bus.channel(n)[2] for n in range(16))     # every channel full off


def test_another_address_does_not_answer():
    bus = FakePca9685()
    with pytest.raises(OSError) as info:
        bus.read_byte_data(0x41, reg.MODE1)
    assert info.value.errno == errno.EREMOTEIO
    with pytest.raises(OSError):
        bus.write_byte_data(0x41, reg.MODE1, 0)
    assert bus.writes == []


def test_pre_scale_is_blocked_while_the_oscillator_runs():
    bus = FakePca9685()
    bus.write_byte_data(0x40, reg.MODE1, reg.AI)         # awake
    bus.write_byte_data(0x40, reg.PRE_SCALE, 121)
    assert bus.registers[reg.PRE_SCALE] == 30
    bus.write_byte_data(0x40, reg.MODE1, reg.SLEEP)
    bus.write_byte_data(0x40, reg.PRE_SCALE, 121)
    assert bus.registers[reg.PRE_SCALE] == 121


def test_block_writes_advance_only_with_auto_increment():
    bus = FakePca9685()
    bus.write_byte_data(0x40, reg.MODE1, 0)
    bus.write_i2c_block_data(0x40, 0x06, [1, 2, 3, 4])
    assert bus.registers[0x06:0x0A] == [4, 0, 0, 0x10]   # all bytes into LED0_ON_L
    bus.write_byte_data(0x40, reg.MODE1, reg.AI)
    bus.write_i2c_block_data(0x40, 0x06, [1, 2, 3, 4])
    assert bus.registers[0x06:0x0A] == [1, 2, 3, 4]


def test_all_led_registers_set_every_channel():
    bus = FakePca9685()
    bus.write_byte_data(0x40, reg.MODE1, reg.AI)
    bus.write_i2c_block_data(0x40, reg.ALL_LED_ON_L, [0, 0, 44, 1])
    assert all(bus.channel(n) == (0, 300, False) for n in range(16))


def test_log_has_a_header_and_every_byte_in_write_order(tmp_path):
    path = tmp_path / 'mock.csv'
    bus = FakePca9685(str(path))
    bus.write_byte_data(0x40, reg.MODE1, reg.AI)
    bus.write_i2c_block_data(0x40, 0x0A, [0, 0, 51, 1])
    bus.write_byte_data(0x40, reg.PRE_SCALE, 121)        # blocked, but written on the bus
    bus.close()
    assert path.read_text().splitlines() == [LOG_HEADER, '0,32', '10,0', '11,0', '12,51',
                                             '13,1', '254,121']
    bus = FakePca9685(str(path))                             # appends; no second header
    bus.write_byte_data(0x40, reg.MODE2, 4)
    bus.close()
    assert read_log(path)[-2:] == [(254, 121), (1, 4)]
    assert path.read_text().count(LOG_HEADER) == 1


def test_read_log_rejects_a_file_without_the_header(tmp_path):
    path = tmp_path / 'other.csv'
    path.write_text('a,b\n1,2\n')
    with pytest.raises(ValueError, match='register,value'):
        read_log(path)
