"""A hand on the robot: joy messages on the live graph, and what a demonstration teaches.

E-stop and relax on a PCA9685 and on a servo bus, deadman, pause, carry back, intervention.
"""
import time

import numpy as np
import pytest

from btac_ros.control.learner_config import LearnerConfig
from btac_ros.drivers.vendors import protocol
from btac_ros.drivers.fake_bus import FakeBus, FakeServo
from btac_ros.cli.hands_on import demonstrated_life
from btac_ros.control import contract as c
from ros_helpers import child_env, Children, fresh_domain, InProcess, node_argv, wait_for
from test_servo_driver_node import full_off, read_log

pytestmark = pytest.mark.timeout(120)
B, START, BACK, X, RB = 1, 7, 6, 2, 5
PERIOD = LearnerConfig().control_period


class Hand:
    """An in-process person: a Joy publisher, and the learner's commands with their times."""

    def __init__(self, domain):
        from sensor_msgs.msg import Joy
        from std_msgs.msg import Float64MultiArray
        from btac_ros.ros.qos import RELIABLE_QOS
        self.g = InProcess(domain)
        node = self.g.node('hand')
        self.Joy = Joy
        self.commands = []  # (receive time, data)
        self.pub = node.create_publisher(Joy, c.JOY.name, RELIABLE_QOS)
        self.sub = node.create_subscription(
            Float64MultiArray, c.COMMANDS.name,
            lambda m: self.commands.append((time.monotonic(), list(m.data))), RELIABLE_QOS)

    def send(self, *pressed, target=0.0, joint=0.0):
        axes = [0.0] * 8
        axes[6], axes[7] = joint, target
        self.pub.publish(self.Joy(axes=axes, buttons=[int(i in pressed) for i in range(11)]))
        return time.monotonic()

    def wait_commands(self, n, timeout=30.0):
        have = len(self.commands)
        wait_for(lambda: len(self.commands) >= have + n, timeout, self.g.spin,
                 f'{n} commands')

    def close(self):
        self.g.close()


@pytest.fixture
def hand(tmp_path):
    domain = fresh_domain()
    kids = Children(child_env(domain, tmp_path), tmp_path)
    person = Hand(domain)
    yield kids, person
    person.close()
    kids.close()


def learner(**params):
    return node_argv('learner_node', mode='realtime', **params)


def estop_and_resume(kids, person):
    """Press B while commands flow; return the commands' times after it and the press time."""
    wait_for(lambda: person.pub.get_subscription_count(), 20, person.g.spin, 'the learner')
    person.wait_commands(3)
    t_press = person.send(B)
    person.g.spin_for(1.0 + 2 * PERIOD)
    late = [t for t, _ in person.commands if t > t_press + PERIOD]
    return t_press, late


def test_estop_stops_commands_within_a_period_and_full_off_on_a_pca9685(hand, tmp_path):
    kids, person = hand
    log = tmp_path / 'mock.csv'
    kids.start('driver', node_argv('servo_driver_node', hardware='mock', mock_log=log,
                                   encoder='none', command_timeout=0.0))
    kids.start('learner', learner())
    _, late = estop_and_resume(kids, person)
    assert late == [], kids.log('learner')
    assert read_log(log)[-2:] == full_off((0, 1))             # ~/relax: full off, limp
    assert 'E-STOP (e-stop button)' in kids.log('learner')
    assert 'relaxed on request' in kids.log('driver')
    person.send()
    person.send(START)                                         # resume: commands again
    person.wait_commands(3)
    wait_for(lambda: read_log(log)[-2:] != full_off((0, 1)), 5, person.g.spin,
             'pulses again with the next command')


