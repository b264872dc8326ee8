"""servo_driver as a managed node: each lifecycle transition does what ros2_control's do.

A Feetech bus on a pty (in-process :class:`FakeBus`); the driver starts with
``autostart:=false`` and a test client drives ``~/change_state`` and reads ``~/get_state``.
"""
import signal

import pytest

from btac_ros.control import contract as c
from btac_ros.drivers.vendors import protocol
from btac_ros.drivers.fake_bus import FakeBus, FakeServo
from ros_helpers import child_env, Children, fresh_domain, node_argv, wait_for
from test_servo_driver_node import Probe

pytest.importorskip('scservo_sdk', reason="pip install '.[servos]'")
pytestmark = pytest.mark.timeout(120)


class Lifecycle:
    """A client of the driver's lifecycle services."""

    def __init__(self, probe):
        from lifecycle_msgs.srv import ChangeState, GetState
        node = probe.g.nodes[0]
        self.probe = probe
        self.get = node.create_client(GetState, f'/{c.SERVO_DRIVER_NODE}/get_state')
        self.change = node.create_client(ChangeState, f'/{c.SERVO_DRIVER_NODE}/change_state')
        self.GetState, self.ChangeState = GetState, ChangeState
        wait_for(lambda: self.get.service_is_ready() and self.change.service_is_ready(), 20,
                 probe.g.spin, 'the lifecycle services')

    def _call(self, client, request):
        future = client.call_async(request)
        wait_for(future.done, 10, self.probe.g.spin, 'a lifecycle answer')
        return future.result()

    def state(self):
        return self._call(self.get, self.GetState.Request()).current_state.label

    def go(self, transition):
        from lifecycle_msgs.msg import Transition
        request = self.ChangeState.Request()
        request.transition = Transition(id=getattr(Transition, f'TRANSITION_{transition}'))
        return self._call(self.change, request).success


@pytest.fixture
def bus_graph(tmp_path):
    domain = fresh_domain()
    kids = Children(child_env(domain, tmp_path), tmp_path)
    probe = Probe(domain)
    servos = {i: FakeServo(protocol('feetech'), 'sts3215', i) for i in (1, 2)}
    for s in servos.values():
        s.set_present(2048)
    with FakeBus(protocol('feetech'), servos, ideal=True) as server:
        yield kids, probe, servos, server
    probe.close()
    kids.close()


def test_each_transition_opens_takes_lets_go_and_closes(bus_graph):
    kids, probe, servos, server = bus_graph
    proc = kids.start('driver', node_argv('servo_driver_node', hardware='feetech',
                                          port=server.path, encoder='none', autostart=False,
                                          on_timeout='relax', command_timeout=0.0))
    life = Lifecycle(probe)
    assert life.state() == 'unconfigured'
    probe.g.spin_for(0.5)
    assert not probe.states and not any(s.torque for s in servos.values())

    assert life.go('CONFIGURE') and life.state() == 'inactive'
    probe.g.spin_for(0.5)                    # the port is open, the servos read, torque off
    assert not probe.states and not any(s.torque for s in servos.values())
    servos[2].set_present(2374)              # moved by hand before activate

    assert life.go('ACTIVATE') and life.state() == 'active'
    assert all(s.torque for s in servos.values())       # goal = present, then torque on
    assert [s.goal for s in servos.values()] == [2048, 2374]
    probe.wait_state([0.0, 0.5], timeout=10)
    probe.send([0.25, -0.5])
    probe.wait_state([326 / 652 * 0.5, -0.5])

    assert life.go('DEACTIVATE') and life.state() == 'inactive'
    wait_for(lambda: not any(s.torque for s in servos.values()), 5, probe.g.spin,
             'torque off (on_timeout relax)')
    count = len(probe.states)
    probe.send([0.0, 0.0])
    probe.g.spin_for(0.5)                    # no publishing, no commands taken
    assert len(probe.states) <= count + 1 and servos[1].goal == 2211

    assert life.go('CLEANUP') and life.state() == 'unconfigured'
    assert life.go('CONFIGURE') and life.go('ACTIVATE') and life.state() == 'active'
    wait_for(lambda: all(s.torque for s in servos.values()), 5, probe.g.spin, 'torque on')
    assert life.go('ACTIVE_SHUTDOWN')
    assert life.state() == 'finalized'
    wait_for(lambda: not any(s.torque for s in servos.values()), 5, probe.g.spin,
             'torque off at shutdown')
    proc.send_signal(signal.SIGINT)
    assert proc.wait(20) == 0, kids.log('driver')


def test_a_failed_configure_stays_unconfigured_and_says_why(bus_graph, tmp_path):
    kids, probe, servos, server = bus_graph
    kids.start('driver', node_argv('servo_driver_node', hardware='feetech',
                                   port=str(tmp_path / 'no_such_port'), encoder='none',
                                   autostart=False))
    life = Lifecycle(probe)
    assert not life.go('CONFIGURE') and life.state() == 'unconfigured'
    wait_for(lambda: 'configure failed' in kids.log('driver'), 5, probe.g.spin, 'the log')
    assert 'no_such_port' in kids.log('driver')
