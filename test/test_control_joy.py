"""A person's hand through Joy messages, without ROS: mapping, edges, and the learner's acts."""
import numpy as np
import pytest

from btac_ros.control import joy
from btac_ros.control.clocking import NS
from btac_ros.control.learner_config import LearnerConfig
from btac_ros.control.learner_loop import LearnerLoop
from btac_ros.control.lockstep import make_tag, WHEEL_JOINT
from btac_ros.core.settings import ConfigError

JOINTS = ['joint1', 'joint2']
B, START, BACK, X, RB = 1, 7, 6, 2, 5


def buttons(*pressed):
    return [1 if i in pressed else 0 for i in range(11)]


def axes(**values):
    a = [0.0] * 8
    for name, v in values.items():
        a[{'joint': 6, 'target': 7}[name]] = v
    return a


class Log:
    def __init__(self):
        self.lines = []

    def __getattr__(self, level):
        return lambda text, **kw: self.lines.append((level, text))


def make(**kw):
    sent, relaxed, log = [], [], Log()
    loop = LearnerLoop(LearnerConfig(**kw), send=lambda cmd, label: sent.append((list(cmd),
                                                                                 label)),
                       learned=lambda r, d: None, log=log, relax=lambda: relaxed.append(1),
                       wall_ns=lambda: 0)
    loop.ready = True
    return loop, sent, relaxed, log


def observe(loop, k, count, angles=(0.0, 0.0)):
    """Lockstep observation k (stamp k periods) with the encoder count in the joint state."""
    loop.joint_state(k * 0.2, int(k * 0.2 * NS), [*JOINTS, WHEEL_JOINT], [*angles, float(count)])


def press(loop, t, *pressed, **axis):
    loop.joy_message(t, axes(**axis), buttons(*pressed))


# -- the mapping ---------------------------------------------------------------------------

def test_default_mapping_is_xpad_and_a_file_remaps(tmp_path):
    assert joy.JoyMapping() == joy.JoyMapping(estop=1, resume=7, pause=6, carry_back=2,
                                              intervene=5, joint_axis=6, target_axis=7)
    path = tmp_path / 'ps4.yaml'
    path.write_text('estop: 0\nresume: 9\n')
    assert joy.load_mapping(str(path)) == joy.JoyMapping(estop=0, resume=9)
    assert joy.load_mapping('') == joy.JoyMapping()


@pytest.mark.parametrize('text, words', [
    ('estp: 3\n', "'estp' is not a joy mapping parameter; did you mean 'estop'?"),
    ('estop: 7\n', "invalid parameter 'resume': button 7 is estop already"),
    ('estop: -1\n', "invalid parameter 'estop': must be a button or axis index >= 0"),
    ('estop: B\n', "invalid parameter 'estop': must be a button or axis index"),
    ('joint_axis: 7\n', "invalid parameter 'target_axis': axis 7 is joint_axis already"),
    ('estop: [1\n', 'not valid YAML at line 2'),
    ('- 1\n', 'a joy mapping is a mapping of action: index'),
])
def test_a_bad_mapping_file_is_one_line_naming_the_file(tmp_path, text, words):
    path = tmp_path / 'm.yaml'
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        LearnerConfig(joy_mapping=str(path))
    message = str(info.value)
    assert '\n' not in message and str(path) in message and words in message, message


def test_deadman_needs_a_joy_topic():
    with pytest.raises(ConfigError, match='joy_deadman'):
        LearnerConfig(joy_deadman=True, joy_topic='')


def test_edges_not_levels_make_events():
    pad = joy.JoyInput(joy.JoyMapping())
    assert pad.update(0.0, axes(), buttons(B)) == [joy.ESTOP]
    assert pad.update(0.05, axes(), buttons(B)) == []          # autorepeat: still held
    assert pad.update(0.1, axes(), buttons()) == []
    assert pad.update(0.2, axes(target=1.0), buttons(RB)) == [joy.INTERVENE_ON, joy.TARGET_UP]
    assert pad.update(0.3, axes(target=1.0), buttons(RB)) == []
    assert pad.update(0.4, axes(target=0.0, joint=-1.0), buttons(RB)) == [joy.JOINT_NEXT]
    assert pad.update(0.5, axes(), buttons()) == [joy.INTERVENE_OFF]
    assert pad.update(0.6, [], []) == []                        # short arrays are released
    assert not pad.stale(0.7, 0.5) and pad.stale(1.2, 0.5)


# -- the learner's acts ----------------------------------------------------------------------

