"""A gamepad, or a terminal's keys, as ``sensor_msgs/Joy`` axes and buttons (ROS-free).

The pad is read through python-evdev (``/dev/input/event*``, the Linux input subsystem).
Its events are kept in the ``joy`` package's conventions for an Xbox-style pad on Linux's
``xpad`` driver, so a ``joy_node`` from a ROS install and the ``gamepad`` node are
interchangeable:

* buttons (0 or 1): 0 A, 1 B, 2 X, 3 Y, 4 LB, 5 RB, 6 Back, 7 Start, 8 Guide, 9 left stick,
  10 right stick (evdev ``BUTTONS``);
* axes (-1..1, left and up positive, a trigger 1 released and -1 pressed): 0, 1 left stick,
  2 LT, 3, 4 right stick, 5 RT, 6, 7 the d-pad (evdev ``AXES``); values within ``deadzone``
  of 0 are 0.

:func:`parse_events` reads the kernel's ``struct input_event`` records (24 bytes on 64-bit
Linux) from bytes, as recorded from a device; :class:`PadState` folds events into axes and
buttons; :class:`KeyboardPad` does the same for a terminal's keys, for a session over SSH.
"""
import glob
import os
import struct

EVENT = struct.Struct('llHHi')  # struct input_event: struct timeval, __u16 type, code, __s32
EV_SYN, EV_KEY, EV_ABS = 0, 1, 3
SYN_REPORT = 0
# evdev codes in joy's xpad order (linux/input-event-codes.h).
BUTTONS = (304, 305, 307, 308, 310, 311, 314, 315, 316, 317, 318)
AXES = (0, 1, 2, 3, 4, 5, 16, 17)  # ABS_X, Y, Z, RX, RY, RZ, HAT0X, HAT0Y
GAMEPAD_KEY = 304  # BTN_SOUTH (BTN_A, BTN_GAMEPAD): the sign of a gamepad
INPUT_GROUP = ('add yourself to the input group (sudo usermod -aG input $USER, then log in '
               'again)')


class GamepadError(ValueError):
    """A gamepad that cannot be found or opened; ``str()`` is one line naming it."""


def parse_events(data: bytes) -> list:
    """Return the (sec, usec, type, code, value) records of raw ``input_event`` bytes."""
    if len(data) % EVENT.size:
        raise ValueError(f'{len(data)} bytes is not a whole number of {EVENT.size}-byte '
                         'input events')
    return [EVENT.unpack_from(data, k) for k in range(0, len(data), EVENT.size)]


def joy_axis(raw: int, low: int, high: int, deadzone: float) -> float:
    """Return a raw axis value as the joy package does: -1..1, left/up/released positive."""
    span = high - low
    value = -(2.0 * (raw - low) / span - 1.0) if span > 0 else 0.0
    value = max(-1.0, min(1.0, value))
    return 0.0 if abs(value) < deadzone else value


class PadState:
    """Joy axes and buttons of one pad, updated event by event.

    ``absinfo``: {evdev axis code: (min, max, value now)} of the device's axes.
    """

    def __init__(self, absinfo: dict, deadzone: float = 0.05):
        self.absinfo = dict(absinfo)
        self.deadzone = float(deadzone)
        self.buttons = [0] * len(BUTTONS)
        self.axes = [0.0] * len(AXES)
        self.rest = [0.0] * len(AXES)  # the axes untouched: 0, or 1 for a trigger
        for i, code in enumerate(AXES):
            if code in self.absinfo:
                low, high, value = self.absinfo[code]
                self.axes[i] = joy_axis(value, low, high, self.deadzone)
                self.rest[i] = joy_axis(low, low, high, 0.0) if code in (2, 5) else 0.0
        self.changed = False

    def apply(self, etype: int, code: int, value: int) -> bool:
        """Take one event; return True on ``SYN_REPORT`` after a change (a message is due)."""
        if etype == EV_KEY and code in BUTTONS:
            new = 1 if value else 0
            i = BUTTONS.index(code)
            self.changed |= self.buttons[i] != new
            self.buttons[i] = new
        elif etype == EV_ABS and code in AXES and code in self.absinfo:
            low, high, _ = self.absinfo[code]
            i = AXES.index(code)
            new = joy_axis(value, low, high, self.deadzone)
            self.changed |= self.axes[i] != new
            self.axes[i] = new
        elif etype == EV_SYN and code == SYN_REPORT and self.changed:
            self.changed = False
            return True
        return False

    @property
    def held(self) -> bool:
        """Anything pressed or moved off its rest (autorepeat applies)."""
        return any(self.buttons) or any(a != r for a, r in zip(self.axes, self.rest))


