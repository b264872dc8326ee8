"""Progress as the reward: the wheel's pulses, or a pose's displacement along an axis."""
import math

import pytest

from btac_ros.control import progress as pg
from btac_ros.control.controller import LearningController
from btac_ros.control.learner_config import LearnerConfig, PULSE_M
from btac_ros.control.lockstep import ObservationPairer
from btac_ros.control import contract as c

NS = 10**9


def pose(t, x, y, yaw=0.0, frame=c.ODOM_FRAME):
    return pg.Pose(int(t * NS), frame, x, y, yaw)


def test_the_default_unit_is_the_wheels_pulse():
    # pi * 0.03 m / 200 pulses (sec. 5): a pose reward keeps the scale of pulses.
    assert PULSE_M == pytest.approx(math.pi * 0.03 / 200)
    assert LearnerConfig().progress_unit == PULSE_M


@pytest.mark.parametrize('axis, moves, expected', [
    ('x', [(0.0, 0.0), (0.01, 0.005)], 10.0),          # 1 cm along x in 1 mm units
    ('y', [(0.0, 0.0), (0.01, 0.005)], 5.0),
    ('x', [(0.0, 0.0), (-0.002, 0.0)], -2.0),          # backwards: a negative reward
])
def test_pose_units_are_the_displacement_along_the_axis(axis, moves, expected):
    prog = pg.PoseProgress(axis, unit=0.001, max_jump=0.1)
    (x0, y0), (x1, y1) = moves
    assert prog.update(pose(0.0, x0, y0)) is None        # the first pose is the baseline
    assert prog.update(pose(0.2, x1, y1)) == pytest.approx(expected)


def test_the_heading_axis_is_the_first_poses_heading_kept_for_the_run():
    prog = pg.PoseProgress('heading', unit=0.001, max_jump=0.1)
    prog.update(pose(0.0, 1.0, 1.0, yaw=math.pi / 2))    # facing +y
    prog.update(pose(0.2, 1.0, 1.01, yaw=math.pi))       # it turns; the axis does not
    assert prog.problem is None
    prog.reset()                                          # a fresh transition
    prog.update(pose(0.4, 1.0, 1.01, yaw=math.pi))
    assert prog.update(pose(0.6, 0.99, 1.03, yaw=math.pi)) == pytest.approx(20.0)


def test_the_body_axis_follows_the_robots_heading_as_a_wheel_would():
    prog = pg.PoseProgress('body', unit=0.001, max_jump=0.1)
    prog.update(pose(0.0, 0.0, 0.0, yaw=math.pi / 2))
    assert prog.update(pose(0.2, 0.0, 0.01, yaw=math.pi / 2)) == pytest.approx(10.0)
    # Turning from +y to -x while moving along the diagonal: the mean heading is that way.
    assert prog.update(pose(0.4, -0.01, 0.02, yaw=math.pi)) == pytest.approx(
        math.hypot(0.01, 0.01) * 1000)
    assert prog.update(pose(0.6, 0.0, 0.02, yaw=math.pi)) == pytest.approx(-10.0)


@pytest.mark.parametrize('second, problem', [
    (pose(0.2, 0.5, 0.0), pg.POSE_JUMP),                 # 0.5 m in one step: impossible
    (pose(0.2, 0.01, 0.0, frame='map'), pg.FRAME_CHANGE),
    (pose(0.0, 0.01, 0.0), pg.STALE_POSE),               # no new pose since the last step
    (pose(-0.2, 0.01, 0.0), pg.POSE_BACKWARDS),
    (pose(0.2, math.nan, 0.0), pg.NON_FINITE_POSE),
    (pose(0.2, 0.01, 0.0, yaw=math.inf), pg.NON_FINITE_POSE),
])
def test_bad_poses_give_no_reward_and_say_why(second, problem):
    prog = pg.PoseProgress('x', unit=0.001, max_jump=0.1)
    prog.update(pose(0.0, 0.0, 0.0))
    assert prog.update(second) is None and prog.problem == problem
    if problem != pg.NON_FINITE_POSE:                     # it is the new baseline
        assert prog.update(pg.Pose(second.stamp + NS, second.frame, second.x + 0.001,
                                   second.y, 0.0)) == pytest.approx(1.0)


