"""What servo_driver reports on /diagnostics while active: the worst of its servos' states."""
from btac_ros.control.status import Status
from btac_ros.drivers.pca9685_servos import I2C_ERRORS


class DriverHealth:
    """The driver's Status: silent or held servos and I2C faults first, then warnings."""

    def __init__(self, cfg):
        self.cfg = cfg
        self._counted = 0  # the counters' sum at the last report

    def status(self, servos, encoder):
        """Return the Status of ``servos`` (a servo group) and the wheel ``encoder``."""
        cfg = self.cfg
        counters = {**servos.counters, **encoder.counters}
        grew, self._counted = sum(counters.values()) > self._counted, sum(counters.values())
        silent, held = getattr(servos, 'silent', ()), getattr(servos, 'held', {})
        if silent:
            level, message = 'ERROR', f'servo {", ".join(map(str, silent))} not answering'
        elif held:
            level, message = 'ERROR', '; '.join(f'servo {i} held, torque off: {reason}'
                                                for i, reason in held.items())
        elif counters.get(I2C_ERRORS):
            level, message = 'ERROR', 'I2C writes failed (see i2c_errors): check the board'
        elif servos.relaxed:
            level, message = 'WARN', 'servos relaxed until the next command'
        elif servos.timed_out:
            level, message = 'WARN', f'no command for {cfg.command_timeout} s: holding'
        elif grew:
            level, message = 'WARN', 'bad commands, clamps or encoder events (see counters)'
        else:
            level, message = 'OK', 'running'
        values = {'hardware': cfg.hardware, 'encoder': cfg.encoder,
                  'commands': servos.commands, 'wheel_count': encoder.count, **counters}
        return Status(level, message, values)
