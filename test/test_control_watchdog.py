"""Sensor watchdog: WAITING until both streams, STALE past the timeout, edges reported."""
import pytest

from btac_ros.control.watchdog import OK, STALE, WAITING, Watchdog
from btac_ros.control import contract as c


def test_state_machine():
    w = Watchdog(timeout=1.0)
    assert w.check(0.0) == (WAITING, False)
    w.feed(c.JOINT_STATES.name, 0.0)
    assert w.check(0.5) == (WAITING, False)
    w.feed(c.WHEEL_ENCODER.name, 0.6)
    assert w.check(0.7) == (OK, True)
    assert w.check(0.9) == (OK, False)
    assert w.check(1.05) == (STALE, True)  # joint_states 1.05 s old
    assert w.stale_streams(1.05) == [c.JOINT_STATES.name]
    assert w.check(1.2) == (STALE, False)
    w.feed(c.JOINT_STATES.name, 1.3)
    w.feed(c.WHEEL_ENCODER.name, 1.3)
    assert w.check(1.4) == (OK, True)
    assert w.stale_events == 1


def test_timeout_must_be_positive():
    with pytest.raises(ValueError):
        Watchdog(0.0)
