"""The learner node's decisions without ROS: readiness, lockstep, periods, holds, re-sends."""
import dataclasses

import pytest

from btac_ros.control.clocking import NS
from btac_ros.control.learner_config import LearnerConfig
from btac_ros.control.learner_loop import LearnerLoop, PERIOD_PREFIX
from btac_ros.control.lockstep import make_tag, WHEEL_JOINT
from btac_ros.control.status import Throttle
from btac_ros.control import contract as c

JOINTS = ['joint1', 'joint2']


class Log:
    def __init__(self):
        self.lines = []

    def info(self, text):
        self.lines.append(('info', text))

    def warning(self, text):
        self.lines.append(('warning', text))

    def error(self, text):
        self.lines.append(('error', text))


WALL = [0]  # the fake wall clock (ns) of the realtime retries


def make(**kw):
    sent, learned, log = [], [], Log()
    cfg = LearnerConfig(**kw)
    loop = LearnerLoop(cfg, send=lambda cmd, label: sent.append((list(cmd), label)),
                       learned=lambda r, d: learned.append((r, d, loop.done)), log=log,
                       wall_ns=lambda: WALL[0])
    return loop, sent, learned, log


def observe(loop, t, stamp_s, count, angles=(0.0, 0.0)):
    """One lockstep observation: the joint state with the encoder count as a joint."""
    loop.joint_state(t, int(stamp_s * NS), [*JOINTS, WHEEL_JOINT], [*angles, float(count)])


def test_nothing_is_sent_before_the_command_topic_matched():
    loop, sent, _, _ = make()
    observe(loop, 0.0, 0.0, 0)
    assert sent == []
    loop.ready = True
    loop.lockstep_step(0.01)                      # the waiting observation is answered
    assert len(sent) == 1 and sent[0][1] == make_tag(0)


def test_lockstep_steps_once_per_new_observation_and_counts_duplicates():
    loop, sent, learned, _ = make()
    loop.ready = True
    observe(loop, 0.0, 0.0, 0)
    observe(loop, 0.1, 0.2, 7)
    assert [label for _, label in sent] == [make_tag(0), make_tag(int(0.2 * NS))]
    assert learned[0][0] == 7 and loop.ctl.step_count == 1
    observe(loop, 0.2, 0.2, 7)                    # the simulator's re-publication
    assert len(sent) == 2 and loop.counters['duplicate_joint_states'] == 1
    observe(loop, 0.3, 0.1, 9)                    # time went back: a restarted simulator
    assert loop.counters['time_backwards'] == 1 and loop.ctl.step_count == 1


def test_lockstep_resends_the_last_command_after_the_timeout():
    loop, sent, _, _ = make(resend_timeout=0.25)
    loop.ready = True
    observe(loop, 0.0, 0.0, 0)
    t_sent = loop.command_sent_at
    loop.watch(t_sent + 0.1, False)
    assert len(sent) == 1
    loop.watch(t_sent + 0.3, False)
    assert sent[1] == sent[0] and loop.counters['resent_commands'] == 1


def test_bad_joint_states_are_counted_logged_once_and_skipped():
    loop, sent, _, log = make()
    loop.ready = True
    loop.joint_state(0.0, 0, JOINTS, [0.0])
    loop.joint_state(0.0, 0, ['joint1', 'joint1'], [0.0, 0.0])
    loop.joint_state(0.0, 0, JOINTS, [9.0, 0.0])
    assert sent == [] and loop.counters['wrong_length'] == 1
    assert loop.counters['duplicate_joint'] == 1 and loop.counters['out_of_limits'] == 1
    assert sum(kind == 'warning' for kind, _ in log.lines) == 1   # throttled


def realtime(**kw):
    loop, sent, learned, log = make(mode='realtime', control_period=0.2, **kw)
    loop.ready = True
    return loop, sent, learned, log


def test_realtime_steps_each_period_once_on_the_sample_at_its_start():
    loop, sent, learned, _ = realtime()
    loop.joint_state(0.0, 0, JOINTS, [0.0, 0.0])
    loop.encoder(0.0, 100, sim_time=False)
    loop.tick(0.01, int(0.01 * NS))               # period 0
    loop.tick(0.05, int(0.05 * NS))               # still period 0: nothing more
    assert [label for _, label in sent] == [f'{PERIOD_PREFIX}0']
    loop.joint_state(0.19, int(0.19 * NS), JOINTS, [0.0, 0.0])
    loop.encoder(0.19, 112, sim_time=False)
    loop.tick(0.21, int(0.21 * NS))               # period 1
    assert sent[-1][1] == f'{PERIOD_PREFIX}1' and learned[0][0] == 12


