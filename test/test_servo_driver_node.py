"""servo_driver node (mock): topics, register writes, startup faults, learner + check-driver.

The register-level unit tests are in test_servos.py; here the same writes arrive through ROS.
"""
import dataclasses
import math
import pathlib
import signal
import statistics
import subprocess
import sys
import time

import pytest

from btac_ros.drivers.fake_pca9685 import LOG_HEADER, read_log
from btac_ros.control import contract as c
from ros_helpers import child_env, Children, fresh_domain, InProcess, node_argv, wait_for

pytestmark = pytest.mark.timeout(120)
ROOT = pathlib.Path(__file__).resolve().parents[1]
LED = {ch: 0x06 + 4 * ch for ch in range(16)}           # LEDn_ON_L


def counts(angle, low=-0.5, high=0.5, pulse_low=1200.0, pulse_high=1800.0):
    """LEDn_OFF of ``angle`` at 50 Hz, by hand: pulse (us) * 25 MHz / (4096 * 122) * 4096."""
    pulse = pulse_low + (angle - low) / (high - low) * (pulse_high - pulse_low)
    return round(pulse * 25 / 122)


def blocks(channels, angles):
    """Return the register writes of one command: per joint LEDn_ON = 0, LEDn_OFF = counts."""
    rows = []
    for ch, angle in zip(channels, angles):
        off = counts(angle)
        rows += [(LED[ch], 0), (LED[ch] + 1, 0), (LED[ch] + 2, off & 0xFF),
                 (LED[ch] + 3, off >> 8)]
    return rows


def full_off(channels):
    return [(LED[ch] + 3, 0x10) for ch in channels]


class Probe:
    """An in-process node with the learner's view of the driver's topics."""

    def __init__(self, domain):
        from diagnostic_msgs.msg import DiagnosticArray
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray, Int32
        from btac_ros.ros.qos import RELIABLE_QOS, SENSOR_QOS

        self.g = InProcess(domain)
        node = self.g.node('probe')
        self.Command = Float64MultiArray
        self.states, self.counts, self.diagnostics, self.commands = [], [], [], []
        self.subs = [
            node.create_subscription(JointState, c.JOINT_STATES.name, self.states.append,
                                     SENSOR_QOS),
            node.create_subscription(Int32, c.WHEEL_ENCODER.name,
                                     lambda m: self.counts.append(m.data), SENSOR_QOS),
            node.create_subscription(DiagnosticArray, c.DIAGNOSTICS.name,
                                     lambda m: self.diagnostics.extend(m.status), 10),
            node.create_subscription(Float64MultiArray, c.COMMANDS.name,
                                     lambda m: self.commands.append(list(m.data)),
                                     RELIABLE_QOS)]
        self.pub = node.create_publisher(Float64MultiArray,
                                         c.COMMANDS.name, RELIABLE_QOS)

    def send(self, data):
        self.pub.publish(self.Command(data=[float(v) for v in data]))

    def wait_state(self, angles, timeout=10.0):
        """Spin until joint_states report ``angles``."""
        wait_for(lambda: self.states and list(self.states[-1].position) == pytest.approx(
            angles), timeout, self.g.spin, f'joint_states {angles}')

    def close(self):
        self.g.close()


@pytest.fixture
def graph(tmp_path):
    domain = fresh_domain()
    kids = Children(child_env(domain, tmp_path), tmp_path)
    probe = Probe(domain)
    yield kids, probe
    probe.close()
    kids.close()


def rows_written(log):
    """Return the mock log's rows; [] until the driver has opened it and written its header."""
    if not log.exists() or log.stat().st_size <= len(LOG_HEADER):
        return []
    return read_log(log)


def driver(tmp_path, **params):
    return node_argv('servo_driver_node', hardware='mock', mock_log=tmp_path / 'mock.csv',
                     **params)


