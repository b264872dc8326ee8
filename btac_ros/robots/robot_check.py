"""``btac robot-file check``: drop a robot on the floor, let it settle, sweep its joints, walk it.

:func:`check_robot` builds the robot's :class:`~btac_ros.robots.crawler.CrawlerSim`, rests it
at the middle of every joint's range and measures what a person bringing a new URDF needs to
know before learning on it: the body's height and tilt, the links on the floor, whether each
servo reaches both ends of its range under ``max_torque`` (on the floor, the others held at
the middle), and the distance of random steps and of the gait. A robot that falls over, sinks
into the floor or explodes raises :class:`RobotCheckError` with the cause.
"""
from dataclasses import dataclass, field
import math

import numpy as np

from btac_ros.robots.wheel import CM_PER_PULSE

SETTLE_S = 1.0        # s of physics at the middle pose, after the crawler's own settling
SWEEP_S = 1.0         # s to let a joint move to one end of its range
REACH_TOL = 0.1       # a joint reaches a limit within this fraction of its range
FALLEN_DEG = 60.0     # a base tilted more than this has fallen over
SINK_M = 0.01         # a contact deeper than this is sinking into the floor
MAX_SPEED = 10.0      # m/s: a base faster than this has exploded


class RobotCheckError(ValueError):
    """The robot cannot learn as it is: the message names the cause (one line)."""


@dataclass
class CheckReport:
    """What :func:`check_robot` measured (lengths in m, angles in rad, distances in cm)."""

    height: float
    tilt_deg: float
    floor_links: tuple
    reach: list = field(default_factory=list)   # (joint, low reached, high reached, lo, hi)
    random_cm: float = 0.0
    gait_cm: float = None
    deepest_mm: float = 0.0                     # the deepest floor contact seen

    def lines(self, name, steps):
        """Return the printed report."""
        out = [f'robot {name}: at rest on the floor, base {self.height * 100:.1f} cm high, '
               f'tilted {self.tilt_deg:.1f} deg; on the floor: '
               f'{", ".join(self.floor_links) or "nothing"}',
               f'joint sweep under max_torque (reached = within {REACH_TOL:.0%} of the range):']
        for joint, low_ok, high_ok, low, high in self.reach:
            out.append(f'  {joint:16s} low {"reached" if low_ok else "NOT reached"} '
                       f'({low:+.3f} rad), high {"reached" if high_ok else "NOT reached"} '
                       f'({high:+.3f} rad)')
        if not all(r[1] and r[2] for r in self.reach):
            out.append('  (not reached: the floor or another link blocks it, as a foot that '
                       'presses down, or max_torque is too low for the load)')
        out.append(f'{steps} random steps: {self.random_cm:.1f} cm; deepest floor contact '
                   f'{self.deepest_mm:.1f} mm (more than {SINK_M * 1000:g} mm is sinking)')
        out.append(f'{steps} gait steps: ' + ('no gait' if self.gait_cm is None else
                                              f'{self.gait_cm:.1f} cm'))
        return out


def _base_state(pb, sim):
    cid, body = sim.client
    pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=cid)
    linear, _ = pb.getBaseVelocity(body, physicsClientId=cid)
    return np.array(pos), orn, np.array(linear)


def check_physics(pb, sim, what):
    """Return the deepest floor contact (m); RobotCheckError if it exploded or sinks.

    Exploded: a NaN pose or a base faster than MAX_SPEED; sinking: a contact deeper than
    SINK_M or the base below the floor.
    """
    pos, orn, linear = _base_state(pb, sim)
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(orn))):
        raise RobotCheckError(f'{what}: the simulation exploded (the base pose is NaN)')
    speed = float(np.linalg.norm(linear))
    if speed > MAX_SPEED:
        raise RobotCheckError(f'{what}: the simulation exploded (base speed {speed:.1f} m/s '
                              f'> {MAX_SPEED:g}): check the masses, inertias and joint limits')
    cid, body = sim.client
    contacts = pb.getContactPoints(body, sim.floor, physicsClientId=cid)
    deepest = min((c[8] for c in contacts), default=0.0)
    if deepest < -SINK_M or pos[2] < -SINK_M:
        how = f'{-deepest * 1000:.0f} mm deep' if deepest < -SINK_M else \
            f'the base {-pos[2] * 1000:.0f} mm below it'
        raise RobotCheckError(f'{what}: the robot sinks into the floor ({how}): check its '
                              'collision shapes, masses and max_torque')
    return -deepest