def test_realtime_retries_a_period_without_data_when_the_data_comes():
    loop, sent, _, _ = realtime()
    loop.tick(0.0, 0)
    assert sent == [] and loop.retry
    loop.joint_state(0.0, 0, JOINTS, [0.0, 0.0])
    WALL[0] = int(0.01 * NS)
    loop.encoder(0.01, 5, sim_time=False)         # the encoder completes the sample
    assert [label for _, label in sent] == [f'{PERIOD_PREFIX}0'] and not loop.retry


def test_realtime_holds_the_last_command_while_stale_and_refuses_old_data():
    loop, sent, learned, log = realtime(stale_timeout=1.0)
    loop.joint_state(0.0, 0, JOINTS, [0.0, 0.0])
    loop.encoder(0.0, 0, sim_time=False)
    loop.tick(0.0, 0)
    held = sent[-1][0]
    loop.tick(2.0, 2 * NS)                         # 2 s without sensors: STALE
    assert loop.watchdog.state == 'STALE' and loop.counters['held_periods'] == 1
    assert sent[-1] == (held, f'{PERIOD_PREFIX}10')
    assert any('STALE' in text for _, text in log.lines)
    loop.joint_state(2.1, int(2.1 * NS), JOINTS, [0.0, 0.0])
    WALL[0] = int(2.1 * NS)
    loop.encoder(2.1, 3, sim_time=False)           # period 10 was held: done already
    assert len(sent) == 2
    loop.joint_state(2.2, int(2.2 * NS), JOINTS, [0.0, 0.0])
    WALL[0] = int(2.21 * NS)
    loop.encoder(2.21, 4, sim_time=False)          # back: period 11, the retried one
    assert sent[-1][1] == f'{PERIOD_PREFIX}11' and len(sent) == 3
    assert learned == [] and loop.ctl.fresh_starts == 2


def test_max_steps_sets_done_before_the_last_learned_callback():
    loop, _, learned, _ = make(max_steps=2)
    loop.ready = True
    for k in range(3):
        observe(loop, k * 0.1, k * 0.2, 3 * k)
    assert [done for *_, done in learned] == [False, True] and loop.done


def test_live_changes_are_validated_and_taken_at_the_next_step():
    loop, _, _, log = make()
    assert loop.propose({'alpha_pi': -1.0})[0] is False
    ok, _ = loop.propose({'alpha_pi': 1, 'joints': ['x']})   # read-only names are ignored
    assert ok and loop.ctl.agent.alpha_pi != 1.0
    loop.ready = True
    observe(loop, 0.0, 0.0, 0)
    assert loop.ctl.agent.alpha_pi == 1.0 and loop.cfg.alpha_pi == 1.0
    assert loop.cfg.joints == ('joint1', 'joint2') and loop.counters['parameter_changes'] == 1


def test_every_attribute_is_set_in_init():
    loop, *_ = make(checkpoint_path='', steps_csv='')
    before = set(vars(loop))
    loop.ready = True
    for k in range(5):
        observe(loop, k * 0.1, k * 0.2, k)
    loop.watch(10.0, False)
    loop.status()
    assert set(vars(loop)) == before


def test_throttle_allows_one_line_per_kind_per_period():
    now = [0.0]
    throttle = Throttle(5.0, clock=lambda: now[0])
    assert throttle.due('a') and not throttle.due('a') and throttle.due('b')
    now[0] = 5.0
    assert throttle.due('a')


def test_status_says_what_the_learner_waits_for():
    loop, *_ = make()
    assert loop.status().message == 'waiting for the command topic to match'
    loop.ready = True
    assert loop.status().level == 'OK'
    assert dataclasses.asdict(loop.status())['values']['step'] == 0


@pytest.mark.parametrize('mode', ['lockstep', 'realtime'])
def test_the_summary_counts_what_the_run_did(mode):
    loop, *_ = make(mode=mode)
    info = loop.summary()
    assert info['steps'] == 0 and info['joints'] == JOINTS and info['parameters_finite']