def test_commands_through_ros_become_register_writes(graph, tmp_path):
    kids, probe = graph
    channels = (2, 9)
    proc = kids.start('driver', driver(tmp_path, channels=list(channels), encoder='gpio',
                                       command_timeout=0.0, rest_pose=[0.25, -0.5]))
    log = tmp_path / 'mock.csv'
    probe.g.wait_matched(probe.pub, *probe.subs[:2], timeout=20)
    probe.wait_state([0.25, -0.5])                       # starts at the rest pose
    rows = read_log(log)
    assert rows == [(0, 0x30), (1, 0x04), (0xFD, 0x10), (0xFE, 121), (0, 0x20),
                    *blocks(channels, [0.25, -0.5])]
    seen = len(rows)

    # The first command is sent until it shows: the driver's subscription may not have
    # matched the probe's publisher yet. Each copy that arrives writes the same registers.
    wait_for(lambda: probe.states and list(probe.states[-1].position) == [0.0, 0.5], 10,
             lambda: (probe.send([0.0, 0.5]), probe.g.spin_for(0.1)), 'the first command')
    rows = read_log(log)
    first = blocks(channels, [0.0, 0.5])                 # 1500 us and 1800 us
    copies = (len(rows) - seen) // len(first)
    assert copies >= 1 and rows[seen:] == first * copies and counts(0.0) == 307
    probe.g.spin_for(0.2)
    seen = len(read_log(log))

    for bad in ([0.1], [0.1, 0.2, 0.3], [math.nan, 0.0], [0.0, -math.inf]):
        probe.send(bad)
    probe.send([0.9, -2.0])                              # clamped onto [-0.5, 0.5]
    probe.wait_state([0.5, -0.5])
    rows = read_log(log)
    assert rows[seen:] == blocks(channels, [0.5, -0.5])  # the bad ones wrote nothing
    seen = len(rows)

    # joint_states: the commanded angles by name, stamped, at publish_rate; encoder at 0.
    probe.g.spin_for(1.0)
    last = probe.states[-1]
    assert list(last.name) == ['joint1', 'joint2']
    stamps = [s.header.stamp.sec + s.header.stamp.nanosec * 1e-9 for s in probe.states[-40:]]
    period = statistics.median(b - a for a, b in zip(stamps, stamps[1:]))
    assert period == pytest.approx(1 / 50.0, rel=0.25), period
    assert probe.counts and set(probe.counts) == {0}

    def counted():
        values = {kv.key: kv.value for s in probe.diagnostics
                  if s.name.startswith('servo_driver') for kv in s.values}
        return (values.get('wrong_length'), values.get('non_finite'),
                values.get('clamped')) == ('2', '2', '1')
    wait_for(counted, 5, probe.g.spin, 'the bad commands counted on /diagnostics')

    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=20) == 0, kids.log('driver')
    assert read_log(log)[seen:] == blocks(channels, [0.25, -0.5])   # shutdown: rest pose
    print(f'joint_states median period {period * 1000:.1f} ms')


def test_timeout_relax_and_shutdown_full_off(graph, tmp_path):
    kids, probe = graph
    proc = kids.start('driver', driver(tmp_path, encoder='none', command_timeout=0.5,
                                       on_timeout='relax'))
    log = tmp_path / 'mock.csv'
    probe.g.wait_matched(probe.pub, probe.subs[0], timeout=20)
    wait_for(lambda: rows_written(log)[13:] == full_off((0, 1)), 10, probe.g.spin,
             'relaxed after 0.5 s without a command')
    assert read_log(log)[5:13] == blocks((0, 1), [0.0, 0.0])        # start: the middle
    wait_for(lambda: any('relaxed' in s.message for s in probe.diagnostics), 5, probe.g.spin,
             'relaxed on /diagnostics')
    wait_for(lambda: probe.states and list(probe.states[-1].position) == [0.1, -0.1], 10,
             lambda: (probe.send([0.1, -0.1]), probe.g.spin_for(0.1)), 'the command')
    assert read_log(log)[15:23] == blocks((0, 1), [0.1, -0.1])      # revived by the command
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=20) == 0, kids.log('driver')
    assert read_log(log)[-2:] == full_off((0, 1))                   # shutdown: full off


FAULTS = {
    'no I2C bus': ({'hardware': 'pca9685', 'i2c_bus': 99, 'encoder': 'none'},
                   'i2c_bus: no I2C bus /dev/i2c-99'),
    'no device': ({'i2c_address': 0x41, 'encoder': 'none'},
                  'i2c_address: no device answers at 0x41'),
    'pin in use': ({'encoder': 'gpio', 'encoder_pins': '[5, 5]'},
                   'encoder_pins: GPIO pin in use'),
    'no board before no GPIO': ({'hardware': 'pca9685', 'encoder': 'gpio'},  # off a Pi
                                'i2c_bus: no I2C bus /dev/i2c-1'),
    'no bus port before the encoder': ({'hardware': 'feetech', 'port': '/dev/ttyUSB9',
                                        'encoder': 'gpio'}, 'port: '),
    'bus defaults: no encoder needed': ({'hardware': 'feetech', 'port': '/dev/ttyUSB9'},
                                        'port: '),
    'no board before no serial port': ({'hardware': 'pca9685', 'encoder': 'serial',
                                        'serial_port': '/dev/btac-no-port'},
                                       'i2c_bus: no I2C bus /dev/i2c-1'),
    'lengths': ({'channels': '[0]'},
                "invalid parameter 'channels': must hold one value per joint"),
    'channel twice': ({'channels': '[3, 3]'},
                      "invalid parameter 'channels': channel 3 used twice"),
}