def test_a_quaternion_gives_its_yaw():
    half = math.radians(30) / 2
    assert pg.yaw_of(0.0, 0.0, math.sin(half), math.cos(half)) == pytest.approx(
        math.radians(30))
    assert pg.yaw_of(0.0, 0.0, 0.0, 1.0) == 0.0


def test_rewards_are_clipped_pulses_or_clipped_units():
    wheel = pg.WheelProgress(32, 1000, PULSE_M)
    assert pg.reward_of(wheel, 300, -128, 127) == 127 and isinstance(
        pg.reward_of(wheel, 5, -128, 127), int)
    prog = pg.PoseProgress('x', unit=0.001, max_jump=0.1)
    assert pg.reward_of(prog, 12.5, -128, 127) == 12.5
    assert pg.reward_of(prog, -400.0, -128, 127) == -128.0


def test_the_controller_learns_from_a_pose_and_counts_its_distance_in_metres():
    cfg = LearnerConfig(progress_source='odometry', progress_unit=0.001)
    ctl = LearningController(cfg)
    _, reward, _ = ctl.act(pose(0.0, 0.0, 0.0), (0.0, 0.0))
    assert reward is None                                  # fresh transition
    _, reward, units = ctl.act(pose(0.2, 0.004, 0.0), (0.0, 0.0))
    assert reward == pytest.approx(4.0) and ctl.distance_m == pytest.approx(0.004)
    _, reward, _ = ctl.act(pose(0.4, 0.2, 0.0), (0.0, 0.0))  # a jump: no reward
    assert reward is None and ctl.progress.problem == pg.POSE_JUMP
    _, reward, _ = ctl.act(pose(0.6, 0.9, 0.0), (0.0, 0.0))  # carried back into view
    assert reward is None and ctl.progress.problem == pg.REPOSITION
    _, reward, _ = ctl.act(None, (0.0, 0.0))                 # no pose came: fresh start
    assert reward is None and ctl.progress.problem == pg.MISSING_POSE
    assert ctl.distance_m == pytest.approx(0.004)


def test_lockstep_pairs_a_pose_with_the_joint_state_of_its_stamp():
    pairer = ObservationPairer()
    pairer.on_joint_state(5, 'angles5')
    pairer.on_encoder('pose4', stamp=4)                    # an old pose: not this step's
    assert pairer.pop() is None
    pairer.on_encoder('pose5', stamp=5)
    assert pairer.pop() == (5, 'angles5', 'pose5', False)
    pairer.on_encoder('pose6', stamp=6)                    # the pose came first
    pairer.on_joint_state(6, 'angles6')
    assert pairer.pop() == (6, 'angles6', 'pose6', False)


@pytest.mark.parametrize('field, value', [('progress_source', 'gps'), ('progress_axis', 'z'),
                                          ('progress_unit', 0.0), ('progress_max_jump', -1.0),
                                          ('progress_topic', 3)])
def test_bad_progress_settings_name_the_field(field, value):
    with pytest.raises(ValueError, match=f"'{field}'"):
        LearnerConfig(**{field: value})


def test_the_progress_topic_defaults_to_the_contracts():
    assert LearnerConfig().progress_topic_name is None
    assert LearnerConfig(progress_source='odometry').progress_topic_name == c.ODOM.name
    assert LearnerConfig(progress_source=pg.POSE).progress_topic_name == c.POSE.name
    assert LearnerConfig(progress_source=pg.POSE, progress_topic='mocap/robot1'
                         ).progress_topic_name == 'mocap/robot1'
