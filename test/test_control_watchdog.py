"""Sensor watchdog: WAITING until both streams, STALE past the timeout, edges reported."""
import pytest

from btac_ros.control.watchdog import OK, STALE, WAITING, Watchdog


def test_state_machine():
    w = Watchdog(timeout=1.0)
    assert w.check(0.0) == (WAITING, False)
    w.feed('joint_states', 0.0)
    assert w.check(0.5) == (WAITING, False)
    w.feed('wheel_encoder', 0.6)
    assert w.check(0.7) == (OK, True)
    assert w.check(0.9) == (OK, False)
    assert w.check(1.05) == (STALE, True)  # joint_states 1.05 s old
    assert w.stale_streams(1.05) == ['joint_states']
    assert w.check(1.2) == (STALE, False)
    w.feed('joint_states', 1.3)
    w.feed('wheel_encoder', 1.3)
    assert w.check(1.4) == (OK, True)
    assert w.stale_events == 1


def test_timeout_must_be_positive():
    with pytest.raises(ValueError):
        Watchdog(0.0)
