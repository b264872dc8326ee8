"""The two-host harness: namespaces, veth, addresses, routes, link cut; teardown on every path."""
import json
import os
import signal
import subprocess
import sys

import pytest

from btac_ros.cli import hosts
from ros_helpers import needs_namespaces

REASON = hosts.unavailable()
pytestmark = [*needs_namespaces(REASON),
              pytest.mark.timeout(60)]


@pytest.fixture(autouse=True)
def no_namespaces_left():
    yield
    assert hosts.our_namespaces() == []


def ip_json(ns, *args):
    return json.loads(subprocess.run(['ip', '-n', ns, '-j', *args], check=True,
                                     capture_output=True, text=True).stdout)


UDP_ECHO = """
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind((sys.argv[1], 7411))
s.settimeout(10)
print('ready', flush=True)
data, peer = s.recvfrom(100)
print(data.decode(), peer[0], flush=True)
"""


def test_two_hosts_joined_by_a_veth_pair_and_nothing_else():
    with hosts.TwoHosts() as net:
        assert sorted(hosts.our_namespaces()) == sorted(net.ns.values())
        for role in net.ROLES:
            links = {x['ifname']: x for x in ip_json(net.ns[role], 'link', 'show')}
            assert set(links) == {'lo', net.dev[role]}
            assert 'UP' in links['lo']['flags'] and 'UP' in links[net.dev[role]]['flags']
            addrs = [a['local'] for x in ip_json(net.ns[role], 'addr', 'show', 'dev',
                                                 net.dev[role])
                     for a in x['addr_info'] if a['family'] == 'inet']
            assert addrs == [hosts.ADDRESSES[role]]
            routes = {r['dst'] for r in ip_json(net.ns[role], 'route', 'show')}
            assert routes == {'10.213.0.0/24', hosts.MULTICAST}  # no default route
        # A datagram from the robot host reaches the learner host over the veth.
        rx0, _ = net.packets('learner')
        recv = subprocess.Popen(net.argv([sys.executable, '-c', UDP_ECHO,
                                          hosts.ADDRESSES['learner']], 'learner'),
                                stdout=subprocess.PIPE, text=True)
        try:
            assert recv.stdout.readline().strip() == 'ready'
            subprocess.run(net.argv([sys.executable, '-c',
                                     'import socket; socket.socket(socket.AF_INET, '
                                     'socket.SOCK_DGRAM).sendto(b"hello", '
                                     f'("{hosts.ADDRESSES["learner"]}", 7411))'], 'robot'),
                           check=True)
            assert recv.stdout.readline().split() == ['hello', hosts.ADDRESSES['robot']]
        finally:
            recv.kill()
            recv.wait()
        assert net.packets('learner')[0] > rx0
        assert net.env({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}) == {
            'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}


def test_a_cut_takes_the_link_down_and_back_with_its_multicast_route():
    with hosts.TwoHosts() as net:
        net.link(False)
        for role in net.ROLES:
            (link,) = ip_json(net.ns[role], 'link', 'show', 'dev', net.dev[role])
            assert 'UP' not in link['flags']
            assert hosts.MULTICAST not in {r['dst'] for r in ip_json(net.ns[role], 'route')}
        net.link(True)
        for role in net.ROLES:
            (link,) = ip_json(net.ns[role], 'link', 'show', 'dev', net.dev[role])
            assert 'UP' in link['flags']
            assert hosts.MULTICAST in {r['dst'] for r in ip_json(net.ns[role], 'route')}


def test_teardown_after_an_exception():
    with pytest.raises(RuntimeError, match='boom'):
        with hosts.TwoHosts() as net:
            assert len(hosts.our_namespaces()) == 2 and net.ns
            raise RuntimeError('boom')


HARNESS = """
import signal
import time
from btac_ros.cli import hosts
# KeyboardInterrupt on SIGINT even when the parent ignores it (a background job does).
signal.signal(signal.SIGINT, signal.default_int_handler)
with hosts.TwoHosts() as net:
    print(' '.join(net.ns.values()), flush=True)
    time.sleep(60)
"""


def namespaces():
    out = subprocess.run(['ip', 'netns', 'list'], capture_output=True, text=True).stdout
    return {line.split()[0] for line in out.splitlines() if line.strip()}


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT, signal.SIGKILL])
def test_teardown_when_the_harness_is_signalled(sig):
    proc = subprocess.Popen([sys.executable, '-c', HARNESS], stdout=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        names = proc.stdout.readline().split()
        assert len(names) == 2 and set(names) <= namespaces()
        os.kill(proc.pid, sig)
        proc.wait(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    if sig == signal.SIGKILL:
        # Nothing runs after kill -9: the next harness removes what it left.
        assert set(names) <= namespaces()
        assert set(hosts.remove_stale()) >= set(names)
    assert not set(names) & namespaces()


def test_netem_reason_or_qdisc():
    reason = hosts.netem_unavailable()
    if reason is not None:
        pytest.skip(f'no tc netem: {reason}')
    with hosts.TwoHosts() as net:
        net.netem('delay', '20ms')
        out = subprocess.run(['ip', 'netns', 'exec', net.ns['robot'], 'tc', 'qdisc', 'show',
                              'dev', net.dev['robot']], capture_output=True, text=True).stdout
        assert 'netem' in out and 'delay 20' in out
        net.clear_netem()


def test_relay_namespace_between_the_hosts_passes_frames_with_loss():
    with hosts.TwoHosts(relay=True) as net:
        assert len(hosts.our_namespaces()) == 3 and net.middle in hosts.our_namespaces()
        for role in net.ROLES:  # each host still sees only lo and its own end
            assert {x['ifname'] for x in ip_json(net.ns[role], 'link', 'show')} == {
                'lo', net.dev[role]}
        net.impair(loss=1.0)
        rx0 = net.packets('learner')[0]
        send = [sys.executable, '-c', 'import socket; s = socket.socket(socket.AF_INET, '
                'socket.SOCK_DGRAM); [s.sendto(b"x", ("10.213.0.2", 7411)) for _ in range(20)]']
        subprocess.run(net.argv(send, 'robot'), check=True)
        # None of the 20 datagrams (nor their ARP) arrive; the middle's own IPv6 chatter may.
        assert net.packets('learner')[0] - rx0 < 20
        net.impair()
        recv = subprocess.Popen(net.argv([sys.executable, '-c', UDP_ECHO,
                                          hosts.ADDRESSES['learner']], 'learner'),
                                stdout=subprocess.PIPE, text=True)
        try:
            assert recv.stdout.readline().strip() == 'ready'
            subprocess.run(net.argv(send, 'robot'), check=True)
            assert recv.stdout.readline().split() == ['x', hosts.ADDRESSES['robot']]
        finally:
            recv.kill()
            recv.wait()


def test_relayed_udp_frames_lose_their_partial_checksum():
    import struct
    ip = struct.pack('!BBHHHBBH4s4s', 0x45, 0, 28 + 4, 0, 0, 64, 17, 0, bytes(4), bytes(4))
    udp = struct.pack('!HHHH', 7400, 7411, 12, 0xBEEF) + b'data'
    frame = bytes(12) + b'\x08\x00' + ip + udp
    out = hosts._no_udp_checksum(frame)
    assert len(out) == len(frame) and out[40:42] == b'\0\0' and out[:40] == frame[:40]
    fragment = frame[:20] + b'\x00\x10' + frame[22:]  # fragment offset != 0: no UDP header
    assert hosts._no_udp_checksum(fragment) == fragment
    arp = bytes(12) + b'\x08\x06' + bytes(28)
    assert hosts._no_udp_checksum(arp) == arp


def test_one_host_is_a_namespace_with_only_loopback():
    with hosts.OneHost() as net:
        (name,) = hosts.our_namespaces()
        assert net.argv(['true'], 'robot') == net.argv(['true'], 'learner') == [
            'ip', 'netns', 'exec', name, 'true']
        links = ip_json(name, 'link', 'show')
        assert [x['ifname'] for x in links] == ['lo'] and 'UP' in links[0]['flags']
        assert net.env({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}) == {
            'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
