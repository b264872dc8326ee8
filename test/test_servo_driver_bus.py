"""servo_driver on a serial bus: joint states, silent servos, exit, check-driver, calibration.

Measured joint states and torque off at exit against an in-process bus; check-driver against
the simulator's bus; scan and calibration by hand (scripted).
"""
import pathlib
import re
import signal
import subprocess
import sys

import pytest
import yaml

from btac_ros.cli import main
from btac_ros.drivers.vendors import protocol
from btac_ros.drivers.fake_bus import FakeBus, FakeServo
from btac_ros.cli import graph
from ros_helpers import child_env, Children, fresh_domain, node_argv, wait_for
from test_servo_driver_node import Probe

pytest.importorskip('scservo_sdk', reason="pip install '.[servos]'")
pytest.importorskip('dynamixel_sdk', reason="pip install '.[servos]'")

pytestmark = pytest.mark.timeout(120)
ROOT = pathlib.Path(__file__).resolve().parents[1]
MODELS = {'feetech': 'sts3215', 'dynamixel': 'xl430-w250'}


@pytest.fixture
def graph_env(tmp_path):
    domain = fresh_domain()
    kids = Children(child_env(domain, tmp_path), tmp_path)
    probe = Probe(domain)
    yield kids, probe
    probe.close()
    kids.close()


@pytest.fixture(scope='module', params=list(MODELS))
def driven(request, tmp_path_factory):
    """Yield (probe, servos, server, proc): servo_driver on a two-servo bus, at 0 and 0.5 rad.

    One driver per vendor for the four tests below, which run in order on it: measured
    states, a silent servo, an overheating one, the exit.
    """
    vendor = request.param
    tmp_path = tmp_path_factory.mktemp(f'driven_{vendor}')
    domain = fresh_domain()
    kids = Children(child_env(domain, tmp_path), tmp_path)
    probe = Probe(domain)
    servos = {i: FakeServo(protocol(vendor), MODELS[vendor], i) for i in (1, 2)}
    servos[1].set_present(2048)          # 0 rad with the default calibration (1722..2374)
    servos[2].set_present(2374)          # 0.5 rad
    try:
        with FakeBus(protocol(vendor), servos, ideal=True) as server:
            proc = kids.start('driver', node_argv('servo_driver_node', hardware=vendor,
                                                  port=server.path, encoder='none',
                                                  retries=1))
            probe.wait_state([0.0, 0.5], timeout=20)
            yield probe, servos, server, proc
    finally:
        probe.close()
        kids.close()


def test_joint_states_are_measured_and_commands_calibrated(driven):
    probe, servos, _, _ = driven
    assert all(s.torque for s in servos.values())
    probe.send([0.25, -0.5])
    probe.wait_state([326 / 652 * 0.5, -0.5])
    assert [s.goal for s in servos.values()] == [2211, 1722]
    state = probe.states[-1]
    assert len(state.velocity) == len(state.effort) == 2


def test_a_silent_servo_stops_joint_states_and_is_named(driven):
    probe, _, server, _ = driven
    # Silent: no joint state at all (the learner goes STALE), /diagnostics names it.
    server.silent.add(2)
    probe.g.spin_for(0.5)
    count = len(probe.states)
    probe.diagnostics.clear()
    wait_for(lambda: any(b'\x02' == d.level and 'servo 2 not answering' in d.message
                         for d in probe.diagnostics), 10, probe.g.spin, 'ERROR servo 2')
    assert len(probe.states) <= count + 1
    server.silent.clear()
    wait_for(lambda: len(probe.states) > count + 5, 10, probe.g.spin, 'joint states back')


def test_an_overheating_servo_is_held_with_torque_off(driven):
    probe, servos, _, _ = driven
    servos[1].temperature = 85
    probe.diagnostics.clear()
    wait_for(lambda: any(b'\x02' == d.level and 'servo 1 held, torque off: temperature 85'
                         in d.message for d in probe.diagnostics), 10, probe.g.spin,
             'ERROR servo 1 held')
    # A sync write has no status packet: the bus may take it a moment after the log.
    wait_for(lambda: not servos[1].torque, 5, probe.g.spin, 'servo 1 torque off')
    assert servos[2].torque