def test_estop_sends_nothing_relaxes_once_and_resume_goes_on():
    loop, sent, relaxed, log = make(mode='realtime')
    loop.joint_state(0.0, 0, JOINTS, [0.0, 0.0])
    loop.encoder(0.0, 0, False)
    loop.tick(0.0, 0)
    assert len(sent) == 1
    press(loop, 0.1, B)
    assert relaxed == [1] and loop.estopped and loop.counters['estops'] == 1
    for k in range(1, 6):                                       # periods pass: nothing is sent
        loop.joint_state(k * 0.2, k * 200_000_000, JOINTS, [0.0, 0.0])
        loop.tick(k * 0.2, k * 200_000_000)
        loop.watch(k * 0.2, False)
    assert len(sent) == 1 and loop.status().level == 'WARN'
    assert 'e-stopped' in loop.status().message
    press(loop, 1.1)
    press(loop, 1.15, START)
    assert not loop.estopped
    loop.joint_state(1.2, 1_200_000_000, JOINTS, [0.0, 0.0])
    loop.tick(1.2, 1_200_000_000)
    assert len(sent) == 2 and sent[-1][1] == 'period:6'
    assert any('E-STOP (e-stop button)' in text for _, text in log.lines)


def test_estop_in_lockstep_keeps_the_observation_for_the_resume():
    loop, sent, _, _ = make(resend_timeout=0.1)
    observe(loop, 0, 0)
    press(loop, 0.1, B)
    observe(loop, 1, 3)
    loop.watch(5.0, True)                                       # no re-send while stopped
    assert len(sent) == 1
    press(loop, 5.1)
    press(loop, 5.2, START)                                     # the waiting one is answered
    assert len(sent) == 2 and sent[-1][1] == make_tag(int(0.2 * NS))


def test_deadman_runs_only_while_held_and_a_silent_pad_stops():
    loop, sent, relaxed, _ = make(joy_deadman=True, joy_timeout=0.5)
    assert loop.estopped and 'the deadman button held on joy (joy_deadman)' in loop.waiting(1)
    observe(loop, 0, 0)
    assert sent == []                                           # not held yet
    press(loop, 0.1, B)                                         # held: runs
    assert len(sent) == 1
    observe(loop, 1, 2)
    assert len(sent) == 2
    press(loop, 0.3)                                            # released: stopped
    assert loop.estopped and relaxed == [1]
    observe(loop, 2, 4)
    assert len(sent) == 2
    press(loop, 0.5, B)
    assert len(sent) == 3
    loop.watch(0.9, True)                                       # 0.4 s: still fine
    assert not loop.estopped
    loop.watch(1.1, True)                                       # 0.6 s without a message
    assert loop.estopped and relaxed == [1, 1] and loop.counters['estops'] == 2


def test_pause_toggles_learning():
    loop, _, _, _ = make()
    press(loop, 0.0, BACK)
    assert not loop.ctl.learning
    press(loop, 0.1)
    press(loop, 0.2, BACK)
    assert loop.ctl.learning


def test_carry_back_holds_and_its_move_is_no_reward():
    loop, sent, _, _ = make()
    rewards = []
    loop.learned = lambda r, d: rewards.append(r)
    for k, count in enumerate((0, 5, 10)):
        observe(loop, k, count)
    distance = loop.ctl.distance_m
    press(loop, 1.0, X)                                         # picked up
    observe(loop, 3, -400)                                      # the wheel dragged back
    observe(loop, 4, -900)
    assert sent[-1][0] == sent[-3][0]                           # the last command held
    press(loop, 1.5)
    press(loop, 1.6, X)                                         # put down
    observe(loop, 5, -900)
    observe(loop, 6, -894)
    assert rewards == [5, 5, 6] and loop.counters['carry_backs'] == 1
    assert loop.ctl.distance_m == pytest.approx(distance + 6 * loop.ctl.progress.metres_per_unit)


def test_intervention_executes_the_persons_targets_and_learns_along_them():
    loop, sent, _, log = make(positions=8)
    observe(loop, 0, 0)
    start = loop.ctl.action_indices(loop.ctl.action)
    press(loop, 0.1, RB)                                        # the person drives
    assert loop.person == start
    press(loop, 0.2, RB, target=1.0)                            # joint1 one up
    press(loop, 0.3, RB)
    press(loop, 0.4, RB, joint=-1.0)                            # next joint
    press(loop, 0.5, RB, target=-1.0)                           # joint2 one down
    goal = [min(start[0] + 1, 7), max(start[1] - 1, 0)]
    assert loop.person == goal
    theta = loop.ctl.agent.state_dict()['theta'].copy()
    observe(loop, 1, 10)                                        # progress 10: delta > 0
    angles = np.linspace(-0.5, 0.5, 8)
    assert sent[-1][0] == pytest.approx([angles[goal[0]], angles[goal[1]]])
    assert loop.ctl.action_indices(loop.ctl.action) == goal
    observe(loop, 2, 30, angles=sent[-1][0])                    # learns from that transition
    assert loop.counters['human_steps'] == 2
    assert not np.array_equal(theta, loop.ctl.agent.state_dict()['theta'])
    press(loop, 0.6)
    assert loop.person is None
    assert any('intervening: the d-pad drives joint joint2' in t for _, t in log.lines)