@pytest.fixture(scope='module')
def faults(tmp_path_factory):
    """Start the driver once per fault, all at once; return {fault: (status, output)}."""
    log_dir = tmp_path_factory.mktemp('faults')
    procs = {name: subprocess.Popen(
        node_argv('servo_driver_node', **{'hardware': 'mock', **params}),
        env=child_env(fresh_domain(), log_dir), text=True, stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT) for name, (params, _) in FAULTS.items()}
    results = {}
    try:
        for name, proc in procs.items():
            out, _ = proc.communicate(timeout=60)
            results[name] = (proc.returncode, out)
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    return results


@pytest.mark.parametrize('fault', FAULTS)
def test_startup_fault_is_one_line_and_exit_2(faults, fault):
    status, out = faults[fault]
    lines = out.strip().splitlines()
    assert status == 2 and len(lines) == 1, out
    assert lines[0].startswith('servo_driver: ' + FAULTS[fault][1]), lines


def test_help_lists_every_parameter_without_ros():
    from btac_ros.control.driver_config import ServoDriverConfig
    code = ('import sys; from btac_ros.ros import servo_driver_node as n; '
            "n.main(['servo_driver', '--help']); print('rclpy' in sys.modules)")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    for f in dataclasses.fields(ServoDriverConfig):
        assert f'  {f.name} ' in out.stdout
    assert out.stdout.startswith('usage: servo_driver ')
    assert out.stdout.strip().endswith('False')


def test_learner_and_check_driver_against_the_mock_driver(graph, tmp_path):
    kids, probe = graph
    kids.start('driver', driver(tmp_path, encoder='gpio'))
    log = tmp_path / 'mock.csv'
    probe.g.wait_matched(probe.subs[0], timeout=20)
    check = subprocess.run([sys.executable, '-m', 'btac_ros.cli', 'check-driver',
                            '--params-file', str(ROOT / 'config' / 'learner.yaml'), '--move',
                            '--duration', '1', '--discovery-timeout', '10'],
                           env=kids.env, capture_output=True, text=True, timeout=60)
    assert check.returncode == 0, check.stdout + check.stderr
    assert check.stdout.strip().endswith('driver conforms to the btac_ros contract')
    assert 'reached in' in check.stdout
    probe.g.spin_for(0.5)
    probe.commands.clear()                               # check-driver's own commands
    seen = len(read_log(log))

    steps = 15
    # The learner steps once both the driver and the probe subscribe to its commands.
    learner = kids.start('learner', node_argv('learner_node', mode='realtime',
                                              max_steps=steps, seed=3, command_subscribers=2))
    wait_for(lambda: learner.poll() is not None, 60, probe.g.spin, 'the learner to finish')
    assert learner.returncode == 0, kids.log('learner')
    # Under load the driver may still be writing the last commands.
    deadline = time.monotonic() + 10
    while len(read_log(log)) - seen < 8 * len(probe.commands) and time.monotonic() < deadline:
        probe.g.spin()
    rows = read_log(log)[seen:]
    writes = [tuple(rows[i:i + 8]) for i in range(0, len(rows), 8)]
    assert len(rows) % 8 == 0 and len(writes) >= steps - 1, writes
    # Each command is one write of both joints' LEDn registers, in the learner's order.
    # The last command may be lost as the learner shuts down (a reliable writer that is gone
    # cannot resend). So each command the probe saw, but its first and last, must be among
    # the writes, in order.
    assert len(probe.commands) >= 5, probe.commands       # not a vacuous check
    i = 0
    for command in probe.commands[1:-1]:
        expected = tuple(blocks((0, 1), command))
        while i < len(writes) and writes[i] != expected:
            i += 1
        assert i < len(writes), f'command {command} not in the register writes'
        i += 1
    grid = {counts(-0.5 + k / 7) for k in range(8)}       # the learner's 8 positions
    assert {w[2][1] | w[3][1] << 8 for w in writes} <= grid
    print(check.stdout)
    print(f'{len(probe.commands)} learner commands -> {len(writes)} register writes')
