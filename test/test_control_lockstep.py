"""Lockstep protocol: idempotent advance at the simulator, pairing at the learner."""
import pytest

from btac_ros.control.lockstep import (CommandGate, make_tag, ObservationPairer, parse_tag,
                                       split_wheel_count, stamp_ns, WHEEL_JOINT)


def test_tags_round_trip_and_untagged():
    assert parse_tag(make_tag(1_200_000_000)) == 1_200_000_000
    assert parse_tag('joints') is None
    assert parse_tag('lockstep:x') is None
    assert stamp_ns(3, 5) == 3_000_000_005


def test_gate_advances_once_per_observation():
    gate = CommandGate()
    gate.published(0)
    assert gate.decide(0) == gate.ADVANCE
    assert gate.decide(0) == gate.IGNORE  # re-sent or duplicated command
    gate.published(200)
    assert gate.decide(0) == gate.IGNORE  # late copy of an old command
    assert gate.decide(200) == gate.ADVANCE
    assert gate.ignored == 2
    assert gate.decide(None) == gate.ADVANCE  # untagged (another publisher): always


def test_simulated_lossy_exchange_never_advances_twice():
    """Drop observations and duplicate commands at random: one advance per answered stamp."""
    import numpy as np
    rng = np.random.default_rng(1)
    gate, pairer = CommandGate(), ObservationPairer()
    sim_t, advances, answered = 0, 0, []
    gate.published(sim_t)
    pending = [('js', sim_t), ('enc', sim_t)]
    last_tag = None
    for _ in range(2000):
        for kind, t in pending:
            if rng.random() < 0.1:
                continue  # lost
            if kind == 'js':
                pairer.on_joint_state(t, None)
            else:
                pairer.on_encoder(t)
        pending = []
        obs = pairer.pop()
        if obs is not None:
            last_tag = obs[0]
            answered.append(obs[0])
            assert obs[2] == obs[0]  # the encoder reading belongs to the joint state
        elif last_tag is None:
            pending = [('js', sim_t), ('enc', sim_t)]  # idle re-publication
            continue
        copies = 2 if rng.random() < 0.2 else 1  # the command re-sent or duplicated
        for _ in range(copies):
            if rng.random() < 0.1:
                continue  # command lost: the learner re-sends after its timeout
            if gate.decide(last_tag) == gate.ADVANCE:
                sim_t += 200
                advances += 1
                gate.published(sim_t)
            pending = [('js', sim_t), ('enc', sim_t)]
    assert advances > 1000
    assert answered == sorted(set(answered))  # each simulator step answered once, in order
    assert advances >= len(answered) - 1


def test_pairer_needs_encoder_after_the_new_joint_state():
    p = ObservationPairer()
    assert p.on_joint_state(0, 'a0') == p.NEW
    assert p.pop() is None
    p.on_encoder(10)
    assert p.pop() == (0, 'a0', 10, False)
    # A late encoder copy before the next joint state is not paired with it.
    p.on_encoder(10)
    assert p.on_joint_state(200, 'a1') == p.NEW
    assert p.pop() is None
    p.on_encoder(13)
    assert p.pop() == (200, 'a1', 13, False)


def test_pairer_duplicates_and_time_backwards():
    p = ObservationPairer()
    p.on_joint_state(400, 'x')
    p.on_encoder(1)
    p.pop()
    assert p.on_joint_state(400, 'x') == p.DUPLICATE
    assert p.on_joint_state(0, 'y') == p.BACKWARDS
    assert p.on_joint_state(0, 'y') == p.DUPLICATE
    p.on_encoder(0)
    assert p.pop() == (0, 'y', 0, True)
    assert (p.duplicates, p.backwards) == (2, 1)


def test_a_count_in_the_joint_state_survives_reordered_encoder_messages():
    """The order seen between two hosts: obs k's joint state, then a late encoder copy of k-1."""
    for carried in (True, False):
        p = ObservationPairer()
        p.on_joint_state(0, 'a0', -111 if carried else None)
        p.on_encoder(-111)
        assert p.pop() == (0, 'a0', -111, False)
        p.on_joint_state(200, 'a1', -151 if carried else None)
        p.on_encoder(-111)  # a re-publication of observation 0, handed over late
        got = p.pop()
        p.on_encoder(-151)
        # Carried in the stamped message, the count is observation 1's; paired with the
        # next Int32 message (a peer without WHEEL_JOINT), it is the late copy's.
        assert got == (200, 'a1', -151 if carried else -111, False)


def test_split_wheel_count_takes_the_count_out_of_the_joint_state():
    assert split_wheel_count(['j1', WHEEL_JOINT, 'j2'], [0.1, -151.0, 0.2]) == \
        (['j1', 'j2'], [0.1, 0.2], -151)
    assert split_wheel_count(['j1'], [0.1]) == (['j1'], [0.1], None)
    assert split_wheel_count(['j1', WHEEL_JOINT], [0.1]) == (['j1', WHEEL_JOINT], [0.1], None)
    for bad in (1.5, float('nan'), float('inf')):
        with pytest.raises(ValueError, match=WHEEL_JOINT):
            split_wheel_count([WHEEL_JOINT], [bad])


def test_peer_check_refuses_a_free_running_driver_and_never_the_simulator():
    from btac_ros.control.lockstep import PeerCheck
    period = 200_000_000
    driver = PeerCheck(period)
    results = [driver.observation(k * 20_000_000, False) for k in range(3)]
    assert results[:2] == [None, None] and 'a driver needs mode: realtime' in results[2]
    assert 'every 0.020 s' in results[2]
    simulator = PeerCheck(period)
    assert all(simulator.observation(k * 20_000_000, k == 0) is None for k in range(50))
    # A lockstep peer without the count (one period per step), restarts and duplicates.
    peer = PeerCheck(period)
    stamps = [0, period, 2 * period, 0, period, period + 1, 3 * period]
    assert [peer.observation(s, False) for s in stamps[:5]] == [None] * 5
    assert peer.observation(stamps[5], False) is None  # one close gap is not two
    assert peer.observation(stamps[6], False) is None
