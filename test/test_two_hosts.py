"""Learner and simulator on two hosts (network namespaces): the same lockstep run, faults."""
import json

import numpy as np
import pytest

from btac_ros.cli import graph, hosts
from ros_helpers import fresh_domain, needs_namespaces

REASON = hosts.unavailable()
NETEM = hosts.netem_unavailable()
pytestmark = [*needs_namespaces(REASON),
              pytest.mark.timeout(180)]
STEPS = 200
SEED = 11


@pytest.fixture(autouse=True)
def no_namespaces_left():
    yield
    assert hosts.our_namespaces() == []


def run(out, net=None, steps=STEPS, on_step=None):
    code, _ = graph.run_graph(graph.GraphRun(
            'a', steps, SEED, out, progress=False, domain_id=fresh_domain(),
            net=net, on_step=on_step))
    assert code == 0, (out / 'learner.log').read_text()
    return (out / 'steps.csv').read_bytes(), json.loads((out / 'summary.json').read_text())


@pytest.fixture(scope='module')
def one_host(tmp_path_factory):
    return run(tmp_path_factory.mktemp('one_host'))[0]


def test_two_hosts_give_the_steps_of_one_host(tmp_path, one_host):
    with hosts.TwoHosts() as net:
        rx0 = net.packets('robot')[0]
        steps, _ = run(tmp_path, net)
        # Every command crossed the veth to the robot host (plus discovery traffic).
        assert net.packets('robot')[0] - rx0 > STEPS
    assert steps == one_host and steps.count(b'\n') == STEPS + 1


FAULT_STEPS = 60


@pytest.mark.parametrize('fault', [{'loss': 0.05}, {'delay': 0.02}])
def test_loss_and_delay_give_the_same_steps(tmp_path, one_host, fault):
    # tc netem where the kernel has it, else the harness's relay between the hosts.
    with hosts.TwoHosts(relay=NETEM is not None) as net:
        net.impair(**fault)
        # A lost command may wait for the middleware's repair past stale_timeout (STALE);
        # in lockstep the transition waits too, so nothing learned changes.
        code, _ = graph.run_graph(graph.GraphRun('a', FAULT_STEPS, SEED, tmp_path, progress=False,
                                  domain_id=fresh_domain(), net=net))
        assert code == 0, (tmp_path / 'learner.log').read_text()
    steps = (tmp_path / 'steps.csv').read_bytes()
    assert steps.count(b'\n') == FAULT_STEPS + 1
    assert steps == one_host[:len(steps)]
    if 'loss' in fault:  # frames were lost: the protocol re-sent and still matched
        info = json.loads((tmp_path / 'summary.json').read_text())
        assert info['counters']['resent_commands'] >= 1


def test_a_3_s_cut_gives_stale_then_resumes_without_losing_a_step(tmp_path, one_host):
    steps = STEPS
    cut = []

    def on_step(done):
        if done >= STEPS // 2 and not cut:
            cut.append(net.cut_later(3.0))
    with hosts.TwoHosts() as net:
        _, info = run(tmp_path, net, steps=steps, on_step=on_step)
        assert cut, 'the run ended before the cut'
        cut[0].join()
    step, _, _ = graph.read_steps(tmp_path / 'steps.csv')
    np.testing.assert_array_equal(step, np.arange(1, steps + 1))
    log = (tmp_path / 'learner.log').read_text()
    stale = log.find('STALE: no')
    assert stale >= 0, log
    assert log.find('sensors back: the transition goes on', stale) > stale, log
    counters = info['counters']
    assert counters['stale_events'] >= 1 and counters['resent_commands'] >= 1
    # Lockstep: the simulation waited for the link as well, so the run is the uncut one.
    assert info['steps'] == steps and info['fresh_transitions'] == 1
    assert (tmp_path / 'steps.csv').read_bytes() == one_host