def tilt_deg(pb, orn):
    """Return the angle (deg) between the base's z axis and the world's."""
    z = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 2]
    return math.degrees(math.acos(max(-1.0, min(1.0, z[2]))))


def floor_links(pb, sim):
    """Return the names of the links touching the floor."""
    cid, body = sim.client
    names = {-1: pb.getBodyInfo(body, physicsClientId=cid)[0].decode()}
    for j in range(pb.getNumJoints(body, physicsClientId=cid)):
        names[j] = pb.getJointInfo(body, j, physicsClientId=cid)[12].decode()
    touching = {c[3] for c in pb.getContactPoints(body, sim.floor, physicsClientId=cid)}
    return tuple(names[i] for i in sorted(touching))


def _run(sim, targets, seconds, what):
    """Hold ``targets`` for ``seconds``; return the deepest floor contact (m)."""
    import pybullet as pb
    sim.set_targets(targets)
    deepest = 0.0
    for _ in range(max(1, int(round(seconds / sim.control_period)))):
        sim.advance(sim.substeps_per_period)
        deepest = max(deepest, check_physics(pb, sim, what))
    return deepest


def check_robot(robot, steps=300, seed=0):
    """Return the :class:`CheckReport` of ``robot`` (RobotCheckError: it cannot learn)."""
    from btac_ros.robots.crawler import CrawlerSim  # first: it imports pybullet quietly
    from btac_ros.robots.gaits import run_gait
    import pybullet as pb
    with CrawlerSim(robot, seed=seed) as sim:
        middle = np.full(sim.n_joints, (sim.servo.positions - 1) // 2)
        sim.reset(start_index=middle)
        mid = sim.index_angles(middle)
        deepest = max(check_physics(pb, sim, 'at rest'), _run(sim, mid, SETTLE_S, 'at rest'))
        pos, orn, _ = _base_state(pb, sim)
        tilt = tilt_deg(pb, orn)
        if tilt > FALLEN_DEG:
            raise RobotCheckError(f'at rest: the robot falls over (tilted {tilt:.0f} deg > '
                                  f'{FALLEN_DEG:g}): check its base link, masses and '
                                  'joint_low / joint_high')
        report = CheckReport(float(pos[2]), tilt, floor_links(pb, sim))
        low, high = sim.joint_limits
        for j, joint in enumerate(sim.joint_names):
            reached = []
            for end in (low[j], high[j]):
                targets = mid.copy()
                targets[j] = end
                deepest = max(deepest, _run(sim, targets, SWEEP_S, f'sweep of {joint}'))
                q = float(sim.joint_positions()[j])
                reached += [abs(q - end) <= REACH_TOL * (high[j] - low[j]), q]
            _run(sim, mid, SWEEP_S, f'sweep of {joint}')
            report.reach.append((joint, reached[0], reached[2], reached[1], reached[3]))
        sim.reset(seed=seed)
        rng = np.random.default_rng(seed)
        count0 = sim.encoder_count()
        for _ in range(steps):
            sim.step_period(sim.index_angles(rng.integers(0, sim.servo.positions,
                                                          sim.n_joints)))
            deepest = max(deepest, check_physics(pb, sim, 'random steps'))
        report.random_cm = (sim.encoder_count() - count0) * CM_PER_PULSE
        if sim.model.gait:
            report.gait_cm = float(run_gait(sim, steps, seed=seed)[-1]) * CM_PER_PULSE
            deepest = max(deepest, check_physics(pb, sim, 'gait'))
        report.deepest_mm = deepest * 1000.0
    return report
