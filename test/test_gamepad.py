"""The gamepad node's input: evdev event records, joy's conventions, the keyboard, the node."""
import os
import signal
import subprocess
import sys
import time

import pytest

from btac_ros.drivers import gamepad as pad_io
from btac_ros.control import contract as c
from ros_helpers import child_env, fresh_domain, InProcess, wait_for

pytestmark = pytest.mark.timeout(120)
BTN_B, BTN_START, HAT0X, HAT0Y, ABS_X, ABS_Z = 305, 315, 16, 17, 0, 2
# An xpad's axes: sticks -32768..32767, triggers 0..255, the d-pad -1..1, all at rest.
XPAD_ABS = {0: (-32768, 32767, 0), 1: (-32768, 32767, 0), 2: (0, 255, 0),
            3: (-32768, 32767, 0), 4: (-32768, 32767, 0), 5: (0, 255, 0), 16: (-1, 1, 0),
            17: (-1, 1, 0)}


def record(*events, sec=1700000000):
    """Return the bytes a read of /dev/input/eventN gives for ``events`` (type, code, value)."""
    return b''.join(pad_io.EVENT.pack(sec, 1000 * k, *e) for k, e in enumerate(events))


SYN = (pad_io.EV_SYN, pad_io.SYN_REPORT, 0)


def test_recorded_input_events_parse_and_fold_into_joy_conventions():
    data = record((pad_io.EV_KEY, BTN_B, 1), SYN,                      # B down
                  (pad_io.EV_ABS, HAT0Y, -1), (pad_io.EV_ABS, ABS_X, -32768), SYN,  # up, left
                  (pad_io.EV_ABS, ABS_Z, 255), SYN,                    # LT pulled
                  (pad_io.EV_KEY, BTN_B, 0), (pad_io.EV_ABS, HAT0Y, 0), SYN)
    events = pad_io.parse_events(data)
    assert len(events) == 10 and events[0] == (1700000000, 0, pad_io.EV_KEY, BTN_B, 1)
    pad = pad_io.PadState(XPAD_ABS)
    assert pad.axes[2] == 1.0 and pad.axes[5] == 1.0 and not pad.held  # triggers released
    states = []
    for _, _, etype, code, value in events:
        if pad.apply(etype, code, value):
            states.append((list(pad.axes), list(pad.buttons)))
    assert len(states) == 4
    assert states[0][1][1] == 1 and pad_io.BUTTONS[1] == BTN_B
    assert states[1][0][7] == 1.0 and states[1][0][0] == 1.0           # up and left: +1
    assert states[2][0][2] == -1.0                                      # a pulled trigger
    assert states[3][1][1] == 0 and states[3][0][7] == 0.0 and pad.held  # LT still pulled
    with pytest.raises(ValueError, match='whole number'):
        pad_io.parse_events(data[:-1])


def test_deadzone_and_no_message_without_a_change():
    pad = pad_io.PadState(XPAD_ABS, deadzone=0.05)
    assert not pad.apply(pad_io.EV_ABS, ABS_X, 1000) and not pad.apply(*SYN)  # inside it
    assert pad.axes[0] == 0.0
    pad.apply(pad_io.EV_ABS, ABS_X, 32767)
    assert pad.apply(*SYN) and pad.axes[0] == -1.0
    assert pad_io.joy_axis(0, -32768, 32767, 0.0) == pytest.approx(0.0, abs=1e-4)


def test_keyboard_keys_give_taps_toggles_and_dpad_presses():
    pad = pad_io.KeyboardPad()
    states = pad.feed('b')
    assert [s[1][1] for s in states] == [1, 0]                           # a tap of B
    assert pad.feed('r')[-1][1][5] == 1 and pad.held                     # RB held
    assert pad.feed('\x1b[') == []                                       # half an arrow
    up = pad.feed('A')
    assert [s[0][7] for s in up] == [1.0, 0.0] and all(s[1][5] for s in up)
    assert [s[0][6] for s in pad.feed('\x1b[C')] == [-1.0, 0.0]          # right: next joint
    assert pad.feed('r')[-1][1][5] == 0 and not pad.held
    assert pad.feed('?') == []


def test_a_missing_device_or_no_permission_is_one_line(monkeypatch):
    with pytest.raises(pad_io.GamepadError, match='^no input device /dev/input/event99'):
        pad_io.open_pad('/dev/input/event99')
    import evdev

    def denied(path):
        raise PermissionError(13, 'Permission denied')
    monkeypatch.setattr(evdev, 'InputDevice', denied)
    with pytest.raises(pad_io.GamepadError) as info:
        pad_io.open_pad('/dev/input/event3')
    assert str(info.value).startswith('cannot read /dev/input/event3: permission denied; add '
                                      'yourself to the input group')


