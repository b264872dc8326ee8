"""/diagnostics for every node: one small helper, since diagnostic_updater has no PyPI wheel.

:class:`DiagnosticsPublisher` publishes the node's :class:`btac_ros.control.status.Status`
once a second on the wall clock (lockstep sim time may stand still) and whenever the node
asks (:meth:`DiagnosticsPublisher.publish`, e.g. on a change of state).
"""
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from btac_ros.control import contract
from btac_ros.ros.qos import DEFAULT_QOS

LEVELS = {'OK': DiagnosticStatus.OK, 'WARN': DiagnosticStatus.WARN,
          'ERROR': DiagnosticStatus.ERROR, 'STALE': DiagnosticStatus.STALE}


def diagnostic_array(stamp, name, status):
    """Return a DiagnosticArray with one DiagnosticStatus of ``status`` (a control Status)."""
    msg = DiagnosticStatus(level=LEVELS[status.level], name=name, message=status.message,
                           hardware_id='btac_ros')
    msg.values = [KeyValue(key=str(k), value=str(v)) for k, v in status.values.items()]
    array = DiagnosticArray()
    array.header.stamp = stamp
    array.status = [msg]
    return array


class DiagnosticsPublisher:
    """Publish ``status()`` of a node named ``name`` on /diagnostics every ``period`` s."""

    def __init__(self, node, name, status, period=1.0):
        from rclpy.clock import Clock, ClockType
        self.node = node
        self.name = f'{name}: {node.get_fully_qualified_name()}'
        self.status = status
        self.pub = node.create_publisher(DiagnosticArray, contract.DIAGNOSTICS.name,
                                         DEFAULT_QOS)
        self.timer = node.create_timer(period, self.publish,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def publish(self):
        """Publish the node's status now."""
        self.pub.publish(diagnostic_array(self.node.get_clock().now().to_msg(), self.name,
                                          self.status()))