def test_realtime_learns_from_the_newest_pose_and_counts_a_stale_one():
    from btac_ros.control.progress import Pose
    loop, sent, learned, _ = realtime(progress_source=c.POSE.name, progress_unit=0.001)
    assert set(loop.watchdog.last) == {c.JOINT_STATES.name, c.POSE.name}
    for k, x in enumerate((0.0, 0.003)):
        t = k * 0.2
        loop.joint_state(t, int(t * NS), JOINTS, [0.0, 0.0])
        loop.pose(t, Pose(int(t * NS), 'floor', x, 0.0, 0.0), sim_time=False)
        loop.tick(t + 0.01, int((t + 0.01) * NS))
    assert learned[0][0] == pytest.approx(3.0) and loop.ctl.distance_m == pytest.approx(0.003)
    loop.joint_state(0.4, int(0.4 * NS), JOINTS, [0.0, 0.0])   # no new pose this period
    loop.tick(0.41, int(0.41 * NS))
    assert loop.counters['stale_pose'] == 1 and len(learned) == 1


def test_lockstep_answers_an_observation_whose_pose_never_comes():
    from btac_ros.control.progress import Pose
    loop, sent, learned, _ = make(progress_source=c.POSE.name, resend_timeout=0.2)
    loop.ready = True
    for k in range(2):
        loop.joint_state(k * 0.1, k * NS, JOINTS, [0.0, 0.0])
        loop.pose(k * 0.1, Pose(k * NS, 'floor', 0.001 * k, 0.0, 0.0), False)
    assert len(sent) == 2 and len(learned) == 1
    loop.joint_state(0.3, 2 * NS, JOINTS, [0.0, 0.0])       # a frame without the marker
    loop.watch(0.35, False)
    assert len(sent) == 2                                   # still waiting for the pose
    loop.watch(0.45, False)
    assert sent[-1][1] == make_tag(2 * NS) and loop.counters['missing_pose'] == 1
    assert len(learned) == 1                                # no reward: a fresh transition


def test_lockstep_waits_for_the_first_pose_however_long_it_takes():
    loop, sent, _, _ = make(progress_source=c.POSE.name, resend_timeout=0.2)
    loop.ready = True
    loop.joint_state(0.0, 0, JOINTS, [0.0, 0.0])       # the pose stream not matched yet
    loop.watch(5.0, False)
    assert sent == [] and loop.counters['missing_pose'] == 0


def driver_state(loop, t, stamp_s):
    """Send a driver's joint state: no lockstep count, stamped with its own clock."""
    loop.joint_state(t, int(stamp_s * NS), JOINTS, [0.0, 0.0])


def test_lockstep_stops_on_a_driver_and_sends_no_more(tmp_path):
    loop, sent, _, _ = make(checkpoint_path=str(tmp_path / 'c.npz'))
    loop.ready = True
    for k in range(10):
        driver_state(loop, k * 0.02, k * 0.02)
        loop.encoder(k * 0.02, 0, False)
    assert loop.failure is not None and 'a driver needs mode: realtime' in loop.failure
    assert loop.done and len(sent) <= 2
    n = len(sent)
    loop.watch(10.0, False)          # no re-send after the stop
    loop.close()
    assert len(sent) == n and not (tmp_path / 'c.npz').exists()
    assert loop.exit_line().endswith('not written')


def test_waiting_names_what_is_missing_until_the_first_step():
    loop, _, _, _ = make()
    assert loop.waiting(0) == ['forward_position_controller/commands to have 1 '
                               'subscription(s) (has 0)', 'a message on joint_states',
                               'a message on wheel_encoder']
    loop.ready = True
    observe(loop, 0.0, 0.0, 0)       # the count is in the joint state: both streams there
    assert loop.waiting(1) == []


def test_exit_line_says_steps_distance_checkpoint_and_counters(tmp_path):
    loop, _, _, _ = make(checkpoint_path=str(tmp_path / 'c.npz'))
    loop.ready = True
    for k in range(4):
        observe(loop, k * 0.2, k * 0.2, 5 * k)
    observe(loop, 1.0, 0.6, 15)      # a duplicate
    loop.close()
    line = loop.exit_line()
    assert line.startswith(f'stopped after 3 steps, {loop.ctl.distance_m:.3f} m; checkpoint ')
    assert f'{tmp_path / "c.npz"} (step 3)' in line
    assert "counters {'duplicate_joint_states': 1}" in line