def test_estop_takes_the_torque_off_a_servo_bus(hand, vendor='feetech', model='sts3215'):
    # One vendor: both go through the same BusServos.relax (torque off on every id).
    pytest.importorskip('scservo_sdk', reason="pip install '.[servos]'")
    pytest.importorskip('dynamixel_sdk', reason="pip install '.[servos]'")
    kids, person = hand
    servos = {i: FakeServo(protocol(vendor), model, i) for i in (1, 2)}
    for servo in servos.values():
        servo.set_present(2048)
    with FakeBus(protocol(vendor), servos, ideal=True) as server:
        kids.start('driver', node_argv('servo_driver_node', hardware=vendor, port=server.path,
                                       encoder='none', retries=1))
        kids.start('learner', learner())
        wait_for(lambda: all(s.torque for s in servos.values()), 20, person.g.spin,
                 'torque on')
        _, late = estop_and_resume(kids, person)
        assert late == [], kids.log('learner')
        assert not any(s.torque for s in servos.values())      # limp
        person.send()
        person.send(START)
        person.wait_commands(2)
        wait_for(lambda: all(s.torque for s in servos.values()), 10, person.g.spin,
                 'torque on again with the next command')


def test_a_silent_pad_in_deadman_mode_stops_the_robot(hand, tmp_path):
    kids, person = hand
    log = tmp_path / 'mock.csv'
    kids.start('driver', node_argv('servo_driver_node', hardware='mock', mock_log=log,
                                   encoder='none', command_timeout=0.0))
    kids.start('learner', learner(joy_deadman='true', joy_timeout=0.5))
    wait_for(lambda: person.pub.get_subscription_count(), 20, person.g.spin, 'the learner')
    person.g.spin_for(1.0)
    assert person.commands == []                               # not held: never runs
    end = time.monotonic() + 1.5
    while time.monotonic() < end:                              # held, at joy's 20 Hz
        person.send(B)
        person.g.spin_for(0.05)
    assert len(person.commands) >= 3
    t_last = time.monotonic()                                  # the pad goes silent
    person.g.spin_for(0.5 + 1.0)
    late = [t for t, _ in person.commands if t > t_last + 0.5 + PERIOD]
    assert late == [], kids.log('learner')
    assert 'no joy message for 0.5 s (joy_deadman)' in kids.log('learner')
    assert read_log(log)[-2:] == full_off((0, 1))


@pytest.fixture
def sim_graph(hand):
    """Run the simulator (lockstep, Robot A) and a learner node in this process."""
    from btac_ros.ros.learner_node import LearnerNode
    from btac_ros.robots.models import model
    kids, person = hand
    m = model('a')
    kids.start('simulator', node_argv('simulator_node', robot='a'))
    cfg = LearnerConfig(joints=m.joint_names, positions=m.servo.positions,
                        joint_low=m.servo.low, joint_high=m.servo.high, stale_timeout=30.0)
    node = LearnerNode(person.g.node('learner', use_sim_time=True), cfg)
    wait_for(lambda: node.pub_cmd.get_subscription_count() and
             person.pub.get_subscription_count() and node.relax_clients[1].service_is_ready(),
             30, lambda: (node._on_watch(), person.g.spin()), 'the simulator')
    person.learner = node
    yield kids, person
    node.close()


def step_until(person, cond, what, timeout=30.0):
    wait_for(cond, timeout, lambda: (person.learner._on_watch(), person.g.spin()), what)


