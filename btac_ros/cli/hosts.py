"""Two hosts on one machine: two network namespaces joined by a veth pair.

``btac graph --hosts 2`` and the two-host tests run the simulator on host ``robot`` and
the learner (and the recorder) on host ``learner``. :class:`TwoHosts` makes, per harness
process, two namespaces ``btac<pid><tag>r`` and ``btac<pid><tag>l``, each with ``lo`` up and
one end of a veth pair; the ends get the private addresses 10.213.0.1/24 (robot) and
10.213.0.2/24 (learner), which exist only inside these namespaces, and a 224.0.0.0/4 route,
so DDS's multicast discovery crosses the veth. Nothing else is reachable from inside:
no other interface, no default route. Inside, ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``
(ROS 2's default), so the two hosts find each other as two machines on one network do.

Faults: packet loss and delay, each applied in both directions, and a link cut (the veth
ends taken down for a while). Loss and delay use ``tc netem`` on both veth ends where the
kernel has it; :class:`TwoHosts` with ``relay=True`` puts a third namespace between the
hosts instead, whose relay process (:func:`relay`) passes every Ethernet frame from one
side to the other with the loss and delay set by :meth:`TwoHosts.impair` (for kernels
without netem). Either way the hosts see one Ethernet link between them.

Teardown on every path: the namespaces (and with them the veth pair) are deleted by
``__exit__`` (exceptions and Ctrl-C), at interpreter exit (``atexit``), on SIGTERM/SIGHUP
(turned into ``SystemExit``), and namespaces left by a harness that was killed -9 are
deleted by the next one (their pid is gone). Needs root, ``ip`` (iproute2) and, for loss
and delay, ``tc`` with the kernel's netem qdisc; :func:`unavailable` and
:func:`netem_unavailable` give the reason when not.
"""
import atexit
import heapq
import json
import os
import random
import re
import select
import shutil
import signal
import socket
import struct
import subprocess
import sys
import threading
import time

PREFIX = 'btac'
ADDRESSES = {'robot': '10.213.0.1', 'learner': '10.213.0.2'}
NETMASK = 24
MULTICAST = '224.0.0.0/4'
_NAME = re.compile(rf'^{PREFIX}(\d+)[a-z]*[rlmi]$')


def _ip(*args, check=True):
    return subprocess.run(['ip', *args], check=check, capture_output=True, text=True)


def unavailable():
    """Return why network namespaces cannot be made here, or None when they can."""
    if os.geteuid() != 0:
        return 'network namespaces need root'
    if shutil.which('ip') is None:
        return 'no `ip` command (iproute2)'
    res = _ip('netns', 'list', check=False)
    if res.returncode != 0:
        return f'`ip netns` does not work: {res.stderr.strip()}'
    return None


def netem_unavailable():
    """Return why ``tc netem`` cannot be used here, or None when it can."""
    reason = unavailable()
    if reason:
        return reason
    if shutil.which('tc') is None:
        return 'no `tc` command (iproute2)'
    probe = f'{PREFIX}{os.getpid()}probe'
    try:
        _ip('netns', 'add', probe)
        res = subprocess.run(['ip', 'netns', 'exec', probe, 'tc', 'qdisc', 'add', 'dev', 'lo',
                              'root', 'netem', 'delay', '1ms'], capture_output=True, text=True)
        if res.returncode != 0:
            return f'tc netem does not work in this kernel: {res.stderr.strip()}'
        return None
    finally:
        _ip('netns', 'del', probe, check=False)


def _pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale():
    """Delete the namespaces of harness processes that no longer exist; return their names."""
    res = _ip('netns', 'list', check=False)
    gone = []
    for line in res.stdout.splitlines():
        name = line.split()[0] if line.split() else ''
        m = _NAME.match(name)
        if m and not _pid_alive(int(m.group(1))):
            _ip('netns', 'del', name, check=False)
            gone.append(name)
    return gone


def our_namespaces():
    """Return the names of this process's namespaces that exist now."""
    res = _ip('netns', 'list', check=False)
    names = [line.split()[0] for line in res.stdout.splitlines() if line.split()]
    return [n for n in names if (m := _NAME.match(n)) and int(m.group(1)) == os.getpid()]


