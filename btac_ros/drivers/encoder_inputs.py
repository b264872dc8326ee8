"""The measuring wheel's pulse count: quadrature on two GPIO pins, a serial counter, or none.

Every encoder has ``count`` (cumulative pulses, an unbounded Python int, counting up when
the robot moves forward), ``poll()`` (read what arrived; the node calls it before each
publication) and ``close()``, plus ``counters`` of what went wrong.

* :class:`GpioEncoder`: gpiozero's ``RotaryEncoder`` with ``max_steps=0`` (unbounded); one
  step per full quadrature cycle of A and B, so a 200-cycle wheel gives 200 per turn.
* :class:`SerialEncoder`: a microcontroller counts the pulses and sends its cumulative count
  over pyserial as one decimal integer per line. Malformed lines are counted and skipped. A
  reset of the microcontroller's counter (the count goes back to 0) is found by
  :class:`ResetTracker` and does not reach the output.
* :class:`NoEncoder`: no wheel; ``count`` stays 0.
"""
MALFORMED = 'malformed_lines'
RESETS = 'encoder_resets'
SERIAL_ERRORS = 'serial_errors'
GLITCHES = 'encoder_glitches'
MAX_LINE = 64           # bytes; a longer line without a newline is noise


class ResetTracker:
    """A cumulative count across resets of the counter that feeds it.

    A change of more than ``max_jump`` pulses between two readings is not motion. If the new
    reading is within ``max_jump`` of 0, the counter was reset (the microcontroller
    restarted, or a narrow counter wrapped): the last reading before it is added to every
    later one, so the output goes on from where it was, missing only the pulses between that
    reading and the reset. Any other jump is a glitch: counted and passed on, and the
    learner rejects it (docs/driver_contract.md, "Counter resets").
    """

    def __init__(self, max_jump):
        self.max_jump = max_jump
        self.offset = 0
        self.previous = None
        self.resets = 0
        self.glitches = 0

    def update(self, raw):
        """Return the cumulative count after reading ``raw``."""
        if self.previous is not None and abs(raw - self.previous) > self.max_jump:
            if abs(raw) <= self.max_jump:
                self.resets += 1
                self.offset += self.previous
            else:
                self.glitches += 1
        self.previous = raw
        return self.offset + raw


class NoEncoder:
    """No measuring wheel: the count stays 0."""

    def __init__(self):
        self.counters = {}
        self.count = 0

    def poll(self):
        """Nothing to read."""

    def close(self):
        """Nothing to close."""


class GpioEncoder:
    """A quadrature encoder on GPIO pins ``a`` and ``b``, counted by gpiozero.

    gpiozero counts in its own callback thread; ``count`` reads the latest step count.
    ``reverse`` flips the sign (a wheel mounted the other way round).
    """

    def __init__(self, a, b, reverse=False, pin_factory=None):
        from gpiozero import RotaryEncoder

        self._encoder = RotaryEncoder(a, b, max_steps=0, pin_factory=pin_factory)
        self._sign = -1 if reverse else 1
        self.counters = {}

    @property
    def count(self):
        """Cumulative steps (unbounded)."""
        return self._sign * self._encoder.steps

    def poll(self):
        """Nothing to read: gpiozero counts as the edges come."""

    def close(self):
        """Release the pins."""
        self._encoder.close()


class SerialEncoder:
    """A microcontroller's cumulative count, one integer per line, on a pyserial port.

    ``port`` is an open ``serial.Serial`` (or ``serial_for_url('loop://')``); :meth:`poll`
    reads what is waiting without blocking and keeps the count of the last whole line.
    """

    def __init__(self, port, max_jump, reverse=False):
        self.port = port
        self.tracker = ResetTracker(max_jump)
        self._sign = -1 if reverse else 1
        self._buffer = b''
        self.count = 0
        self.counters = {MALFORMED: 0, RESETS: 0, GLITCHES: 0, SERIAL_ERRORS: 0}

    def poll(self):
        """Read the waiting bytes; return the number of counts read.

        A failing port (a USB cable pulled out) is counted under SERIAL_ERRORS; the count
        stays where it was.
        """
        try:
            waiting = self.port.in_waiting
            if waiting:
                self._buffer += self.port.read(waiting)
        except OSError:         # serial.SerialException is an OSError
            self.counters[SERIAL_ERRORS] += 1
            return 0
        *lines, self._buffer = self._buffer.split(b'\n')
        if len(self._buffer) > MAX_LINE:
            self.counters[MALFORMED] += 1
            self._buffer = b''
        read = 0
        for line in lines:
            raw = parse_count(line)
            if raw is None:
                self.counters[MALFORMED] += 1
                continue
            self.count = self._sign * self.tracker.update(raw)
            read += 1
        self.counters[RESETS] = self.tracker.resets
        self.counters[GLITCHES] = self.tracker.glitches
        return read

    def close(self):
        """Close the port."""
        self.port.close()


def parse_count(line):
    """Return the integer of one line (surrounding blanks and CR allowed), or None."""
    text = line.strip()
    if not text or len(text) > MAX_LINE:
        return None
    try:
        text = text.decode('ascii')
    except UnicodeDecodeError:
        return None
    if not (text.isdigit() or (text[0] in '+-' and text[1:].isdigit())):
        return None
    return int(text)