def test_simulator_estop_relax_pause_and_intervention(sim_graph):
    kids, person = sim_graph
    loop = person.learner.loop
    step_until(person, lambda: loop.ctl.step_count >= 20, 'steps')
    person.send(B)
    step_until(person, lambda: loop.estopped, 'the e-stop')
    stopped_at = len(person.commands)
    person.g.spin_for(0.5)
    assert len(person.commands) <= stopped_at + 1              # at most one already under way
    step_until(person, lambda: 'relaxed: the motors are limp' in kids.log('simulator'),
               'the simulator relaxed')
    person.send()
    person.send(START)
    steps = loop.ctl.step_count
    step_until(person, lambda: loop.ctl.step_count > steps + 10, 'steps after the resume')
    person.send(BACK)                                          # pause: acting only
    step_until(person, lambda: not loop.ctl.learning, 'the pause')
    theta = loop.ctl.agent.state_dict()['theta'].copy()
    steps = loop.ctl.step_count
    step_until(person, lambda: loop.ctl.step_count > steps + 10, 'paused steps')
    np.testing.assert_array_equal(theta, loop.ctl.agent.state_dict()['theta'])
    person.send()
    person.send(BACK)
    step_until(person, lambda: loop.ctl.learning, 'learning again')
    person.send(RB)                                            # the person drives
    step_until(person, lambda: loop.person is not None, 'the intervention')
    goal = list(loop.person)
    goal[0] = 7 if goal[0] < 4 else 0
    press = 1.0 if goal[0] > loop.person[0] else -1.0
    for _ in range(abs(goal[0] - loop.person[0])):
        person.send(RB, target=press)
        person.send(RB)
    step_until(person, lambda: loop.person == goal, 'the d-pad presses')
    angles = np.linspace(-0.5, 0.5, 8)
    step_until(person, lambda: person.commands and person.commands[-1][1][0] ==
               pytest.approx(angles[goal[0]]), 'the commanded target')
    step_until(person, lambda: loop.counters['human_steps'] >= 20, 'human steps')
    person.send()
    step_until(person, lambda: loop.person is None, 'the intervention over')
    summary = person.learner.loop.summary()
    assert summary['counters']['human_steps'] >= 20 and summary['counters']['estops'] == 1


@pytest.fixture
def fake_driver(hand):
    """Run a learner node in this process; the test plays the robot (lockstep)."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    from btac_ros.control.lockstep import WHEEL_JOINT
    from btac_ros.ros.learner_node import LearnerNode
    from btac_ros.ros.qos import RELIABLE_QOS
    kids, person = hand
    node = LearnerNode(person.g.node('learner'), LearnerConfig(stale_timeout=30.0,
                                                               resend_timeout=30.0))
    robot = person.g.node('robot')
    pub = robot.create_publisher(JointState, c.JOINT_STATES.name, RELIABLE_QOS)
    rewards = []
    robot.create_subscription(Float64, c.REWARD.absolute().lstrip('/'),
                              lambda m: rewards.append(m.data), RELIABLE_QOS)
    person.g.wait_matched(pub, node.sub_js, node.pub_cmd, person.pub)

    def observe(k, count):
        n = len(person.commands)
        msg = JointState(name=['joint1', 'joint2', WHEEL_JOINT], position=[0.0, 0.0,
                                                                            float(count)])
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 200_000_000, 10**9)
        pub.publish(msg)
        wait_for(lambda: len(person.commands) > n, 10,
                 lambda: (node._on_watch(), person.g.spin()), f'the command of step {k}')

    yield node, person, observe, rewards
    node.close()


def test_carry_back_gives_no_reward_jump(fake_driver):
    node, person, observe, rewards = fake_driver
    for k, count in enumerate((0, 4, 8, 12)):
        observe(k, count)
    person.send(X)                                             # picked up
    wait_for(lambda: node.loop.carrying, 5, person.g.spin, 'carrying')
    observe(4, -300)                                           # dragged back: the wheel turns
    observe(5, -700)
    person.send()
    person.send(X)                                             # put down
    wait_for(lambda: not node.loop.carrying, 5, person.g.spin, 'put down')
    observe(6, -700)
    observe(7, -695)
    wait_for(lambda: len(rewards) >= 4, 5, person.g.spin, 'rewards')
    assert rewards == [4.0, 4.0, 4.0, 5.0]                     # no -128 among them
    assert node.loop.ctl.distance_m == pytest.approx(17 * node.loop.ctl.progress.metres_per_unit)
    assert node.loop.summary()['counters']['carry_backs'] == 1


def test_a_demonstration_teaches_robot_a(capsys):
    """200 demonstrated gait steps, then 500 alone, against 700 alone: the same seeds."""
    rows = []
    for seed in range(3):
        shown = demonstrated_life('a', seed, 200, 700)
        alone = demonstrated_life('a', seed, 0, 700)
        rows.append((shown[-1] - shown[-501], alone[-1] - alone[-501]))
    print('last 500 steps, pulses (demonstrated, alone):', rows)
    assert all(shown > alone for shown, alone in rows), rows
