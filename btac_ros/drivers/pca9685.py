"""The PCA9685 16-channel PWM controller, register by register, over an smbus2-style bus.

Register names and bits follow the NXP PCA9685 datasheet (rev. 4, sec. 7.3). The chip
counts a 12-bit counter (0..4095) once per PWM period from a 25 MHz internal oscillator;
each channel n goes high at count LEDn_ON and low at count LEDn_OFF. A hobby servo reads
the length of the high pulse, so a target is written as LEDn_ON = 0 and LEDn_OFF = the
pulse width in counts.

Start-up (:meth:`PCA9685.start`):

1. MODE1 = SLEEP | AI. The prescaler can only be written while the oscillator sleeps;
   ALLCALL is cleared, so the board answers only its own address (the All Call address
   0x70 is also the default of other boards, e.g. LED backpacks, on the same bus). RESTART
   is written 0, which leaves it as it is.
2. MODE2 = OUTDRV: totem-pole outputs, not inverted, updated at the I2C STOP. A previous
   program may have set INVRT, which would turn every servo pulse into its complement.
3. ALL_LED_OFF_H = full off: no channel keeps a stale pulse from a previous program.
4. PRE_SCALE = round(25 MHz / (4096 * f)) - 1.
5. MODE1 = AI: wake (SLEEP = 0), then wait 500 us for the oscillator (datasheet: "500 us
   max."). RESTART is not used: every channel is written afresh after start-up, so there is
   no earlier PWM state to resume.

A channel's four LEDn registers are written in one auto-incremented block, so ON and OFF
change together at the STOP condition (MODE2 OCH = 0) and no half-written pulse reaches a
servo.
"""
import time

# Registers (datasheet sec. 7.3, register summary).
MODE1 = 0x00
MODE2 = 0x01
LED0_ON_L = 0x06        # LEDn_ON_L = LED0_ON_L + 4 * n, then ON_H, OFF_L, OFF_H
ALL_LED_ON_L = 0xFA
ALL_LED_OFF_H = 0xFD
PRE_SCALE = 0xFE

# MODE1 bits (sec. 7.3.1).
RESTART = 0x80
AI = 0x20               # register auto-increment
SLEEP = 0x10            # low-power mode, oscillator off
ALLCALL = 0x01
# MODE2 bits (sec. 7.3.2).
INVRT = 0x10
OUTDRV = 0x04           # totem-pole outputs
# LEDn_OFF_H bit 4 (and LEDn_ON_H bit 4): the channel is full off (full on).
FULL = 0x10

CHANNELS = 16
OSCILLATOR_HZ = 25_000_000
STEPS = 4096            # 12-bit counter
PRESCALE_MIN, PRESCALE_MAX = 3, 255   # hardware limits of PRE_SCALE (sec. 7.3.5)
OSCILLATOR_WAKE_S = 500e-6


def prescale(frequency):
    """Return PRE_SCALE for a PWM ``frequency`` in Hz: round(25 MHz / (4096 * f)) - 1 (eq. 1)."""
    return round(OSCILLATOR_HZ / (STEPS * frequency)) - 1


def actual_frequency(pre_scale):
    """Return the PWM frequency the chip really runs at: 25 MHz / (4096 * (PRE_SCALE + 1))."""
    return OSCILLATOR_HZ / (STEPS * (pre_scale + 1))


def pulse_counts(pulse_us, pre_scale):
    """Return LEDn_OFF for a pulse of ``pulse_us``: width x actual frequency x 4096, rounded."""
    counts = round(pulse_us * 1e-6 * actual_frequency(pre_scale) * STEPS)
    return min(max(counts, 0), STEPS - 1)


def led_registers(channel):
    """Return LEDn_ON_L of ``channel``; ON_H, OFF_L and OFF_H follow it."""
    if not 0 <= channel < CHANNELS:
        raise ValueError(f'PCA9685 channel must be 0..{CHANNELS - 1}, got {channel}')
    return LED0_ON_L + 4 * channel


class PCA9685:
    """One PCA9685 at ``address`` on ``bus`` (an ``smbus2.SMBus`` or a mock of it)."""

    def __init__(self, bus, address=0x40, sleep=time.sleep):
        self.bus = bus
        self.address = address
        self._sleep = sleep
        self.pre_scale = None

    def probe(self):
        """Read MODE1 once: OSError if no device answers at the address."""
        return self.bus.read_byte_data(self.address, MODE1)

    def start(self, frequency):
        """Run the start-up sequence of the module docstring; return PRE_SCALE."""
        pre_scale = prescale(frequency)
        if not PRESCALE_MIN <= pre_scale <= PRESCALE_MAX:
            raise ValueError(f'PWM frequency {frequency} Hz needs PRE_SCALE {pre_scale}, '
                             f'outside {PRESCALE_MIN}..{PRESCALE_MAX}')
        write = self.bus.write_byte_data
        write(self.address, MODE1, SLEEP | AI)
        write(self.address, MODE2, OUTDRV)
        write(self.address, ALL_LED_OFF_H, FULL)
        write(self.address, PRE_SCALE, pre_scale)
        write(self.address, MODE1, AI)
        self._sleep(OSCILLATOR_WAKE_S)
        self.pre_scale = pre_scale
        return pre_scale

    def set_counts(self, channel, counts):
        """LEDn_ON = 0, LEDn_OFF = ``counts`` (0..4095), in one block: ON_L, ON_H, OFF_L, OFF_H."""
        if not 0 <= counts < STEPS:
            raise ValueError(f'counts must be 0..{STEPS - 1}, got {counts}')
        self.bus.write_i2c_block_data(self.address, led_registers(channel),
                                      [0, 0, counts & 0xFF, counts >> 8])

    def set_pulse(self, channel, pulse_us):
        """Write a pulse of ``pulse_us`` on ``channel``; return its counts."""
        counts = pulse_counts(pulse_us, self.pre_scale)
        self.set_counts(channel, counts)
        return counts

    def full_off(self, channel):
        """Set the full-off bit (bit 4 of LEDn_OFF_H): no pulses, the servo goes limp."""
        self.bus.write_byte_data(self.address, led_registers(channel) + 3, FULL)
