"""A person's demonstration through the learner's own loop, in process (no ROS).

:func:`demonstrated_life` runs the learner node's :class:`~btac_ros.control.learner_loop.
LearnerLoop` in lockstep on a :class:`~btac_ros.robots.crawler.CrawlerSim`: for the first
``human_steps`` steps a scripted person holds RB and drives the robot's reference gait with
the d-pad, through the same Joy messages a gamepad sends (:func:`btac_ros.control.joy.
presses`); then the learner goes on alone. ``benchmarks/bench_hands_on.py`` and the tests
compare it with a life of the same seed and no demonstration.
"""
import numpy as np

from btac_ros.control import joy
from btac_ros.control.learner_loop import LearnerLoop
from btac_ros.control.lockstep import WHEEL_JOINT
from btac_ros.cli.robot_life import life_seeds, robot_config
from btac_ros.robots.models import model

NS = 1_000_000_000


class _Quiet:
    def __getattr__(self, level):
        return lambda text, **kw: None


def demonstrated_life(robot: str, seed: int, human_steps: int, steps: int) -> np.ndarray:
    """Return the cumulative wheel pulses after each of ``steps`` steps (int64[steps])."""
    from btac_ros.robots.crawler import CrawlerSim
    cfg = robot_config(robot, seed=life_seeds(seed)[1])
    gait = model(robot).gait
    sent = []
    loop = LearnerLoop(cfg, send=lambda command, label: sent.append(command),
                       learned=lambda r, d: None, log=_Quiet())
    loop.ready = True
    rb = [0] * 11
    rb[cfg.joy.intervene] = 1
    period = cfg.control_period
    out = np.empty(steps, dtype=np.int64)
    with CrawlerSim(robot, control_period=period, seed=life_seeds(seed)[0]) as sim:
        count0 = sim.encoder_count()
        names = [*sim.joint_names, WHEEL_JOINT]
        for k in range(steps):
            t = k * period
            if k == 0 and human_steps:
                loop.joy_message(t, [0.0] * 8, rb)
            if k < human_steps:
                for axes, buttons in joy.presses(cfg.joy, loop.person, loop.person_joint,
                                                 gait[k % len(gait)]):
                    loop.joy_message(t, axes, buttons)
            elif k == human_steps and human_steps:
                loop.joy_message(t, [0.0] * 8, [0] * 11)  # RB let go: the learner alone
            n = len(sent)
            loop.joint_state(t, round(t * NS), names,
                             [*sim.joint_positions(), float(sim.encoder_count())])
            if len(sent) != n + 1:
                raise RuntimeError(f'step {k}: the learner sent {len(sent) - n} commands')
            sim.step_period(np.array(sent[-1]))
            out[k] = sim.encoder_count() - count0
    return out
