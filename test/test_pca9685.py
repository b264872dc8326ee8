"""PCA9685 register map and writer: prescale, counts, the start-up sequence, LEDn writes."""
import pytest

from btac_ros.drivers import pca9685 as reg
from btac_ros.drivers.fake_pca9685 import FakePca9685


def started(frequency=50.0):
    bus = FakePca9685()
    board = reg.PCA9685(bus, 0x40, sleep=lambda s: None)
    board.start(frequency)
    return bus, board


def test_prescale_and_actual_frequency_follow_the_datasheet_formula():
    assert reg.prescale(50.0) == 121                     # round(25e6 / (4096 * 50)) - 1
    assert reg.prescale(60.0) == 101                     # round(101.73) - 1
    assert reg.prescale(200.0) == 30                     # the power-on PRE_SCALE (0x1E)
    assert reg.actual_frequency(121) == pytest.approx(25e6 / (4096 * 122))   # 50.03 Hz


def test_pulse_counts_use_the_actual_frequency():
    # 1500 us at PRE_SCALE 121: 1500e-6 * 25e6 / (4096 * 122) * 4096 = 37500 / 122 = 307.4.
    assert reg.pulse_counts(1500.0, 121) == 307
    assert reg.pulse_counts(1000.0, 121) == 205          # 25000 / 122 = 204.9
    assert reg.pulse_counts(2000.0, 121) == 410          # 50000 / 122 = 409.8
    assert reg.pulse_counts(1e6, 121) == 4095            # never past the 12-bit counter


def test_start_up_sequence_register_by_register():
    bus, board = started(50.0)
    assert bus.writes == [
        (reg.MODE1, reg.SLEEP | reg.AI),                 # sleep: PRE_SCALE is writable
        (reg.MODE2, reg.OUTDRV),                         # totem pole, not inverted
        (reg.ALL_LED_OFF_H, reg.FULL),                   # every channel full off
        (reg.PRE_SCALE, 121),
        (reg.MODE1, reg.AI),                             # wake, auto-increment, no ALLCALL
    ]
    assert board.pre_scale == 121 and bus.registers[reg.PRE_SCALE] == 121
    assert not bus.registers[reg.MODE1] & (reg.SLEEP | reg.ALLCALL)


def test_start_waits_for_the_oscillator_after_waking():
    calls = []
    bus = FakePca9685()
    board = reg.PCA9685(bus, sleep=lambda s: calls.append((len(bus.writes), s)))
    board.start(50.0)
    assert calls == [(5, reg.OSCILLATOR_WAKE_S)]         # after the wake write, 500 us


def test_a_target_is_one_block_led_on_0_led_off_counts():
    bus, board = started()
    del bus.writes[:]
    assert board.set_pulse(5, 1500.0) == 307
    base = 0x06 + 4 * 5                                  # LED5_ON_L
    assert bus.writes == [(base, 0), (base + 1, 0), (base + 2, 307 & 0xFF), (base + 3, 307 >> 8)]
    assert bus.channel(5) == (0, 307, False)
    assert bus.pulse_us(5) == pytest.approx(307 / (reg.actual_frequency(121) * 4096) * 1e6)


def test_full_off_sets_bit_4_of_led_off_h_and_a_target_clears_it():
    bus, board = started()
    board.set_counts(15, 300)
    del bus.writes[:]
    board.full_off(15)
    assert bus.writes == [(0x06 + 4 * 15 + 3, 0x10)]
    assert bus.channel(15)[2] and bus.pulse_us(15) == 0.0
    board.set_counts(15, 300)
    assert bus.channel(15) == (0, 300, False)


def test_bad_channel_counts_and_frequency_raise():
    bus, board = started()
    with pytest.raises(ValueError):
        board.set_counts(16, 300)
    with pytest.raises(ValueError):
        board.set_counts(0, 4096)
    with pytest.raises(ValueError):
        reg.PCA9685(FakePca9685()).start(2000.0)             # PRE_SCALE 2 < 3
