"""Serial-bus servos in the driver: calibration, safe start and stop, holds, silent servos."""
import math

import pytest

from btac_ros.control.driver_config import ServoDriverConfig
from btac_ros.drivers import dynamixel as dx
from btac_ros.drivers import feetech as ft
from btac_ros.drivers.vendors import protocol
from btac_ros.drivers.fake_bus import FakeBus, FakeServo
from btac_ros.drivers.hardware import open_servo_bus, StartupError

pytest.importorskip('scservo_sdk', reason="pip install '.[servos]'")
pytest.importorskip('dynamixel_sdk', reason="pip install '.[servos]'")
from btac_ros.drivers.bus_servos import BusServos  # noqa: E402

pytestmark = pytest.mark.timeout(60)
VENDORS = {'feetech': 'sts3215', 'dynamixel': 'xl330-m288'}
# Joint 1 forwards (1000 ticks at -0.5 rad, 3000 at 0.5), joint 2 reversed.
CAL = {'ticks_low': (1000, 3000), 'ticks_high': (3000, 1000)}


@pytest.fixture(params=list(VENDORS))
def rig(request):
    """Yield an ideal bus of two servos at 1500 and 2500 ticks, its config and the SDK side."""
    vendor = request.param
    servos = {i: FakeServo(protocol(vendor), VENDORS[vendor], i) for i in (1, 2)}
    servos[1].set_present(1500)
    servos[2].set_present(2500)
    server = FakeBus(protocol(vendor), servos, ideal=True)
    cfg = ServoDriverConfig(hardware=vendor, port=server.path, ids=(1, 2),
                            models=(VENDORS[vendor],), encoder='none', retries=1,
                            command_timeout=1.0, on_timeout='relax', **CAL)
    bus = open_servo_bus(cfg)
    yield server, cfg, bus
    bus.close()
    server.close()


def flush(bus):
    """Wait until the bus has handled every packet sent (a ping answers after them)."""
    assert bus.ping(1) is not None


def start(rig):
    server, cfg, bus = rig
    servos = BusServos(cfg, bus, 0.0)
    servos.start(0.0)
    return servos


def test_start_writes_the_present_positions_as_goals_before_torque_on(rig):
    server, cfg, bus = rig
    seen = []
    real = bus.set_torque

    def set_torque(ids, on):
        flush(bus)  # what was sent before torque on has been handled
        seen.append((on, [server.servos[i].goal for i in ids],
                     [server.servos[i].torque for i in ids]))
        return real(ids, on)

    bus.set_torque = set_torque
    servos = BusServos(cfg, bus, 0.0)          # configure: read only, nothing written
    flush(bus)
    assert seen == [] and not any(s.torque for s in server.servos.values())
    server.servos[2].set_present(2600)         # moved by hand before activate
    servos.start(0.0)
    flush(bus)
    assert seen == [(True, [1500, 2600], [False, False])]  # goals = present, torque still off
    assert all(s.torque for s in server.servos.values())
    # Measured through the calibration, both ways: 1500 ticks is -0.25 rad on joint 1; on the
    # reversed joint 2, 2500 ticks is -0.25 rad too.
    assert servos.angles == pytest.approx([-0.25, -0.25])
    assert servos.goals == {1: 1500, 2: 2600}


def test_commands_go_through_the_calibration_both_ways_in_one_sync_write(rig):
    server, _, bus = rig
    servos = start(rig)
    flush(bus)
    writes = server.packets.get(server.protocol.SYNC_WRITE, 0)
    assert servos.command([0.5, 0.25], 1.0) is None
    flush(bus)
    assert server.packets[server.protocol.SYNC_WRITE] == writes + 1
    assert [server.servos[i].goal for i in (1, 2)] == [3000, 1500]
    positions, velocities, efforts = servos.read()
    assert positions == pytest.approx([0.5, 0.25]) and len(velocities) == len(efforts) == 2
    assert servos.command([2.0, -2.0], 2.0) == 'clamped'
    flush(bus)
    assert [server.servos[i].goal for i in (1, 2)] == [3000, 3000]