class TwoHosts:
    """Hosts ``robot`` and ``learner`` in two namespaces joined by a veth pair (a context)."""

    ROLES = ('robot', 'learner')
    _count = 0

    def __init__(self, relay=False, seed=0):
        reason = unavailable()
        if reason:
            raise RuntimeError(f'two hosts: {reason}')
        TwoHosts._count += 1
        tag = ''.join(chr(ord('a') + int(d)) for d in str(TwoHosts._count))
        base = f'{PREFIX}{os.getpid()}{tag}'
        self.ns = {'robot': f'{base}r', 'learner': f'{base}l'}
        self.dev = dict(self.ns)  # the veth end in each namespace has the namespace's name
        self.middle = f'{base}m' if relay else None
        self.seed = seed
        self._relay = None
        self._up = False
        self._old_handlers = {}
        self._lock = threading.Lock()

    # -- set-up and teardown -------------------------------------------------------------
    def __enter__(self):
        remove_stale()
        atexit.register(self.teardown)
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGTERM, signal.SIGHUP):
                self._old_handlers[sig] = signal.signal(sig, self._on_signal)
        try:
            self._setup()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc):
        self.teardown()
        for sig, handler in self._old_handlers.items():
            signal.signal(sig, handler)
        self._old_handlers.clear()
        atexit.unregister(self.teardown)
        return False

    @staticmethod
    def _on_signal(signum, frame):
        raise SystemExit(128 + signum)

    def _setup(self):
        robot, learner = self.ns['robot'], self.ns['learner']
        self._up = True
        _ip('netns', 'add', robot)
        _ip('netns', 'add', learner)
        if self.middle is None:
            _ip('link', 'add', self.dev['robot'], 'netns', robot, 'type', 'veth',
                'peer', 'name', self.dev['learner'], 'netns', learner)
        else:
            # robot <-veth-> middle (relay) <-veth-> learner; the middle has no address.
            mid = self.middle
            _ip('netns', 'add', mid)
            for role in self.ROLES:
                _ip('link', 'add', self.dev[role], 'netns', self.ns[role], 'type', 'veth',
                    'peer', 'name', f'{self.dev[role]}x', 'netns', mid)
                _ip('-n', mid, 'link', 'set', 'dev', f'{self.dev[role]}x', 'up', 'promisc',
                    'on')
            self._relay = subprocess.Popen(
                ['ip', 'netns', 'exec', mid, sys.executable, '-m', 'btac_ros.cli.hosts',
                 'relay', f'{self.dev["robot"]}x', f'{self.dev["learner"]}x', str(self.seed)],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
            if self._relay.stdout.readline().strip() != 'ready':
                raise RuntimeError('two hosts: the relay did not start')
        for role in self.ROLES:
            ns, dev = self.ns[role], self.dev[role]
            _ip('-n', ns, 'link', 'set', 'lo', 'up')
            _ip('-n', ns, 'addr', 'add', f'{ADDRESSES[role]}/{NETMASK}', 'dev', dev)
        self.link(True)

    def teardown(self):
        """Delete both namespaces (and so the veth pair); safe to call again."""
        with self._lock:
            if not self._up:
                return
            if self._relay is not None:
                self._relay.kill()
                self._relay.wait()
                self._relay = None
            for ns in {*self.ns.values(), *([self.middle] if self.middle else [])}:
                _ip('netns', 'del', ns, check=False)
            self._up = False

    # -- running processes ---------------------------------------------------------------
    def argv(self, argv, role):
        """Return ``argv`` run inside host ``role``'s namespace."""
        return ['ip', 'netns', 'exec', self.ns[role], *argv]

    @staticmethod
    def env(env):
        """Return ``env`` for processes inside the namespaces: discovery over the subnet."""
        return {**env, 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}

    def packets(self, role):
        """Return (rx, tx) packets counted on host ``role``'s veth end."""
        res = _ip('-n', self.ns[role], '-j', '-s', 'link', 'show', 'dev', self.dev[role])
        stats = json.loads(res.stdout)[0]['stats64']
        return stats['rx']['packets'], stats['tx']['packets']

    # -- faults --------------------------------------------------------------------------
    def link(self, up):
        """Bring the veth pair up (with the multicast route) or take it down (a cut)."""
        for role in self.ROLES:
            ns, dev = self.ns[role], self.dev[role]
            _ip('-n', ns, 'link', 'set', 'dev', dev, 'up' if up else 'down')
        if up:
            # Taking a link down deletes its routes: add the multicast route again.
            for role in self.ROLES:
                _ip('-n', self.ns[role], 'route', 'replace', MULTICAST, 'dev', self.dev[role])

    def cut(self, seconds):
        """Take the link down for ``seconds``, then bring it back (blocks meanwhile)."""
        self.link(False)
        try:
            time.sleep(seconds)
        finally:
            self.link(True)

    def cut_later(self, seconds):
        """Start :meth:`cut` in a thread; return the thread."""
        thread = threading.Thread(target=self.cut, args=(seconds,), daemon=True)
        thread.start()
        return thread

    def impair(self, loss=0.0, delay=0.0):
        """Drop a fraction ``loss`` of the frames and delay each by ``delay`` s, each way.

        With the relay, its settings; else ``tc netem`` (RuntimeError where it is missing).
        """
        if self._relay is not None:
            self._relay.stdin.write(f'{float(loss)} {float(delay)}\n')
            self._relay.stdin.flush()
            if self._relay.stdout.readline().strip() != 'ok':
                raise RuntimeError('two hosts: the relay did not take the settings')
            return
        reason = netem_unavailable()
        if reason:
            raise RuntimeError(f'two hosts: {reason} (use TwoHosts(relay=True))')
        self.clear_netem()
        spec = []
        if loss:
            spec += ['loss', f'{loss * 100:g}%']
        if delay:
            spec += ['delay', f'{delay * 1000:g}ms']
        if spec:
            self.netem(*spec)

    def netem(self, *spec):
        """Apply ``tc netem`` ``spec`` (e.g. 'loss', '5%' or 'delay', '20ms') on both ends."""
        for role in self.ROLES:
            subprocess.run(['ip', 'netns', 'exec', self.ns[role], 'tc', 'qdisc', 'replace',
                            'dev', self.dev[role], 'root', 'netem', *spec],
                           check=True, capture_output=True, text=True)

    def clear_netem(self):
        """Remove the netem qdiscs."""
        for role in self.ROLES:
            subprocess.run(['ip', 'netns', 'exec', self.ns[role], 'tc', 'qdisc', 'del', 'dev',
                            self.dev[role], 'root'], capture_output=True, text=True)


class OneHost(TwoHosts):
    """Every process in one namespace of its own, with only ``lo``.

    A run in it is seen and disturbed by no other ROS process on the machine, e.g. a test
    beside other sessions that happen to use the same ``ROS_DOMAIN_ID``. Discovery stays as
    the caller set it.
    """

    def __init__(self):
        super().__init__()
        name = self.ns['robot'][:-1] + 'i'
        self.ns = dict.fromkeys(self.ROLES, name)
        self.dev = {}

    def _setup(self):
        self._up = True
        _ip('netns', 'add', self.ns['robot'])
        _ip('-n', self.ns['robot'], 'link', 'set', 'lo', 'up')

    @staticmethod
    def env(env):
        """Return ``env`` unchanged (one host: loopback discovery works as it is)."""
        return dict(env)

    def link(self, up):
        raise RuntimeError('one host has no link to cut')


def network(hosts):
    """Return the context of ``hosts`` hosts: None (one host) or a :class:`TwoHosts`."""
    import contextlib
    return contextlib.nullcontext() if hosts == 1 else TwoHosts()


ETH_P_ALL = 0x0003
ETH_P_IP = 0x0800


def _no_udp_checksum(frame):
    """Return ``frame`` with the UDP checksum of an IPv4 first fragment set to 0 (none).

    A frame sent on a veth may carry only a partial UDP checksum (the sum is left to the
    'hardware'); relayed through a packet socket it would be dropped as corrupt.
    IPv4 allows UDP without a checksum.
    """
    if len(frame) < 34 or struct.unpack_from('!H', frame, 12)[0] != ETH_P_IP or frame[23] != 17:
        return frame
    if struct.unpack_from('!H', frame, 20)[0] & 0x1FFF:  # not the first fragment
        return frame
    at = 14 + (frame[14] & 0x0F) * 4 + 6
    return frame[:at] + b'\0\0' + frame[at + 2:]


def relay(dev_a, dev_b, seed, control=sys.stdin, report=sys.stdout):
    """Pass every frame between ``dev_a`` and ``dev_b`` with loss and delay (both ways).

    Runs in the middle namespace until ``control`` closes; each line 'LOSS DELAY' on it sets
    the fraction of frames dropped and the delay in s (answered 'ok').
    """
    socks = []
    for dev in (dev_a, dev_b):
        s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        s.bind((dev, 0))
        socks.append(s)
    other = {socks[0]: socks[1], socks[1]: socks[0]}
    rng = random.Random(seed)
    loss = delay = 0.0
    pending = []  # (due, seq, socket, frame)
    seq = 0
    fd = control.fileno()
    report.write('ready\n')
    report.flush()
    while True:
        timeout = max(0.0, pending[0][0] - time.monotonic()) if pending else None
        ready, _, _ = select.select([fd, *socks], [], [], timeout)
        for s in ready:
            if s == fd:
                line = control.readline()
                if not line:
                    return
                loss, delay = (float(x) for x in line.split())
                report.write('ok\n')
                report.flush()
                continue
            frame, addr = s.recvfrom(65536)
            if addr[2] == socket.PACKET_OUTGOING or (loss and rng.random() < loss):
                continue
            frame = _no_udp_checksum(frame)
            if delay:
                seq += 1
                heapq.heappush(pending, (time.monotonic() + delay, seq, other[s], frame))
            else:
                _send(other[s], frame)
        now = time.monotonic()
        while pending and pending[0][0] <= now:
            _, _, s, frame = heapq.heappop(pending)
            _send(s, frame)


def _send(sock, frame):
    try:
        sock.send(frame)
    except OSError:
        pass  # the link is down (a cut): the frame is lost, as on a wire


if __name__ == '__main__' and sys.argv[1:2] == ['relay']:
    relay(sys.argv[2], sys.argv[3], int(sys.argv[4]))
