"""Diagnostics: counters, the Status every node reports, and its DiagnosticArray."""
from diagnostic_msgs.msg import DiagnosticStatus
import pytest

from btac_ros.control.status import Counters, Status
from btac_ros.ros.diagnostics import diagnostic_array


def test_counters_report_growth_once():
    c = Counters(['a', 'b'])
    assert not c.take_new()
    c.add('a')
    c.add('b', 2)
    assert c == {'a': 1, 'b': 2}
    assert c.take_new() and not c.take_new()


def test_diagnostic_array_carries_level_message_and_values():
    from builtin_interfaces.msg import Time
    msg = diagnostic_array(Time(sec=3), 'learner: /learner',
                           Status('STALE', 'sensors stale', {'step': 7, 'state': 'STALE'}))
    (status,) = msg.status
    assert status.level == DiagnosticStatus.STALE and status.message == 'sensors stale'
    assert {kv.key: kv.value for kv in status.values} == {'step': '7', 'state': 'STALE'}
    assert msg.header.stamp.sec == 3 and status.name == 'learner: /learner'


def test_a_status_level_must_be_a_diagnostic_level():
    with pytest.raises(ValueError, match='level must be one of'):
        Status('FINE', 'all good', {})
