"""Helpers of the ROS tests: a domain per test, in-process nodes, child processes cleaned up."""
import contextlib
import itertools
import os
import signal
import subprocess
import sys
import time

from btac_ros.ros import service_call

_DOMAINS = itertools.count(1)


def fresh_domain():
    """Return a ROS_DOMAIN_ID (1-90) that no other test of this run uses."""
    base = int(os.environ.get('ROS_DOMAIN_ID', '1'))
    return (base + next(_DOMAINS) - 1) % 90 + 1


def child_env(domain, log_dir):
    """Return os.environ with this test's domain and log folder (loopback is already set)."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_LOG_DIR=str(log_dir),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    return env


def node_argv(module, **params):
    """Return the argv that runs ``btac_ros.ros.<module>`` with ``params``."""
    argv = [sys.executable, '-m', f'btac_ros.ros.{module}', '--ros-args']
    for k, v in params.items():
        argv += ['-p', f'{k}:={v}']
    return argv


class Children:
    """Child processes, each in its own process group; all killed at the end."""

    def __init__(self, env, log_dir):
        self.env, self.log_dir, self.procs = env, log_dir, []

    def start(self, name, argv):
        log = open(self.log_dir / f'{name}.log', 'a')
        proc = subprocess.Popen(argv, env=self.env, stdout=log, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True)
        log.close()
        self.procs.append(proc)
        return proc

    def log(self, name):
        return (self.log_dir / f'{name}.log').read_text()

    def close(self):
        for proc in self.procs:
            if proc.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(proc.pid, signal.SIGINT)
        deadline = time.monotonic() + 5
        for proc in self.procs:
            try:
                proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


def wait_for(cond, timeout, spin=None, what='condition'):
    """Call ``spin()`` (or sleep) until ``cond()`` is true; AssertionError after ``timeout``."""
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            raise AssertionError(f'timed out after {timeout} s waiting for {what}')
        if spin is not None:
            spin()
        else:
            time.sleep(0.05)


def matched(*endpoints):
    """Return True when every publisher sees a subscription and every subscription a publisher.

    Discovery is not symmetric: a publisher may already count a subscription whose side has
    not yet matched it, and a best-effort reader drops what arrives before that. Tests wait
    for both ends before their first message.
    """
    return all(e.get_subscription_count() if hasattr(e, 'get_subscription_count')
               else e.get_publisher_count() for e in endpoints)


class InProcess:
    """An rclpy context of its own (fresh domain) with an executor over some nodes."""

    def __init__(self, domain):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes = []

    def node(self, name, **params):
        from rclpy.parameter import Parameter
        node = self.rclpy.create_node(
            name, context=self.context,
            parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin(self, timeout=0.02):
        self.executor.spin_once(timeout_sec=timeout)

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.spin()

    def spin_until(self, condition, seconds):
        """Spin until ``condition()`` holds (True) or ``seconds`` pass (False)."""
        end = time.monotonic() + seconds
        while not condition():
            if time.monotonic() > end:
                return False
            self.spin()
        return True

    def wait_matched(self, *endpoints, timeout=10.0):
        """Spin until :func:`matched` holds for ``endpoints``."""
        wait_for(lambda: matched(*endpoints), timeout, self.spin, 'topic discovery')

    def call(self, client, request, timeout=10.0):
        wait_for(lambda: client.service_is_ready(), timeout, self.spin, 'service')
        result = service_call.call(client, request, self.spin_until, timeout)
        assert result is not None, f'timed out after {timeout} s waiting for service response'
        return result

    def close(self):
        self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()
        self.context.try_shutdown()


def needs_namespaces(reason):
    """Return the pytest marks of a test module that needs network namespaces.

    ``reason``: why they cannot be made here, or None. Without root the module is skipped
    with the reason; as root (as CI runs) it must run, so each test fails with the reason.
    """
    import pytest
    if reason is None:
        return []
    if os.geteuid() == 0:
        return [pytest.mark.usefixtures('namespaces_must_work')]
    return [pytest.mark.skip(reason=f'no network namespaces (not root): {reason}')]
