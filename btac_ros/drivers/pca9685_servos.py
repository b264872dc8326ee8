"""Hobby servos on a PCA9685: commands in, register writes out, and what is reported.

Open loop: a hobby servo reports no angle, so the reported joint state is the last target
("the angular position command is used as the current angle of the joint", sec. 5).

* A command of the wrong length or with NaN/inf is ignored and counted; nothing is
  written.
* A target outside [joint_low, joint_high] is clamped onto the range and counted.
* Each target becomes a pulse width, linear between (joint_low, pulse_low_us) and
  (joint_high, pulse_high_us), and is written as LEDn_ON = 0, LEDn_OFF = its counts.
* ``command_timeout`` s without a valid command: ``hold`` keeps the targets, ``relax``
  sets every channel full off until the next command.
* :meth:`Pca9685Servos.close`: to ``rest_pose``, or full off when it is empty.
* An I2C write that fails at run time (a loose wire, a brown-out of the board) is counted
  under I2C_ERRORS and the driver goes on; the next command writes every channel again.
"""
from btac_ros.drivers.servo_group import ServoGroup

I2C_ERRORS = 'i2c_errors'


def pulse_us(angle, low, high, pulse_low, pulse_high):
    """Return the pulse width in us of ``angle``: linear through (low, pulse_low), (high, ...).

    A reversed servo has ``pulse_high < pulse_low``; nothing else changes.
    """
    return pulse_low + (angle - low) / (high - low) * (pulse_high - pulse_low)


class Pca9685Servos(ServoGroup):
    """The joints of a :class:`ServoDriverConfig` on one started :class:`PCA9685`."""

    def __init__(self, cfg, board, now):
        super().__init__(cfg, now, I2C_ERRORS)
        self.board = board
        self.angles = list(cfg.start_pose)
        self.relaxed = True  # every channel off (the board's start) until start

    def start(self, now):
        """Drive every joint to the start pose (``rest_pose``, or the middle of its range)."""
        self._write(self.angles if self.commands else list(self.cfg.start_pose))
        self.relaxed = self.timed_out = False
        self.last_command = now

    def describe(self):
        """Return the start-up line: the channels, the board and its PWM frequency."""
        from btac_ros.drivers.pca9685 import actual_frequency
        cfg, pre_scale = self.cfg, self.board.pre_scale
        return (f'{len(cfg.joints)} servos on channels {list(cfg.channels)} of the '
                f'{cfg.hardware} board at 0x{cfg.i2c_address:02x}, PWM '
                f'{actual_frequency(pre_scale):.2f} Hz (PRE_SCALE {pre_scale}); encoder '
                f'{cfg.encoder}')

    def _write(self, angles):
        cfg = self.cfg
        for j, angle in enumerate(angles):
            self._on_bus(self.board.set_pulse, cfg.channels[j], pulse_us(
                angle, cfg.joint_low[j], cfg.joint_high[j], cfg.pulse_low_us[j],
                cfg.pulse_high_us[j]))

    def _full_off(self):
        for channel in self.cfg.channels:
            self._on_bus(self.board.full_off, channel)

    def _on_bus(self, write, *args):
        try:
            write(*args)
        except OSError:
            self.counters[I2C_ERRORS] += 1

    def _apply(self, targets):
        self._write(targets)
        self.angles = targets

    def relax(self):
        """Every joint's channel full off: the servos go limp; the targets stay reported."""
        self._full_off()
        self.relaxed = True

    def close(self):
        """Shutdown: go to ``rest_pose``, or set every channel full off if it is empty."""
        if self.cfg.rest_pose:
            self._write(self.cfg.rest_pose)
            self.angles = list(self.cfg.rest_pose)
        else:
            self._full_off()
            self.relaxed = True
