"""Simulator node through real topics: lockstep advance, idempotent commands, reset."""
import numpy as np
import pytest

from btac_ros.control.simulator_config import SimulatorConfig
from btac_ros.control.lockstep import make_tag, WHEEL_JOINT
from btac_ros.control import contract as c
from ros_helpers import fresh_domain, InProcess, wait_for

pytestmark = pytest.mark.timeout(60)


@pytest.fixture
def graph():
    from diagnostic_msgs.msg import DiagnosticArray
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray, Int32, MultiArrayDimension
    from std_srvs.srv import Trigger
    from btac_ros.ros.qos import RELIABLE_QOS
    from btac_ros.ros.simulator_node import SimulatorNode
    g = InProcess(fresh_domain())
    try:
        probe = g.node('probe')
        g.js, g.enc, g.clock = [], [], []
        subs = [probe.create_subscription(JointState, c.JOINT_STATES.name, g.js.append,
                                          RELIABLE_QOS),
                probe.create_subscription(Int32, c.WHEEL_ENCODER.name, g.enc.append, RELIABLE_QOS),
                probe.create_subscription(Clock, c.CLOCK.name, g.clock.append, RELIABLE_QOS)]
        g.diags = []
        probe.create_subscription(DiagnosticArray, c.DIAGNOSTICS.name, g.diags.append, 10)
        g.pub = probe.create_publisher(Float64MultiArray, c.COMMANDS.name,
                                       RELIABLE_QOS)
        g.reset = probe.create_client(Trigger, c.RESET.on(c.SIMULATOR_NODE))
        g.Trigger = Trigger
        g.sim = SimulatorNode(g.node('simulator'), SimulatorConfig(idle_republish=30.0))
        g.wait_matched(g.pub, *subs, g.sim.pub_js, g.sim.pub_enc, g.sim.pub_clock,
                       g.sim.sub_cmd)

        def command(data, stamp=None):
            msg = Float64MultiArray(data=list(data))
            if stamp is not None:
                msg.layout.dim = [MultiArrayDimension(label=make_tag(stamp), size=2, stride=2)]
            g.pub.publish(msg)
        g.command = command
        yield g
    finally:
        g.close()
        g.sim.close()


def stamp(msg):
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def next_obs(g, n):
    wait_for(lambda: len(g.js) > n and len(g.enc) > n, 10, g.spin, 'an observation')
    return g.js[-1], g.enc[-1]


def wait_stamp(g, ns, copies=1):
    """Wait until ``copies`` joint states stamped ``ns`` arrived; return the last one."""
    wait_for(lambda: sum(stamp(m) == ns for m in g.js) >= copies, 10, g.spin, f'stamp {ns}')
    g.spin_for(0.05)
    return g.js[-1]


def test_lockstep_commands_advance_exactly_once(graph):
    g = graph
    g.sim._publish()  # the initial observation (in case it went before the probe matched)
    js = wait_stamp(g, 0)
    # Lockstep: the encoder count of the same instant rides in the stamped joint state.
    assert list(js.name) == ['joint1', 'joint2', WHEEL_JOINT]
    assert js.position[-1] == g.sim.sim.encoder_count() == g.enc[-1].data
    g.command([0.5, -0.5], stamp=0)
    wait_stamp(g, 200_000_000)
    assert g.clock[-1].clock.nanosec == 200_000_000
    # The same command again (a re-send): ignored, the latest observation re-published.
    g.command([0.5, -0.5], stamp=0)
    js = wait_stamp(g, 200_000_000, copies=2)
    assert stamp(js) == 200_000_000 and g.sim.counters['ignored_commands'] == 1
    assert g.sim.steps == 1 and js.position[-1] == g.sim.sim.encoder_count()
    # An untagged command (another publisher) advances.
    g.command([0.0, 0.0])
    js = wait_stamp(g, 400_000_000)
    assert g.sim.steps == 2
    assert np.all(np.isfinite(js.position))


def test_bad_commands_are_counted_and_skipped(graph):
    g = graph
    for data, counter, n in [([0.1], 'wrong_length', 1), ([0.1, 0.2, 0.3], 'wrong_length', 2),
                             ([float('nan'), 0.0], 'non_finite', 1),
                             ([2.0, 0.0], 'out_of_limits', 1)]:
        g.command(data)
        wait_for(lambda: g.sim.counters[counter] == n, 10, g.spin, counter)
    g.spin_for(0.1)
    assert g.sim.steps == 0 and g.sim.sim.sim_time == 0.0
    g.sim.diagnostics.publish()

    def values():
        return {kv.key: kv.value for kv in g.diags[-1].status[0].values} if g.diags else {}
    wait_for(lambda: values().get('out_of_limits') == '1', 5, g.spin, c.DIAGNOSTICS.name)
    assert values()['wrong_length'] == '2' and values()['non_finite'] == '1'
    assert any(d.status[0].level == b'\x01' for d in g.diags)  # WARN


def test_reset_service_restarts_time_and_encoder(graph):
    g = graph
    for k in range(3):
        g.command([0.5, 0.5] if k % 2 else [-0.5, -0.5])
        wait_stamp(g, (k + 1) * 200_000_000)
    n = len(g.js)
    response = g.call(g.reset, g.Trigger.Request())
    assert response.success
    js, enc = next_obs(g, n)
    assert stamp(js) == 0 and enc.data == 0 and g.sim.counters['resets'] == 1


def test_eight_joint_robot_follows_n():
    """Robot C: 8 joint names published, 8-value commands advance, 2 values are skipped."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from btac_ros.ros.qos import RELIABLE_QOS
    from btac_ros.ros.simulator_node import SimulatorNode
    g = InProcess(fresh_domain())
    sim = None
    try:
        probe = g.node('probe')
        js = []
        sub = probe.create_subscription(JointState, c.JOINT_STATES.name, js.append, RELIABLE_QOS)
        pub = probe.create_publisher(Float64MultiArray, c.COMMANDS.name,
                                     RELIABLE_QOS)
        sim = SimulatorNode(g.node('simulator'), SimulatorConfig(robot='c',
                                                                 idle_republish=30.0))
        g.wait_matched(sub, pub, sim.pub_js, sim.sub_cmd)
        low, high = sim.low, sim.high
        assert len(sim.sim.joint_names) == 8
        pub.publish(Float64MultiArray(data=[0.0, 0.0]))
        wait_for(lambda: sim.counters['wrong_length'] == 1, 10, g.spin, 'wrong_length')
        pub.publish(Float64MultiArray(data=[(lo + hi) / 2 for lo, hi in zip(low, high)]))
        wait_for(lambda: sim.steps == 1 and js, 10, g.spin, 'one step')
        wait_for(lambda: stamp(js[-1]) == 200_000_000, 10, g.spin, 'the stamp of step 1')
        assert list(js[-1].name) == [*sim.sim.joint_names, WHEEL_JOINT]
        assert len(js[-1].position) == 9
    finally:
        g.close()
        if sim is not None:
            sim.close()


def test_an_out_of_distribution_variant_reaches_the_simulated_robot():
    from btac_ros.ros.simulator_node import SimulatorNode
    g = InProcess(fresh_domain())
    sim = None
    try:
        sim = SimulatorNode(g.node('simulator'), SimulatorConfig(variant=1000, variant_scale=2.0,
                                                                 idle_republish=30.0))
        variant = sim.sim.variant
        assert (variant.seed, variant.scale) == (1000, 2.0)
    finally:
        g.close()
        if sim is not None:
            sim.close()
