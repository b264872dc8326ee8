"""The learner's reward from a measure of progress: the wheel's pulses, or a pose's motion.

Sec. 5 rewards a step with the measuring wheel's pulses, clipped to [-128, 127]. A robot
without such a wheel measures its progress as a pose: odometry (nav_msgs/Odometry) or a
pose from motion capture or a marker tracker (geometry_msgs/PoseStamped). Either way a step's
reward is its progress in reward units, clipped:

* ``wheel_encoder``: units = pulses since the last step (:class:`WheelProgress`);
* ``odometry`` / ``pose``: units = d / ``progress_unit``, d the displacement (m) since the
  last step along the axis: ``x`` or ``y`` of the pose's frame, ``heading``, the robot's
  heading at the run's first pose, kept for the run, or ``body``, the robot's heading during
  the step (the mean of the two poses' headings), which is what a measuring wheel dragged
  behind the body counts (:class:`PoseProgress`). The default unit is the wheel's pulse
  (pi * 0.03 / 200 m), so rewards keep the scale of pulses.

``update(reading)`` returns the units since the last reading, or None: no baseline yet, or
a reading that must not become a reward (counted under ``problem``: a frame change, time
going backwards, a jump larger than ``max_jump`` m, a non-finite pose, a stale pose, no pose
at all; a jump of ``reposition`` m or more is the robot carried back into a camera's view,
counted as a reposition, not as bad input). The
reading then becomes the new baseline (or is dropped), so one glitch costs one transition
and never reaches the learner as a reward.
"""
from dataclasses import dataclass
import math

from btac_ros.control.contract import POSE as POSE_TOPIC, WHEEL_ENCODER
from btac_ros.control.encoder import EncoderTracker
from btac_ros.core.reward import clip_reward

# progress_source values: the wheel_encoder topic's pulses, odometry, a pose topic.
WHEEL, ODOMETRY, POSE = WHEEL_ENCODER.name, 'odometry', POSE_TOPIC.name
SOURCES = (WHEEL, ODOMETRY, POSE)
AXES = ('x', 'y', 'heading', 'body')

# Problem codes (counter names on /diagnostics) of a pose that gives no reward.
NON_FINITE_POSE = 'non_finite_pose'
FRAME_CHANGE = 'frame_change'
POSE_BACKWARDS = 'pose_time_backwards'
POSE_JUMP = 'pose_jump'
STALE_POSE = 'stale_pose'
MISSING_POSE = 'missing_pose'   # lockstep: no pose came for the observation
REPOSITION = 'repositions'      # carried back into view: a jump of progress_reposition m or more
ENCODER_JUMP = 'encoder_jump'
PROBLEMS = (NON_FINITE_POSE, FRAME_CHANGE, POSE_BACKWARDS, POSE_JUMP, STALE_POSE, MISSING_POSE,
            REPOSITION)
NOT_BAD = (REPOSITION,)         # counted, but not bad input


@dataclass(frozen=True)
class Pose:
    """A planar pose reading: stamp (ns), frame id, position (m) and yaw (rad)."""

    stamp: int
    frame: str
    x: float
    y: float
    yaw: float


def yaw_of(qx, qy, qz, qw):
    """Return the yaw (rad, about z) of a unit quaternion (x, y, z, w)."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


class WheelProgress:
    """Progress as the wheel's pulses (sec. 5): wrap-around handled, impossible jumps refused."""

    integer = True  # rewards are whole pulses

    def __init__(self, bits, max_pulses, metres_per_pulse):
        self.encoder = EncoderTracker(bits, max_pulses)
        self.metres_per_unit = float(metres_per_pulse)
        self.problem = None

    def reset(self):
        """Forget the baseline (a fresh transition follows)."""
        self.encoder.reset()

    def update(self, count):
        """Return the pulses since the last count, or None (no baseline, or a jump)."""
        jumps = self.encoder.jumps
        pulses = self.encoder.update(count)
        self.problem = ENCODER_JUMP if self.encoder.jumps != jumps else None
        return pulses


class PoseProgress:
    """Progress as a pose's displacement along an axis, in units of ``unit`` m."""

    integer = False

    def __init__(self, axis, unit, max_jump, reposition=math.inf):
        if axis not in AXES:
            raise ValueError(f'axis must be one of {AXES}, got {axis!r}')
        if not (unit > 0 and max_jump > 0):
            raise ValueError(f'unit and max_jump must be > 0, got {unit!r}, {max_jump!r}')
        self.axis, self.metres_per_unit, self.max_jump = axis, float(unit), float(max_jump)
        self.reposition = float(reposition)
        # x, y: fixed; heading: the first pose's; body: each step's (see update).
        self.direction = {'x': (1.0, 0.0), 'y': (0.0, 1.0), 'body': (1.0, 0.0)}.get(axis)
        self.previous = None
        self.problem = None

    def reset(self):
        """Forget the baseline (a fresh transition follows); the heading axis is kept."""
        self.previous = None

    def update(self, pose):
        """Return the units moved along the axis since the last pose, or None (``problem``)."""
        self.problem = None
        if pose is None:
            self.problem = MISSING_POSE
            self.previous = None
            return None
        if not all(map(math.isfinite, (pose.x, pose.y, pose.yaw))):
            self.problem = NON_FINITE_POSE
            return None
        previous, self.previous = self.previous, pose
        if self.direction is None:
            self.direction = (math.cos(pose.yaw), math.sin(pose.yaw))
        if previous is None:
            return None
        if pose.frame != previous.frame:
            self.problem = FRAME_CHANGE
        elif pose.stamp < previous.stamp:
            self.problem = POSE_BACKWARDS
        elif pose.stamp == previous.stamp:
            self.problem = STALE_POSE
        else:
            jump = math.hypot(pose.x - previous.x, pose.y - previous.y)
            if jump >= self.reposition:
                self.problem = REPOSITION
            elif jump > self.max_jump:
                self.problem = POSE_JUMP
        if self.problem is not None:
            return None
        dx, dy = pose.x - previous.x, pose.y - previous.y
        if self.axis == 'body':
            # Departure from sec. 5 for a robot without a wheel: the mean heading of the
            # step stands in for the direction the wheel rolls.
            hx = math.cos(previous.yaw) + math.cos(pose.yaw)
            hy = math.sin(previous.yaw) + math.sin(pose.yaw)
            norm = math.hypot(hx, hy) or 1.0
            return (dx * hx + dy * hy) / norm / self.metres_per_unit
        return (dx * self.direction[0] + dy * self.direction[1]) / self.metres_per_unit


def reward_of(progress, units, low, high):
    """Return the reward of ``units`` of progress clipped to [low, high] (sec. 5 for pulses)."""
    if progress.integer:
        return clip_reward(units, low, high)
    return max(float(low), min(float(high), float(units)))


def make_progress(cfg):
    """Return the progress measure of a LearnerConfig."""
    if cfg.progress_source == WHEEL:
        return WheelProgress(cfg.encoder_bits, cfg.max_pulses_per_step, cfg.metres_per_pulse)
    return PoseProgress(cfg.progress_axis, cfg.progress_unit, cfg.progress_max_jump,
                        cfg.progress_reposition)