def test_torque_goes_off_at_exit(driven):
    _, servos, _, proc = driven
    assert any(s.torque for s in servos.values())    # the one not held after overheating
    proc.send_signal(signal.SIGINT)
    assert proc.wait(20) == 0
    assert not any(s.torque for s in servos.values())


@pytest.mark.parametrize('vendor', list(MODELS))
def test_check_driver_passes_against_servo_driver_on_the_simulated_bus(tmp_path, vendor):
    kids = Children(child_env(fresh_domain(), tmp_path), tmp_path)
    try:
        sim_argv, _ = graph.node_commands('a', 10, 0, tmp_path, realtime=True, bus=vendor)
        sim = kids.start('simulator', sim_argv)
        graph.wait_links(tmp_path, sim)
        kids.start('driver', graph.driver_command('a', vendor, tmp_path))
        check = subprocess.run([sys.executable, '-m', 'btac_ros.cli', 'check-driver',
                                '--params-file', str(ROOT / 'config' / 'robot_a.yaml'),
                                '--move', '--duration', '1', '--discovery-timeout', '20'],
                               env=kids.env, capture_output=True, text=True, timeout=90)
        assert check.returncode == 0, check.stdout + check.stderr + kids.log('driver')
        assert check.stdout.strip().endswith('driver conforms to the btac_ros contract')
        assert 'reached in' in check.stdout
        assert re.search(r'driver lifecycle state\s+PASS\s+/servo_driver: active', check.stdout)
    finally:
        kids.close()


@pytest.mark.parametrize('vendor', list(MODELS))
def test_scan_and_calibrate_by_hand_from_a_script(tmp_path, capsys, vendor):
    servos = {i: FakeServo(protocol(vendor), MODELS[vendor], i) for i in (3, 7)}
    servos[7].set_present(1234)
    with FakeBus(protocol(vendor), servos) as server:
        assert main(['servos', 'scan', '--hardware', vendor, '--port', server.path,
                     '--ids', '1-8']) == 0
        out = capsys.readouterr().out
        assert '2 servo(s) among ids 1..8' in out
        assert f'id   3: {MODELS[vendor]}' in out
        assert f'id   7: {MODELS[vendor]} (model number {servos[7].model.number}), present ' \
            'position 1234 ticks' in out
        # The person moves joint1 (id 3) to 1000 then 3000 ticks, joint2 (id 7, mounted the
        # other way round) to 2900 then 1100.
        servos[3].moves = [1000, 3000]
        servos[7].moves = [2900, 1100]
        params = tmp_path / 'my_driver.yaml'
        params.write_text(yaml.safe_dump({'servo_driver': {'ros__parameters': {
            'hardware': vendor, 'port': server.path, 'ids': [3, 7], 'encoder': 'none'}}}))
        script = tmp_path / 'answers.txt'
        script.write_text('\n' * 4)
        for s in servos.values():
            s.registers[s.model.torque_enable] = 1
        assert main(['servos', 'calibrate', '--params-file', str(params), '--script',
                     str(script)]) == 0
        assert not any(s.torque for s in servos.values())   # by hand: torque off
    written = yaml.safe_load(params.read_text())['servo_driver']['ros__parameters']
    assert written['ticks_low'] == [1000, 2900] and written['ticks_high'] == [3000, 1100]
    assert written['ids'] == [3, 7] and written['hardware'] == vendor
    out = capsys.readouterr().out
    assert out.count('press Enter') == 4 and 'wrote ticks_low [1000, 2900]' in out


def test_calibrate_refuses_a_joint_that_did_not_move(tmp_path, capsys):
    servos = {i: FakeServo(protocol('feetech'), 'sts3215', i) for i in (1, 2)}
    with FakeBus(protocol('feetech'), servos) as server:
        params = tmp_path / 'my_driver.yaml'
        params.write_text(yaml.safe_dump({'servo_driver': {'ros__parameters': {
            'hardware': 'feetech', 'port': server.path, 'encoder': 'none'}}}))
        script = tmp_path / 'answers.txt'
        script.write_text('\n' * 4)
        assert main(['servos', 'calibrate', '--params-file', str(params), '--script',
                     str(script)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'joint1 did not move' in err[0]