def open_pad(device: str = ''):
    """Return an ``evdev.InputDevice`` gamepad: ``device``, else the first one found.

    GamepadError (one line) names the device and, for a permission error, the input group.
    """
    import evdev

    def open_one(path):
        try:
            return evdev.InputDevice(path)
        except FileNotFoundError:
            raise GamepadError(f'no input device {path} (is the gamepad plugged in? '
                               '`ls /dev/input/by-id/` lists them)') from None
        except PermissionError:
            raise GamepadError(f'cannot read {path}: permission denied; {INPUT_GROUP}') \
                from None
        except OSError as exc:
            raise GamepadError(f'cannot open {path}: {exc.strerror}') from None

    if device:
        pad = open_one(device)
        if GAMEPAD_KEY not in pad.capabilities().get(EV_KEY, []):
            pad.close()
            raise GamepadError(f'{device} ({pad.name}) is not a gamepad: it has no A button')
        return pad
    denied = []
    for path in sorted(glob.glob('/dev/input/event*'), key=lambda p: int(p[16:] or 0)):
        try:
            pad = open_one(path)
        except GamepadError:
            if not os.access(path, os.R_OK):
                denied.append(path)
            continue
        if GAMEPAD_KEY in pad.capabilities().get(EV_KEY, []):
            return pad
        pad.close()
    if denied:
        raise GamepadError(f'no gamepad readable; {len(denied)} input device(s) denied, e.g. '
                           f'{denied[0]}: {INPUT_GROUP}')
    raise GamepadError('no gamepad in /dev/input/event* (plug one in, give device:=/dev/'
                       'input/eventN, or keyboard:=true to use this terminal)')


def absinfo_of(pad) -> dict:
    """Return {axis code: (min, max, value)} of an ``evdev.InputDevice``."""
    return {code: (info.min, info.max, info.value)
            for code, info in pad.capabilities(absinfo=True).get(EV_ABS, [])
            if code in AXES}


# Keys of a terminal and what they do on the xpad layout: a tap (press and release), the
# RB toggle (a terminal has no key release), or a d-pad tap: (axis, value).
KEY_TAPS = {'b': 1, ' ': 1, 's': 7, '\r': 7, '\n': 7, 'p': 6, 'x': 2}
KEY_TOGGLES = {'r': 5}
KEY_AXES = {'\x1b[A': (7, 1.0), '\x1b[B': (7, -1.0), '\x1b[D': (6, 1.0), '\x1b[C': (6, -1.0)}
KEY_HELP = ('keys: b or space e-stop, s or Enter resume, p pause, x carry back, r intervene '
            'on/off, arrows the d-pad (left/right joint, up/down target)')


class KeyboardPad:
    """A terminal's keys as a pad: each key gives the Joy states to publish, in order."""

    def __init__(self):
        self.buttons = [0] * len(BUTTONS)
        self.axes = [0.0] * len(AXES)
        self._pending = ''

    @property
    def held(self) -> bool:
        return any(self.buttons)

    def _state(self):
        return list(self.axes), list(self.buttons)

    def feed(self, text: str) -> list:
        """Take typed characters; return the (axes, buttons) states they give, in order."""
        self._pending += text
        states = []
        while self._pending:
            chunk = self._pending
            if chunk.startswith('\x1b'):
                if len(chunk) < 3:
                    break  # an arrow key's sequence still arriving
                key, self._pending = chunk[:3], chunk[3:]
            else:
                key, self._pending = chunk[0].lower(), chunk[1:]
            if key in KEY_TAPS:
                i = KEY_TAPS[key]
                was = self.buttons[i]
                self.buttons[i] = 1
                states.append(self._state())
                self.buttons[i] = was
                states.append(self._state())
            elif key in KEY_TOGGLES:
                i = KEY_TOGGLES[key]
                self.buttons[i] = 1 - self.buttons[i]
                states.append(self._state())
            elif key in KEY_AXES:
                axis, value = KEY_AXES[key]
                self.axes[axis] = value
                states.append(self._state())
                self.axes[axis] = 0.0
                states.append(self._state())
        return states
