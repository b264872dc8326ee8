"""Clocking: one step per period from any time events; observations never from the future."""
import pytest

from btac_ros.control.clocking import PeriodClock, SampleHold, seconds_to_ns, SimClock

P = 200_000_000  # 0.2 s


def test_each_period_is_due_until_done_and_never_twice():
    c = PeriodClock(0.2)
    assert c.period_ns == P
    assert c.due(0) == 0
    assert c.due(P // 2) == 0  # not done yet (no data): still due
    c.done(0)
    assert c.due(P - 1) is None
    # Many ticks within one period: one step.
    steps = 0
    for t in range(P, 2 * P, 20_000_000):
        k = c.due(t)
        if k is not None:
            c.done(k)
            steps += 1
    assert steps == 1 and c.last == 1 and c.missed == 0


def test_late_events_step_the_current_period_and_count_the_missed():
    c = PeriodClock(0.2)
    c.done(c.due(0))
    k = c.due(3 * P + 5)  # time jumped over periods 1 and 2
    assert k == 3
    c.done(k)
    assert c.missed == 2 and c.done_periods == 2


def test_time_going_back_restarts_the_count():
    c = PeriodClock(0.2)
    c.done(c.due(5 * P))
    assert c.due(0) == 0 and c.restarts == 1
    c.done(0)
    assert c.due(P) == 1 and c.missed == 0


def test_a_simulated_gated_clock_is_answered_in_every_period():
    """Sim time stops at each boundary until the step: every period is stepped once."""
    c = PeriodClock(0.2)
    stepped = []
    t = 0
    while len(stepped) < 50:
        k = c.due(t)
        if k is not None:
            c.done(k)
            stepped.append(k)
        t += 20_000_000
    assert stepped == list(range(50))


def test_period_must_be_positive():
    with pytest.raises(ValueError):
        PeriodClock(0.0)
    assert seconds_to_ns(0.02) == 20_000_000


def test_sample_is_the_newest_observation_not_after_the_step_time():
    h = SampleHold()
    assert h.sample(10) is None
    h.joint_state(100, 'a100')
    assert h.sample(100) is None  # no encoder reading yet
    h.encoder(7)
    h.joint_state(200, 'a200')
    h.encoder(9)
    h.joint_state(300, 'a300')  # from the future of t = 250
    assert h.sample(250) == (200, 'a200', 9, 50)
    assert h.sample(99) is None
    # The encoder reading tagged after the chosen joint state is never taken with it.
    h.encoder(11)
    assert h.sample(250) == (200, 'a200', 9, 50)
    assert h.sample(300) == (300, 'a300', 11, 0)


def test_sample_never_returns_a_stamp_after_the_step_time():
    import numpy as np
    rng = np.random.default_rng(0)
    h = SampleHold()
    stamp = 0
    for _ in range(500):
        stamp += int(rng.integers(1, 50))
        h.joint_state(stamp, stamp)
        h.encoder(stamp)
        t = stamp - int(rng.integers(0, 100))
        obs = h.sample(t)
        if obs is not None:
            assert obs[0] <= t and obs[3] == t - obs[0] >= 0 and obs[2] <= obs[0]


def test_duplicates_and_time_backwards():
    h = SampleHold()
    assert h.joint_state(100, 'x') == h.NEW
    assert h.joint_state(100, 'x') == h.DUPLICATE
    h.encoder(1)
    assert h.joint_state(0, 'y') == h.BACKWARDS  # reset: the old data is dropped
    assert h.sample(150) is None
    h.encoder(0)
    assert h.sample(150) == (0, 'y', 0, 150)
    assert h.newest_stamp == 0


def test_sim_clock_takes_the_newest_hint_and_only_clock_resets():
    s = SimClock()
    assert s.clock(5 * P) == 5 * P
    assert s.stamp(5 * P + 20) == 5 * P + 20  # a sensor stamp ahead of a late /clock
    assert s.clock(5 * P + 10) == 5 * P + 20  # the late /clock does not move time back
    assert s.stamp(P) == 5 * P + 20  # a lagging sensor stream never resets the time
    assert s.clock(6 * P) == 6 * P and s.resets == 0
    assert s.clock(0) == 0 and s.resets == 1  # /clock went back: the simulator was reset
