"""Bad input through real topics: the learner counts, logs (throttled) and skips it.

The learner node runs in this process, and this test plays the simulator on its topics.
"""
import numpy as np
import pytest

from btac_ros.control.learner_config import LearnerConfig
from btac_ros.control import contract as c
from ros_helpers import fresh_domain, InProcess, wait_for

pytestmark = pytest.mark.timeout(60)


@pytest.fixture
def graph():
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray, Int32
    from btac_ros.ros.learner_node import LearnerNode
    from btac_ros.ros.qos import RELIABLE_QOS
    g = InProcess(fresh_domain())
    try:
        learner = LearnerNode(g.node('learner'), LearnerConfig(stale_timeout=30.0,
                                                               resend_timeout=30.0))
        sim = g.node('fake_sim')
        g.learner = learner
        g.commands, g.diags = [], []
        g.pub_js = sim.create_publisher(JointState, c.JOINT_STATES.name, RELIABLE_QOS)
        g.pub_enc = sim.create_publisher(Int32, c.WHEEL_ENCODER.name, RELIABLE_QOS)
        sub_cmd = sim.create_subscription(Float64MultiArray,
                                          c.COMMANDS.name,
                                          g.commands.append, RELIABLE_QOS)
        sim.create_subscription(DiagnosticArray, c.DIAGNOSTICS.name, g.diags.append, 10)
        g.JointState, g.Int32 = JointState, Int32
        g.wait_matched(g.pub_js, g.pub_enc, sub_cmd, learner.sub_js, learner.sub_enc,
                       learner.pub_cmd)
        yield g
    finally:
        g.close()


def send(g, stamp_s, names=('joint1', 'joint2'), positions=(0.0, 0.0), count=None):
    msg = g.JointState()
    ns = round(stamp_s * 1e9)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    msg.name, msg.position = list(names), list(positions)
    g.pub_js.publish(msg)
    if count is not None:
        g.pub_enc.publish(g.Int32(data=count))


def step(g, stamp_s, count, **kw):
    """Publish one good observation and wait for the learner's command answering it."""
    n = len(g.commands)
    send(g, stamp_s, count=count, **kw)
    wait_for(lambda: len(g.commands) > n, 10, g.spin, f'command for t={stamp_s}')
    assert g.commands[-1].layout.dim[0].label == f'lockstep:{round(stamp_s * 1e9)}'
    return g.commands[-1]


def settle(g, seconds=0.3):
    g.spin_for(seconds)


def test_bad_input_is_counted_and_skipped(graph):
    g = graph
    counters = g.learner.loop.counters
    cfg = g.learner.cfg
    step(g, 0.0, 0)
    step(g, 0.2, 5)
    assert g.learner.loop.ctl.step_count == 1
    bad = [
        (('joint1', 'joint2'), (float('nan'), 0.0), 'non_finite'),
        (('joint1', 'joint2'), (0.0, float('inf')), 'non_finite'),
        (('joint1',), (0.0,), 'missing_joint'),
        (('joint1', 'joint2'), (0.0,), 'wrong_length'),
        ((), (), 'empty_joint_state'),
        (('joint1', 'joint2'), (3.0, 0.0), 'out_of_limits'),
    ]
    for i, (names, positions, _) in enumerate(bad):
        send(g, 0.4 + 0.01 * i, names, positions)
        settle(g, 0.05)  # sensor-data QoS keeps only the last 5 messages
    settle(g)
    for _, _, name in bad:
        assert counters[name] >= 1, name
    assert g.learner.loop.ctl.step_count == 1  # nothing stepped on bad joint states
    # Unknown extra joints: counted, message used.
    step(g, 0.6, 8, names=('wheel', 'joint2', 'joint1'), positions=(9.0, 0.1, -0.1))
    assert counters['unknown_joints'] == 1 and g.learner.loop.ctl.step_count == 2
    # A duplicated joint state does not step again.
    send(g, 0.6, count=8)
    settle(g)
    assert counters['duplicate_joint_states'] >= 1 and g.learner.loop.ctl.step_count == 2
    # An impossible encoder jump: no reward, a fresh transition.
    fresh = g.learner.loop.ctl.fresh_starts
    step(g, 0.8, 8 + 50_000)
    assert counters['encoder_jump'] == 1 and g.learner.loop.ctl.fresh_starts == fresh + 1
    # A 32-bit counter wrapping: the true difference (12 pulses) is the reward.
    step(g, 1.0, 2**31 - 5)  # one more jump (re-base near the top of the range)
    steps = g.learner.loop.ctl.step_count
    step(g, 1.2, -2**31 + 7)
    assert g.learner.loop.ctl.step_count == steps + 1
    assert g.learner.loop.ctl.distance_units == 5 + 3 + 12
    # Time going backwards (simulator reset): counted, fresh transition.
    fresh = g.learner.loop.ctl.fresh_starts
    step(g, 0.0, 0)
    assert counters['time_backwards'] == 1 and g.learner.loop.ctl.fresh_starts == fresh + 1
    # Every command stayed inside the limits; every parameter is finite.
    data = np.array([c.data for c in g.commands])
    assert np.all(data >= np.array(cfg.joint_low)) and np.all(data <= np.array(cfg.joint_high))
    assert g.learner.loop.ctl.parameters_finite()
    # /diagnostics shows the counters (WARN, as bad input arrived in the last period).
    g.learner.diagnostics.publish()

    def values():
        return {kv.key: kv.value for kv in g.diags[-1].status[0].values} if g.diags else {}
    wait_for(lambda: values().get('time_backwards') == '1', 5, g.spin, 'the latest counters')
    assert any(d.status[0].level == b'\x01' for d in g.diags)  # WARN
    values = values()
    assert values['non_finite'] == '2' and values['encoder_jump'] == '2'
    assert values['time_backwards'] == '1'
