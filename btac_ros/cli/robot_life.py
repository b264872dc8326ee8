"""One learner life on one simulated robot, through the learner node's own controller.

``btac pretrain`` and ``btac robot`` with ``scratch`` / ``pretrained`` run the learner as the
ROS node does (:class:`btac_ros.control.controller.LearningController`: the same state
coding, reward, tree layout, checkpoint loading, pretrained exploration and transfer check),
stepping a :class:`btac_ros.robots.crawler.CrawlerSim` in this process, without ROS. So a
checkpoint measured here is the file the node loads, and loads the same way.
"""
import numpy as np

from btac_ros.control.checkpoint import load_checkpoint
from btac_ros.control.controller import LearningController
from btac_ros.control.learner_config import LearnerConfig
from btac_ros.core.settings import split_seed
from btac_ros.robots.models import model


def robot_config(robot, **overrides):
    """Return the :class:`LearnerConfig` of the learner node on simulated ``robot``.

    The robot's joints, limits, positions and tree layout, as ``config/robot_<name>.yaml``
    and ``btac graph`` give them; ``overrides`` (seed, rates, ...) on top.
    """
    values = model(robot).learner_values()
    return LearnerConfig(**{k: tuple(v) if isinstance(v, list) else v
                            for k, v in values.items()}, **overrides)


def life_seeds(seed):
    """Return (start-pose seed, learner seed) of one life (:func:`split_seed`).

    The learner seed is kept below 2^31, as the published pretraining and hands-on figures
    were measured with (``btac graph`` passes the whole word; the streams differ there).
    """
    pose, learner = split_seed(seed)
    return pose, int(learner.generate_state(1)[0] % 2 ** 31)


def make_controller(robot, seed, *, checkpoint=None, params=None, **overrides):
    """Return a LearningController for ``robot`` seeded by ``seed``'s learner seed.

    ``checkpoint``: a checkpoint file, loaded as the node loads it (``checkpoint_path``);
    ``params``: a state dict to start from instead (pretraining's own hand-over).
    """
    cfg = robot_config(robot, seed=life_seeds(seed)[1], **overrides)
    ctl = LearningController(cfg)
    if checkpoint is not None:
        ctl.restore(load_checkpoint(checkpoint, config_hash=cfg.learner_hash(),
                                    shapes=ctl.param_shapes(), layout=cfg.layout()))
    elif params is not None:
        ctl.agent.load_state_dict(params)
    return ctl


def checkpoint_problem(path, robot, **overrides):
    """Return why the learner of ``robot`` cannot load ``path`` (one line), or None."""
    from btac_ros.control.checkpoint import CheckpointError
    try:
        make_controller(robot, 0, checkpoint=path, **overrides)
    except (CheckpointError, ValueError) as exc:
        return str(exc)
    return None


def live(ctl, robot, variant, seed, steps, variant_scale=1.0):
    """Run ``ctl`` for ``steps`` steps on ``variant`` of ``robot``; return the wheel's curve.

    ``variant_scale``: a held-out variant's ranges widened that many times.
    The robot starts at rest at a pose drawn from ``seed``; the first step is a fresh
    transition. Returns the cumulative wheel pulses after each step, int64[steps] (every
    step's motion counts, also one that carried no reward).
    """
    from btac_ros.robots.crawler import CrawlerSim
    out = np.empty(steps, dtype=np.int64)
    with CrawlerSim(robot, variant=variant, seed=life_seeds(seed)[0],
                    variant_scale=variant_scale) as sim:
        ctl.interrupt()
        count0 = sim.encoder_count()
        command, _, _ = ctl.act(count0, sim.joint_positions())
        for t in range(steps):
            count = sim.step_period(command)
            out[t] = count - count0
            command, _, _ = ctl.act(count, sim.joint_positions())
    return out
