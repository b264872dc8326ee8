"""An in-memory PCA9685 behind the smbus2 calls the driver uses, with a log of every write.

:class:`FakePca9685` answers like ``smbus2.SMBus`` with one PCA9685 at its default address 0x40
(no address jumpers bridged): another address raises ``OSError(EREMOTEIO)`` as the Linux
I2C driver does when no device acknowledges. The register file follows the datasheet where
the driver depends on it: power-on MODE1 = SLEEP | ALLCALL and MODE2 = OUTDRV; PRE_SCALE
only takes a write while SLEEP is set; a block write advances the register pointer only
when MODE1's AI bit is set; writes to the ALL_LED registers set every channel's registers.

With ``log_path`` every byte written is appended to a CSV file ``register,value`` (decimal,
in write order; the header is written once, when the file is new or empty).
"""
import errno
import os

from btac_ros.drivers import pca9685 as reg

DEFAULT_ADDRESS = 0x40
POWER_ON = {reg.MODE1: reg.SLEEP | reg.ALLCALL, reg.MODE2: reg.OUTDRV, reg.PRE_SCALE: 30}
LOG_HEADER = 'register,value'


class FakePca9685:
    """One I2C bus with one PCA9685 on it; the smbus2.SMBus methods the driver calls."""

    def __init__(self, log_path='', address=DEFAULT_ADDRESS):
        self.address = address
        self.registers = [0] * 256
        for register, value in POWER_ON.items():
            self.registers[register] = value
        for channel in range(reg.CHANNELS):   # power-on: every LEDn_OFF_H full off
            self.registers[reg.led_registers(channel) + 3] = reg.FULL
        self.writes = []                      # (register, value) in write order
        self._log = None
        if log_path:
            new = not os.path.exists(log_path) or os.path.getsize(log_path) == 0
            self._log = open(log_path, 'a', encoding='ascii')
            if new:
                self._log.write(LOG_HEADER + '\n')
                self._log.flush()

    def _device(self, address):
        if address != self.address:
            raise OSError(errno.EREMOTEIO, os.strerror(errno.EREMOTEIO))

    def _write(self, register, value):
        if not 0 <= value <= 0xFF:
            raise ValueError(f'byte out of range: {value}')
        self.writes.append((register, value))
        if self._log is not None:
            self._log.write(f'{register},{value}\n')
        if register == reg.PRE_SCALE and not self.registers[reg.MODE1] & reg.SLEEP:
            return                            # blocked while the oscillator runs
        self.registers[register] = value
        if reg.ALL_LED_ON_L <= register <= reg.ALL_LED_OFF_H:
            offset = register - reg.ALL_LED_ON_L
            for channel in range(reg.CHANNELS):
                self.registers[reg.led_registers(channel) + offset] = value

    def write_byte_data(self, i2c_addr, register, value, force=None):
        """Write one byte to ``register``."""
        self._device(i2c_addr)
        self._write(register, value)
        self._flush()

    def write_i2c_block_data(self, i2c_addr, register, data, force=None):
        """Write ``data`` from ``register`` on: one register per byte with MODE1 AI set."""
        self._device(i2c_addr)
        for value in data:
            self._write(register, value)
            if self.registers[reg.MODE1] & reg.AI:
                register = (register + 1) % 256
        self._flush()

    def read_byte_data(self, i2c_addr, register, force=None):
        """Read one byte."""
        self._device(i2c_addr)
        return self.registers[register]

    def _flush(self):
        if self._log is not None:
            self._log.flush()

    def close(self):
        """Close the log file."""
        if self._log is not None:
            self._log.close()
            self._log = None

    # -- what the outputs do, for tests and the documentation -------------------------------
    def channel(self, n):
        """Return (on, off, full_off) of channel ``n`` from its LEDn registers."""
        on_l, on_h, off_l, off_h = self.registers[reg.led_registers(n):reg.led_registers(n) + 4]
        return on_l | (on_h & 0x0F) << 8, off_l | (off_h & 0x0F) << 8, bool(off_h & reg.FULL)

    def pulse_us(self, n):
        """Return the high pulse of channel ``n`` in microseconds (0 when full off)."""
        on, off, full_off = self.channel(n)
        if full_off:
            return 0.0
        frequency = reg.actual_frequency(self.registers[reg.PRE_SCALE])
        return ((off - on) % reg.STEPS) / (frequency * reg.STEPS) * 1e6


def read_log(path):
    """Return the (register, value) rows of a mock log, checking its header."""
    with open(path, encoding='ascii') as stream:
        lines = stream.read().splitlines()
    if not lines or lines[0] != LOG_HEADER:
        raise ValueError(f'{path}: not a mock log (header {LOG_HEADER!r} missing)')
    return [tuple(int(x) for x in line.split(',')) for line in lines[1:]]