def test_speed_and_load_become_rad_per_s_and_newton_metres_with_the_servo_direction(rig):
    server, _, bus = rig
    servos = start(rig)
    m = bus.models[1]
    server.ideal = False
    server.servos[1].set_present(2000, 100, 50)
    server.servos[2].set_present(2000, 100, 50)
    _, velocities, efforts = servos.read()
    per_tick = 1.0 / 2000                         # rad per tick on both joints
    expected = 100 * m.speed_unit * m.ticks_per_turn / (2 * math.pi) * per_tick
    assert velocities == pytest.approx([expected, -expected])
    assert efforts == pytest.approx([50 * m.load_unit * m.stall_torque,
                                     -50 * m.load_unit * m.stall_torque])


@pytest.mark.parametrize('bad', [[math.nan, 0.0], [0.0, math.inf], [0.0], [0.0, 0.0, 0.0]])
def test_bad_commands_write_nothing_and_are_counted(rig, bad):
    server, _, bus = rig
    servos = start(rig)
    flush(bus)
    writes = {i: s.writes for i, s in server.servos.items()}
    problem = servos.command(bad, 1.0)
    flush(bus)
    assert problem in ('non_finite', 'wrong_length') and servos.counters[problem] == 1
    assert {i: s.writes for i, s in server.servos.items()} == writes


def test_a_silent_servo_stops_the_joint_state_until_it_answers(rig):
    server, _, _ = rig
    servos = start(rig)
    server.silent.add(2)
    assert servos.read() is None and servos.silent == [2]
    server.silent.clear()
    assert servos.read() is not None and servos.silent == []


def test_lost_and_corrupted_answers_are_retried(rig):
    server, _, _ = rig
    servos = start(rig)
    server.drop = 1
    assert servos.read() is not None
    server.corrupt = 1
    assert servos.read() is not None


@pytest.mark.parametrize('fault', ['temperature', 'voltage', 'error'])
def test_an_unhealthy_servo_is_held_with_torque_off(rig, fault):
    server, cfg, _ = rig
    servos = start(rig)
    bad = server.servos[2]
    if fault == 'temperature':
        bad.temperature = cfg.max_temperature + 5
    elif fault == 'voltage':
        bad.voltage = cfg.min_voltage - 0.5
    else:
        bad.error = ft.ERR_OVERLOAD if server.protocol.name == 'feetech' else dx.HW_OVERLOAD
    for _ in range(2):            # one servo's health per read, in turn
        servos.read()
    flush(servos.bus)
    assert list(servos.held) == [2] and not bad.torque and server.servos[1].torque
    word = {'temperature': 'temperature', 'voltage': 'voltage', 'error': 'overload'}[fault]
    assert word in servos.held[2]
    goal = bad.goal
    servos.command([0.5, 0.5], 1.0)           # the held servo's goal is no longer written
    flush(servos.bus)
    assert bad.goal == goal and server.servos[1].goal == 3000


def test_timeout_relax_turns_torque_off_and_the_next_command_back_on(rig):
    server, _, _ = rig
    servos = start(rig)
    assert servos.check_timeout(1.5)
    flush(servos.bus)
    assert not any(s.torque for s in server.servos.values())
    servos.command([0.0, 0.0], 2.0)
    flush(servos.bus)
    assert all(s.torque for s in server.servos.values())
    servos.close()
    flush(servos.bus)
    assert not any(s.torque for s in server.servos.values())


def test_a_servo_missing_at_start_is_a_one_line_startup_error(rig):
    server, cfg, bus = rig
    server.silent.add(2)
    with pytest.raises(StartupError, match='^ids: servo 2 does not answer on '):
        BusServos(cfg, bus, 0.0)
    assert not any(s.torque for s in server.servos.values())
