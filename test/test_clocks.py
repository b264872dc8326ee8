"""One learning step per control period on every clock, against a driver of its own.

``clock_driver.py`` (independent of the simulator node) runs sim time steadily faster than
real time, sim time that stops at each period boundary until a command arrives, wall-clock
ticks, and the lockstep protocol; it counts the learner's commands per period. Each set-up
must step >= 99.5 % of its periods once and none twice: 1000 periods in sim time, which
passes fast (steadily at 20x real time in 0.1 s ticks), and 200 wall-clock periods of 0.1 s
(``benchmarks/bench_clocks.py`` runs 1000 of each, in 20 ms ticks and at 0.2 s).
"""
import json
import pathlib
import sys
import time

import pytest

from ros_helpers import child_env, Children, fresh_domain, node_argv, wait_for

pytestmark = pytest.mark.timeout(150)
DRIVER = pathlib.Path(__file__).with_name('clock_driver.py')
SETUPS = {  # periods, driver options, learner parameters
    'steady': (1000, ['--tick', '0.1', '--wall-tick', '0.005'],
               {'mode': 'realtime', 'use_sim_time': 'true'}),
    'gated': (1000, ['--wall-tick', '0.0005'], {'mode': 'realtime', 'use_sim_time': 'true'}),
    'wall': (200, ['--period', '0.1', '--tick', '0.02'],
             {'mode': 'realtime', 'control_period': 0.1}),
    'lockstep': (1000, ['--wall-tick', '0'],
                 {'mode': 'lockstep', 'use_sim_time': 'true', 'resend_timeout': 5.0}),
}


@pytest.mark.parametrize('mode', list(SETUPS))
def test_one_step_per_period(tmp_path, mode):
    periods, driver_args, params = SETUPS[mode]
    kids = Children(child_env(fresh_domain(), tmp_path), tmp_path)
    out = tmp_path / 'result.json'
    try:
        kids.start('learner', node_argv('learner_node', summary_path=tmp_path / 's.json',
                                        **params))
        driver = kids.start('driver', [sys.executable, str(DRIVER), '--mode', mode,
                                       '--periods', str(periods), '--out', str(out),
                                       *driver_args])
        wait_for(lambda: driver.poll() is not None, 120, what='the driver')
    finally:
        kids.close()
    result = json.loads(out.read_text())
    assert result.get('periods') == periods, (result, kids.log('learner'))
    assert result['twice'] == 0 and result['bad_claims'] == 0, result
    assert result['once'] >= 0.995 * periods, result
    summary = json.loads((tmp_path / 's.json').read_text())
    assert summary['steps'] >= 0.995 * periods


def test_a_stall_logs_stale_then_the_recovery(tmp_path):
    """Wall clock, the driver silent for 3 s: STALE, then "sensors back: fresh transition"."""
    kids = Children(child_env(fresh_domain(), tmp_path), tmp_path)
    out = tmp_path / 'result.json'
    try:
        kids.start('learner', node_argv('learner_node', mode='realtime', control_period=0.05,
                                        stale_timeout=1.0, summary_path=tmp_path / 's.json'))
        driver = kids.start('driver', [sys.executable, str(DRIVER), '--mode', 'wall',
                                       '--period', '0.05', '--tick', '0.01', '--periods', '600',
                                       '--stall-after', '2.0', '--stall', '3.0',
                                       '--out', str(out)])
        # The driver goes on for 25 s after the stall; stop 10 periods after the learner logs
        # the recovery, so the fresh transition has begun.
        wait_for(lambda: 'sensors back' in kids.log('learner') or driver.poll() is not None,
                 60, what='the recovery or the driver')
        time.sleep(0.5)
    finally:
        kids.close()
    log = kids.log('learner')
    assert 'STALE: no joint_states, wheel_encoder' in log, log
    assert log.index('sensors back: fresh transition') > log.index('STALE'), log
    summary = json.loads((tmp_path / 's.json').read_text())
    assert summary['counters']['stale_events'] == 1
    assert summary['counters']['held_periods'] >= 1  # the last command held while stale
    assert summary['fresh_transitions'] >= 2