@pytest.mark.skipif(not os.path.exists('/dev/uinput'),
                    reason='/dev/uinput is missing here: no virtual gamepad can be made, the '
                           'recorded input_event bytes above stand in')
def test_a_uinput_gamepad_reads_as_joy():
    import evdev
    from evdev import AbsInfo, ecodes as e
    caps = {e.EV_KEY: list(pad_io.BUTTONS),
            e.EV_ABS: [(code, AbsInfo(value=v, min=lo, max=hi, fuzz=0, flat=0, resolution=0))
                       for code, (lo, hi, v) in XPAD_ABS.items()]}
    with evdev.UInput(caps, name='btac test pad') as ui:
        time.sleep(0.5)
        device = pad_io.open_pad(ui.device.path)
        pad = pad_io.PadState(pad_io.absinfo_of(device))
        ui.write(e.EV_KEY, BTN_B, 1)
        ui.syn()
        deadline = time.monotonic() + 5
        while pad.buttons[1] != 1 and time.monotonic() < deadline:
            for event in _read(device):
                pad.apply(event.type, event.code, event.value)
            time.sleep(0.01)
        assert pad.buttons[1] == 1
        device.close()


def _read(device):
    try:
        return list(device.read())
    except BlockingIOError:
        return []


def test_the_keyboard_node_publishes_joy_from_a_terminal(tmp_path):
    from sensor_msgs.msg import Joy
    from btac_ros.ros.qos import RELIABLE_QOS
    domain = fresh_domain()
    g = InProcess(domain)
    got = []
    sub = g.node('listener').create_subscription(Joy, c.JOY.name, got.append, RELIABLE_QOS)
    master, slave = os.openpty()
    proc = subprocess.Popen([sys.executable, '-m', 'btac_ros.ros.gamepad_node', '--ros-args',
                             '-p', 'keyboard:=true'], stdin=slave, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, env=child_env(domain, tmp_path),
                            start_new_session=True)
    os.close(slave)
    try:
        wait_for(lambda: sub.get_publisher_count(), 20, g.spin, 'the gamepad node')
        g.spin_for(0.5)
        os.write(master, b'b')
        wait_for(lambda: len(got) >= 2, 10, g.spin, 'two joy messages')
        assert [m.buttons[1] for m in got[:2]] == [1, 0] and len(got[0].axes) == 8
        assert got[0].header.frame_id == c.JOY.name and got[0].header.stamp.sec > 0
        os.write(master, b'r')                                     # RB held: autorepeat
        g.spin_for(0.6)
        held = [m for m in got[2:] if m.buttons[5] == 1]
        assert len(held) >= 8, len(held)                           # 20 Hz while held
    finally:
        os.killpg(proc.pid, signal.SIGINT)
        out, _ = proc.communicate(timeout=20)
        os.close(master)
        g.close()
    assert proc.returncode == 0, out
    assert b'joy messages' in out


def test_the_keyboard_node_needs_a_terminal(tmp_path):
    run = subprocess.run([sys.executable, '-m', 'btac_ros.ros.gamepad_node', '--ros-args',
                          '-p', 'keyboard:=true'], stdin=subprocess.DEVNULL,
                         capture_output=True, text=True, timeout=60,
                         env=child_env(fresh_domain(), tmp_path))
    assert run.returncode == 2 and run.stderr.strip().splitlines() == [
        'gamepad: keyboard:=true reads the keys of a terminal, and standard input is not one']


def test_btac_graph_joy_keyboard_stops_and_resumes_the_run(tmp_path):
    """``btac graph --joy keyboard`` in a terminal: b stops the learner, s resumes it."""
    master, slave = os.openpty()
    out = tmp_path / 'run'
    proc = subprocess.Popen([sys.executable, '-m', 'btac_ros.cli', 'graph', '--realtime',
                             '--steps', '12', '--joy', 'keyboard', '--no-progress', '--out',
                             str(out), '--domain', str(fresh_domain())], stdin=slave,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=child_env(fresh_domain(), tmp_path), start_new_session=True)
    os.close(slave)
    try:
        learner_log = out / 'learner.log'
        wait_for(lambda: learner_log.exists() and 'stepping' in learner_log.read_text(), 60,
                 None, 'the learner stepping')
        time.sleep(0.5)
        os.write(master, b'b')
        wait_for(lambda: 'E-STOP (e-stop button)' in learner_log.read_text(), 20, None,
                 'the e-stop')
        time.sleep(0.5)
        os.write(master, b's')
        stdout, stderr = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        os.close(master)
    assert proc.returncode == 0, stderr
    assert 'keys: b or space e-stop' in stderr and '12 steps' in stdout
    log = learner_log.read_text()
    assert 'resumed (resume button)' in log and "'estops': 1" in log
    assert 'publishing /joy from the keys of this terminal' in (out / 'gamepad.log').read_text()
