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
* :meth:`Servos.close`: to ``rest_pose``, or full off when it is empty.
* An I2C write that fails at run time (a loose wire, a brown-out of the board) is counted
  under I2C_ERRORS and the driver goes on; the next command writes every channel again.
"""
import math

WRONG_LENGTH = 'wrong_length'
NON_FINITE = 'non_finite'
CLAMPED = 'clamped'
TIMEOUTS = 'timeouts'
I2C_ERRORS = 'i2c_errors'


def pulse_us(angle, low, high, pulse_low, pulse_high):
    """Return the pulse width in us of ``angle``: linear through (low, pulse_low), (high, ...).

    A reversed servo has ``pulse_high < pulse_low``; nothing else changes.
    """
    return pulse_low + (angle - low) / (high - low) * (pulse_high - pulse_low)


class Servos:
    """The joints of a :class:`ServoDriverConfig` on one started :class:`PCA9685`."""

    def __init__(self, cfg, board, now):
        self.cfg = cfg
        self.board = board
        self.counters = {WRONG_LENGTH: 0, NON_FINITE: 0, CLAMPED: 0, TIMEOUTS: 0,
                         I2C_ERRORS: 0}
        self.commands = 0
        self.angles = list(cfg.start_pose)
        self.relaxed = False
        self.timed_out = False
        self.last_command = now      # time of the last valid command (start-up at first)
        self._write(self.angles)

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

    def command(self, data, now):
        """Apply one command (target angles in rad, in ``joints`` order); return a problem.

        Returns None, or the counter it was counted under (WRONG_LENGTH, NON_FINITE: nothing
        written; CLAMPED: written, clamped).
        """
        cfg = self.cfg
        values = list(data)
        if len(values) != len(cfg.joints):
            self.counters[WRONG_LENGTH] += 1
            return WRONG_LENGTH
        if not all(map(math.isfinite, values)):
            self.counters[NON_FINITE] += 1
            return NON_FINITE
        targets = [min(max(v, lo), hi) for v, lo, hi in zip(values, cfg.joint_low, cfg.joint_high)]
        clamped = targets != values
        if clamped:
            self.counters[CLAMPED] += 1
        self._write(targets)
        self.angles = targets
        self.relaxed = self.timed_out = False
        self.last_command = now
        self.commands += 1
        return CLAMPED if clamped else None

    def check_timeout(self, now):
        """Apply ``on_timeout`` once ``command_timeout`` s passed without a valid command.

        Start-up counts as a command. Return True when a timeout began now.
        """
        timeout = self.cfg.command_timeout
        if not timeout or self.timed_out or now - self.last_command < timeout:
            return False
        self.timed_out = True
        self.counters[TIMEOUTS] += 1
        if self.cfg.on_timeout == 'relax':
            self.relax()
        return True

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
