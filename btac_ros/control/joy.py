"""A person's hand on the learner: ``sensor_msgs/Joy`` buttons and axes become actions.

The mapping (:class:`JoyMapping`, a YAML file given as the learner's ``joy_mapping``) uses
the Linux ``xpad`` indices of the ``joy`` package (an Xbox-style pad: buttons 0 A, 1 B, 2 X,
3 Y, 4 LB, 5 RB, 6 Back, 7 Start; axes 6 and 7 the d-pad, left and up positive):

=============  =======  ===========================================================
action         default  what it does
=============  =======  ===========================================================
``estop``      1 (B)    e-stop, latched: no command leaves the learner, the driver's
                        ``~/relax`` makes the servos limp; with ``joy_deadman`` the
                        button is held to run instead (released = stopped)
``resume``     7 Start  resume after a latched e-stop (a fresh transition)
``pause``      6 Back   pause or resume learning (the policy still acts), as
                        ``~/set_learning``
``carry_back`` 2 (X)    carrying the robot: the learner holds its last command and
                        counts no progress; press again once it is down (a fresh
                        transition on a new baseline: the move is no reward)
``intervene``  5 (RB)   held: the person drives; the d-pad steps the chosen joint's
                        target one position a press, and the learner learns from it
``joint_axis`` 6        d-pad left / right: the previous / next joint
``target_axis`` 7       d-pad up / down: the chosen joint's target one position up / down
=============  =======  ===========================================================

:class:`JoyInput` turns successive Joy messages into :data:`events <EVENTS>` (edges of
buttons and d-pad presses) and knows the deadman's state. Not in the paper.
"""
from dataclasses import dataclass, fields

from btac_ros.core.settings import ConfigError, setting

ESTOP, RESUME, PAUSE, CARRY_BACK = 'estop', 'resume', 'pause', 'carry_back'
INTERVENE_ON, INTERVENE_OFF = 'intervene_on', 'intervene_off'
JOINT_PREVIOUS, JOINT_NEXT, TARGET_UP, TARGET_DOWN = 'joint-', 'joint+', 'target+', 'target-'
EVENTS = (ESTOP, RESUME, PAUSE, CARRY_BACK, INTERVENE_ON, INTERVENE_OFF, JOINT_PREVIOUS,
          JOINT_NEXT, TARGET_UP, TARGET_DOWN)
PRESSED = 0.5  # an axis further from 0 than this is a d-pad press


@dataclass(frozen=True)
class JoyMapping:
    """Which Joy button or axis does what (Linux xpad indices, as the ``joy`` package)."""

    estop: int = setting(1, 'button: e-stop, latched (held-to-run with joy_deadman) (B)')
    resume: int = setting(7, 'button: resume after an e-stop (Start)')
    pause: int = setting(6, 'button: pause or resume learning (Back)')
    carry_back: int = setting(2, 'button: carrying the robot back; again when it is down (X)')
    intervene: int = setting(5, 'button, held: the person drives with the d-pad (RB)')
    joint_axis: int = setting(6, 'axis: d-pad left/right, the previous/next joint')
    target_axis: int = setting(7, 'axis: d-pad up/down, the target one position up/down')

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ConfigError(f.name, f'must be a button or axis index >= 0, got {value!r}')
        seen = {}
        for name in ('estop', 'resume', 'pause', 'carry_back', 'intervene'):
            button = getattr(self, name)
            if button in seen:
                raise ConfigError(name, f'button {button} is {seen[button]} already')
            seen[button] = name
        if self.joint_axis == self.target_axis:
            raise ConfigError('target_axis', f'axis {self.target_axis} is joint_axis already')


