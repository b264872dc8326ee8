"""What every servo driver shares: the command checks and the command timeout.

* A command of the wrong length or with NaN/inf is ignored and counted; nothing is written.
* A target outside [joint_low, joint_high] is clamped onto the range and counted.
* ``command_timeout`` s without a valid command: ``hold`` keeps the targets, ``relax`` lets
  the servos go limp (:meth:`ServoGroup.relax`) until the next command.

:class:`btac_ros.drivers.pca9685_servos.Pca9685Servos` (PCA9685) and
:class:`btac_ros.drivers.bus_servos.BusServos` (Feetech, Dynamixel) write the targets.
"""
import math

WRONG_LENGTH = 'wrong_length'
NON_FINITE = 'non_finite'
CLAMPED = 'clamped'
TIMEOUTS = 'timeouts'


class ServoGroup:
    """The joints of a :class:`ServoDriverConfig`; subclasses write targets and relax."""

    def __init__(self, cfg, now, *counters):
        self.cfg = cfg
        self.counters = dict.fromkeys((WRONG_LENGTH, NON_FINITE, CLAMPED, TIMEOUTS)
                                      + counters, 0)
        self.commands = 0
        self.relaxed = False
        self.timed_out = False
        self.last_command = now      # time of the last valid command (start-up at first)

    def _apply(self, targets):
        """Write the checked ``targets`` (rad, in ``joints`` order) to the servos."""
        raise NotImplementedError

    def relax(self):
        """Let every servo go limp until the next command."""
        raise NotImplementedError

    def start(self, now):
        """Take the servos (the lifecycle's activate): they hold their start pose."""
        raise NotImplementedError

    def stop(self):
        """Let go (the lifecycle's deactivate): hold the targets or relax, as ``on_timeout``."""
        if self.cfg.on_timeout == 'relax':
            self.relax()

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
        self._apply(targets)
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
