"""Serial servo buses: the vendors' SDKs (the bus client) against the fake bus on a pty."""
import time

import pytest

from btac_ros.drivers import dynamixel as dx
from btac_ros.drivers import feetech as ft
from btac_ros.drivers.vendors import protocol
from btac_ros.drivers.fake_bus import FakeBus, FakeServo

pytest.importorskip('scservo_sdk', reason="pip install '.[servos]'")
pytest.importorskip('dynamixel_sdk', reason="pip install '.[servos]'")
from btac_ros.drivers.bus_client import BusClient  # noqa: E402

pytestmark = pytest.mark.timeout(60)
STS = ft.MODELS['sts3215']
BUSES = [('feetech', 'sts3215', 1000000), ('feetech', 'scs0009', 1000000),
         ('dynamixel', 'xl430-w250', 1000000), ('dynamixel', 'xl330-m288', 57600)]


def wait(predicate, timeout=2.0):
    end = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < end, 'timed out'
        time.sleep(0.005)


@pytest.fixture(params=BUSES, ids=[b[1] for b in BUSES])
def bus(request):
    vendor, model, baud = request.param
    servos = {i: FakeServo(protocol(vendor), model, i) for i in (1, 2, 3)}
    server = FakeBus(protocol(vendor), servos)
    client = BusClient(protocol(vendor), server.path, baud, dict.fromkeys(servos, model))
    yield server, client
    client.close()
    server.close()


def test_the_sdk_pings_reads_and_writes_the_simulated_bus(bus):
    server, client = bus
    number = next(iter(server.servos.values())).model.number
    assert [client.ping(i) for i in (1, 2, 3, 4)] == [number] * 3 + [None]
    assert client.model_name(number) == next(iter(server.servos.values())).model.name
    server.servos[2].set_present(700, -20, 35)
    assert client.read_present([1, 2, 3]) == {1: (0, 0, 0), 2: (700, -20, 35), 3: (0, 0, 0)}
    assert client.write_goals({1: 512, 2: 1000, 3: 100})
    wait(lambda: [s.goal for s in server.servos.values()] == [512, 1000, 100])
    assert client.set_torque([1, 2, 3], True)
    wait(lambda: all(s.torque for s in server.servos.values()))
    # One sync write per direction: goals and torque; and the one read.
    assert server.packets[server.protocol.SYNC_WRITE] == 2
    health = client.read_health(1)
    assert health[1] == 30.0 and health[2] == 0


def test_a_silent_servo_is_named_and_the_others_still_read(bus):
    server, client = bus
    server.silent.add(3)
    got = client.read_present([1, 2, 3])
    assert set(got) == {1, 2} and client.failed_reads == 1
    server.silent.clear()
    assert set(client.read_present([1, 2, 3])) == {1, 2, 3}


def test_a_lost_or_corrupted_answer_is_retried(bus):
    server, client = bus
    server.drop = 1
    assert set(client.read_present([1])) == {1} and client.failed_reads == 0
    server.corrupt = 1
    assert set(client.read_present([1])) == {1} and client.failed_reads == 0


def test_error_bits_reach_the_driver(bus):
    server, client = bus
    servo = server.servos[1]
    if server.protocol.name == 'dynamixel':
        servo.error = dx.HW_OVERHEAT
        assert client.read_health(1)[2] == dx.HW_OVERHEAT
    else:
        servo.error = ft.ERR_OVERHEAT
        assert client.read_health(1)[2] == ft.ERR_OVERHEAT
    servo.temperature = 71
    servo.voltage = 4.5
    assert client.read_health(1)[:2] == (4.5, 71.0)


@pytest.mark.parametrize('vendor, model, per_servo, fixed', [
    ('feetech', 'sts3215', 3 + 1 + 12, 8 + 8),        # sync write 8 + 3N, read 8 + N + 12N
    ('dynamixel', 'xl430-w250', 5 + 1 + 21, 14 + 14),  # sync write 14 + 5N, read 14 + N + 21N
])
@pytest.mark.parametrize('n', [2, 8, 18])
def test_one_period_is_one_sync_write_and_one_sync_read_of_these_bytes(vendor, model,
                                                                       per_servo, fixed, n):
    servos = {i: FakeServo(protocol(vendor), model, i) for i in range(1, n + 1)}
    with FakeBus(protocol(vendor), servos) as server:
        client = BusClient(protocol(vendor), server.path, 1000000, dict.fromkeys(servos, model))
        try:
            client.write_goals(dict.fromkeys(servos, 2048))
            assert len(client.read_present(list(servos))) == n
            wait(lambda: server.rx_bytes + server.tx_bytes == fixed + per_servo * n)
            assert server.packets == {server.protocol.SYNC_WRITE: 1,
                                      server.protocol.SYNC_READ: 1}
        finally:
            client.close()


def test_a_port_that_goes_away_is_a_failed_read_not_a_crash(bus):
    server, client = bus
    server.close()                       # the adapter unplugged
    assert client.read_present([1, 2]) == {} and client.failed_reads == 1
    assert client.write_goals({1: 100}) is False
    assert client.read_health(1) is None and client.port_errors >= 1