def load_mapping(path: str) -> JoyMapping:
    """Return the mapping in YAML file ``path`` ('' = the defaults); one-line errors.

    The file holds any of :class:`JoyMapping`'s fields (``estop: 0``); a missing or
    malformed file or an unknown key is a ParamsFileError, a bad value a ConfigError.
    """
    from btac_ros.control.params_file import check_keys, load_yaml, ParamsFileError
    from btac_ros.core.settings import param_table
    if not path:
        return JoyMapping()
    doc = load_yaml(path)
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise ParamsFileError(f'{path}: a joy mapping is a mapping of action: index')
    table = param_table(JoyMapping)
    check_keys(doc, 'joy mapping', table, f'{path}: ')
    try:
        return JoyMapping(**{k: v for k, v in doc.items() if k in {p.name for p in table}})
    except ConfigError as exc:
        raise ParamsFileError(f'{path}: {exc}') from None


class JoyInput:
    """The last Joy message and its edges: ``update`` returns the events it brings."""

    def __init__(self, mapping: JoyMapping):
        self.mapping = mapping
        self.buttons = ()
        self.axes = ()
        self.last_t = None  # wall time (s) of the last message
        self.messages = 0

    def button(self, index, buttons=None):
        buttons = self.buttons if buttons is None else buttons
        return index < len(buttons) and bool(buttons[index])

    def _axis(self, index, axes):
        value = axes[index] if index < len(axes) else 0.0
        return 1 if value > PRESSED else -1 if value < -PRESSED else 0

    @property
    def deadman_held(self) -> bool:
        """The e-stop button is held (held-to-run: the robot may run)."""
        return self.button(self.mapping.estop)

    @property
    def intervening(self) -> bool:
        return self.button(self.mapping.intervene)

    def update(self, t: float, axes, buttons) -> list:
        """Take a Joy message at wall time ``t`` (s); return its events in order."""
        m = self.mapping
        old_b, old_a = self.buttons, self.axes
        self.buttons, self.axes = tuple(int(b) for b in buttons), tuple(float(a) for a in axes)
        self.last_t = t
        self.messages += 1
        events = []

        def pressed(index):
            return self.button(index) and not self.button(index, old_b)

        if pressed(m.estop):
            events.append(ESTOP)
        for index, event in ((m.resume, RESUME), (m.pause, PAUSE), (m.carry_back, CARRY_BACK)):
            if pressed(index):
                events.append(event)
        if pressed(m.intervene):
            events.append(INTERVENE_ON)
        elif self.button(m.intervene, old_b) and not self.intervening:
            events.append(INTERVENE_OFF)
        for index, up, down in ((m.joint_axis, JOINT_PREVIOUS, JOINT_NEXT),
                                (m.target_axis, TARGET_UP, TARGET_DOWN)):
            now = self._axis(index, self.axes)
            if now and now != self._axis(index, old_a):
                events.append(up if now > 0 else down)
        return events

    def stale(self, t: float, timeout: float) -> bool:
        """No message for ``timeout`` s (or none yet)."""
        return self.last_t is None or t - self.last_t > timeout


def presses(mapping: JoyMapping, person: list, joint: int, goal, n_axes: int = 8,
            n_buttons: int = 11) -> list:
    """Return the (axes, buttons) Joy states a person sends, RB held, to reach ``goal``.

    ``person``: the targets now, ``joint``: the d-pad's joint now. Each press is the d-pad
    pushed and let go (two states); joints are chosen with ``joint_axis`` (negative: next),
    targets moved with ``target_axis``. For scripted demonstrations and tests.
    """
    held = [0] * n_buttons
    held[mapping.intervene] = 1
    rest = [0.0] * n_axes
    states = []

    def tap(axis, value):
        pushed = list(rest)
        pushed[axis] = value
        states.extend([(pushed, held), (rest, held)])

    for j, target in enumerate(goal):
        while joint != j:
            tap(mapping.joint_axis, -1.0)
            joint = (joint + 1) % len(goal)
        for _ in range(abs(target - person[j])):
            tap(mapping.target_axis, 1.0 if target > person[j] else -1.0)
    return states
