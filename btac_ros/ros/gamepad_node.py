"""gamepad node: a gamepad (python-evdev) or a terminal's keys as ``sensor_msgs/Joy`` on ``joy``.

In the ``joy`` package's conventions (:mod:`btac_ros.drivers.gamepad`): axes -1..1, buttons
0/1, ``header.stamp``, one message on every change and again at ``autorepeat_rate`` while
anything is held, so a ``joy_node`` works in its place. ``keyboard:=true`` reads the keys of
the terminal it runs in (no display needed). The learner maps the buttons to e-stop, pause,
carry back and intervention (:mod:`btac_ros.control.joy`, docs/hands_on.md).
"""
import os
import select
import sys
import threading

from btac_ros.control import contract as c
from btac_ros.control.gamepad_config import GAMEPAD_PARAMS, GamepadConfig
from btac_ros.drivers import gamepad as pad_io

NAME = c.GAMEPAD_NODE
SUMMARY = 'Gamepad (evdev) or keyboard as sensor_msgs/Joy on joy (btac_ros).'
POLL = 0.1  # s the reader thread waits for input before it looks at the stop flag


class GamepadNode:
    """Publishes the pad's state; a thread reads the device (or the terminal)."""

    def __init__(self, node, cfg):
        from rclpy.clock import Clock, ClockType
        from sensor_msgs.msg import Joy
        from btac_ros.ros.qos import topic_qos

        self.node, self.cfg, self.done = node, cfg, False
        self.log = node.get_logger()
        self.messages = 0
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._tty = None
        if cfg.keyboard:
            if not os.isatty(sys.stdin.fileno()):
                raise pad_io.GamepadError('keyboard:=true reads the keys of a terminal, and '
                                          'standard input is not one')
            self.pad, self.device = pad_io.KeyboardPad(), None
            self._raw_terminal()
            source = f'the keys of this terminal ({pad_io.KEY_HELP})'
        else:
            self.device = pad_io.open_pad(cfg.device)
            self.pad = pad_io.PadState(pad_io.absinfo_of(self.device), cfg.deadzone)
            source = f'{self.device.path} ({self.device.name})'
        self._msg = Joy()
        self._msg.header.frame_id = cfg.frame_id
        self.pub = node.create_publisher(Joy, c.JOY.name, topic_qos(c.JOY))
        node.create_timer(1.0 / cfg.autorepeat_rate, self._on_repeat,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._thread = threading.Thread(target=self._read, name='gamepad', daemon=True)
        self._thread.start()
        self.log.info(f'publishing {node.resolve_topic_name(c.JOY.name)} from {source}')

    def _raw_terminal(self):
        import termios
        import tty
        fd = sys.stdin.fileno()
        self._tty = (fd, termios.tcgetattr(fd))
        tty.setcbreak(fd)  # keys one at a time, no echo; Ctrl-C still stops the node

    def _publish(self, axes, buttons):
        with self._lock:
            self._msg.header.stamp = self.node.get_clock().now().to_msg()
            self._msg.axes = [float(a) for a in axes]
            self._msg.buttons = [int(b) for b in buttons]
            self.pub.publish(self._msg)
            self.messages += 1

    def _read(self):
        if self.device is not None:
            fd, read = self.device.fd, self._read_pad
        else:
            fd, read = sys.stdin.fileno(), self._read_keys
        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([fd], [], [], POLL)
                if ready:
                    read()
            except OSError as exc:  # the pad was unplugged
                self.log.error(f'gamepad read failed: {exc}; no more joy messages')
                return

    def _read_pad(self):
        for event in self.device.read():
            if self.pad.apply(event.type, event.code, event.value):
                self._publish(self.pad.axes, self.pad.buttons)

    def _read_keys(self):
        text = os.read(sys.stdin.fileno(), 64).decode(errors='replace')
        for axes, buttons in self.pad.feed(text):
            self._publish(axes, buttons)

    def _on_repeat(self):
        if self.pad.held:
            self._publish(self.pad.axes, self.pad.buttons)

    def close(self):
        """Stop the reader, give the terminal back, release the device."""
        self._stop.set()
        self._thread.join(timeout=2 * POLL + 1.0)
        if self._tty is not None:
            import termios
            termios.tcsetattr(self._tty[0], termios.TCSADRAIN, self._tty[1])
        if self.device is not None:
            self.device.close()
        self.log.info(f'stopped after {self.messages} joy messages')

    def waiting(self):
        """Return what the pad waits for: a subscriber of joy (the learner)."""
        if self.pub.get_subscription_count():
            return []
        return [f'a subscriber of {c.JOY.name} (the learner)']


def make(node, cfg):
    """Return the gamepad node's shell on ``node``."""
    return GamepadNode(node, cfg)


def main(argv=None):
    from btac_ros.ros.runner import run_node
    argv = sys.argv if argv is None else argv
    return run_node(argv, NAME, GAMEPAD_PARAMS, GamepadConfig, make, NAME, SUMMARY)


if __name__ == '__main__':
    sys.exit(main())
