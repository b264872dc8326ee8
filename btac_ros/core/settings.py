"""The paper's settings, once: frozen dataclasses whose fields cite the section.

Every other place that needs one of these values (node parameter tables, ``config/*.yaml``,
``--help``, CLIs, tests) derives it from here. A field is declared with :func:`setting`, which
keeps its meaning as ``metadata['doc']``; :func:`doc` reads it back.

* :class:`PuddleSettings`: sec. 4 (puddle world) learner values.
* :class:`RobotSettings`: sec. 5 (crawling robots) learner values; ``PAPER_ROBOT`` is the
  reproduction. Other profiles (``ROBOT_PROFILES``) are flagged departures from the paper.
* :class:`RobotTask`: the robots' task (positions, period, run length, wheel, reward clip).

Node configurations (``btac_ros.control.learner_config``, ``btac_ros.control.simulator_config``,
``btac_ros.control.driver_config``) are frozen dataclasses built the same way; :func:`param_table`
turns one into the node's ROS parameter table (and so its ``--help`` and YAML), and
:func:`from_values` builds it from parameter values, a bad one raising :class:`ConfigError`.
"""
from dataclasses import dataclass, field, fields
import math
from typing import Any, cast, Mapping, Sequence, Tuple, Type, TypeVar

T = TypeVar('T')


def setting(default: Any, doc: str, live: bool = False) -> Any:
    """Return a dataclass field with ``default`` and its one-line meaning ``doc``.

    ``live``: a node may change it while running (others are read-only parameters).
    """
    return field(default=default, metadata={'doc': doc, 'live': live})


def doc(cls: type, name: str) -> str:
    """Return the one-line meaning of field ``name`` of settings class ``cls``."""
    for f in fields(cls):
        if f.name == name:
            return f.metadata.get('doc', '')
    raise KeyError(f'{cls.__name__} has no field {name!r}')


class ConfigError(ValueError):
    """A bad setting; ``str()`` is one line naming the parameter."""

    def __init__(self, name: str, problem: str) -> None:
        self.name = name
        self.problem = problem
        super().__init__(f"invalid parameter '{name}': {problem}")


@dataclass(frozen=True)
class Param:
    """One node parameter: name, default value (its type is the parameter's) and meaning."""

    name: str
    default: object
    description: str
    live: bool = False


def param_table(cls: type) -> Tuple['Param', ...]:
    """Return the :class:`Param` table of config dataclass ``cls`` (tuples become lists)."""
    return tuple(Param(f.name, list(f.default) if isinstance(f.default, tuple) else f.default,
                       f.metadata.get('doc', ''), f.metadata.get('live', False))
                 for f in fields(cls))


def from_values(cls: Type[T], values: Mapping[str, Any]) -> T:
    """Build ``cls`` from a {name: value} dict of parameter values (ints taken as floats).

    Raises ConfigError naming the first bad parameter; unknown names are a ConfigError too.
    """
    known = {f.name: f for f in fields(cast(Any, cls))}
    kwargs = {}
    for name, value in values.items():
        if name not in known:
            raise ConfigError(name, 'unknown parameter')
        default = known[name].default
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        kwargs[name] = value
    return cls(**kwargs)


def check(cond: Any, name: str, problem: str) -> None:
    """Raise ConfigError(name, problem) unless ``cond``."""
    if not cond:
        raise ConfigError(name, problem)


def is_finite_number(x: Any) -> bool:
    """Return True for a finite int or float that is not a bool."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def is_int(x: Any) -> bool:
    """Return True for an int that is not a bool."""
    return isinstance(x, int) and not isinstance(x, bool)


@dataclass(frozen=True)
class PuddleSettings:
    """Learner values of the puddle-world experiment (sec. 4, "Throughout the experiments")."""

    gamma: float = setting(1.0, 'discount factor (sec. 4: gamma = 1)')
    alpha_v: float = setting(0.1, 'critic learning rate (sec. 4: alpha_v = 0.1)')
    alpha_pi: float = setting(0.01, 'actor learning rate (sec. 4: alpha_pi = 0.01)')
    lambda_v: float = setting(0.9, 'critic trace decay (sec. 4: lambda_v = 0.9)')
    lambda_pi: float = setting(0.9, 'actor trace decay (sec. 4: lambda_pi = 0.9)')
    q_alpha: float = setting(0.5, 'Q-learning learning rate (sec. 4: 0.5)')
    q_epsilon: float = setting(0.1, 'Q-learning epsilon-greedy exploration (sec. 4: 0.1)')
    sarsa_alpha: float = setting(0.1, 'SARSA(lambda) learning rate (sec. 4: 0.1)')
    sarsa_epsilon: float = setting(0.1, 'SARSA(lambda) epsilon-greedy exploration (sec. 4: 0.1)')
    sarsa_lambda: float = setting(0.9, 'SARSA(lambda) trace decay (sec. 4: 0.9)')


@dataclass(frozen=True)
class RobotSettings:
    """Learner values of the crawling-robot experiment (sec. 5)."""

    gamma: float = setting(0.9, 'discount rate (sec. 5: gamma = 0.9, no goal state)')
    alpha_v: float = setting(0.1, 'critic learning rate (sec. 5: alpha_v = 0.1)')
    alpha_pi: float = setting(0.1, 'actor learning rate (sec. 5: alpha_pi = 0.1, "somewhat '
                                   'large for practical use")')
    lambda_v: float = setting(0.9, 'critic trace decay (sec. 5: lambda_v = 0.9)')
    lambda_pi: float = setting(0.9, 'actor trace decay (sec. 5: lambda_pi = 0.9)')


RATE_NAMES = tuple(f.name for f in fields(RobotSettings))
"""The learner rates a robot settings profile sets."""

PAPER_PUDDLE = PuddleSettings()
PAPER_ROBOT = RobotSettings()
# Departure from the paper (sec. 5 uses alpha_pi = 0.1, lambda = 0.9): the rates chosen by the
# `btac sweep` study (docs/tuning.md) on seeds 0-19 for both simulated robots, reported there
# on the held-out seeds 1000-1019. The other rates stay the paper's.
TUNED_ROBOT = RobotSettings(
    alpha_pi=0.2,  # docs/tuning.md: Robot B needs 0.2-0.3, Robot A loses little at 0.2
    lambda_v=0.95,  # docs/tuning.md: longer traces lift Robot A (0.5 fails there)
    lambda_pi=0.95,  # docs/tuning.md: set with lambda_v (the study's 'lambda')
)
# Departures from the paper too: the best setting of each simulated robot (docs/tuning.md).
# A and B were chosen on seeds 0-19 and reported on the held-out seeds 1000-1019; C, which is
# not in the study's sweep, on seeds 0-3 (docs/robots.md).
TUNED_ROBOTS = {
    'a': RobotSettings(lambda_v=0.95, lambda_pi=0.95),  # docs/tuning.md: longer traces
    'b': RobotSettings(alpha_pi=0.3),  # docs/tuning.md: a faster actor
    'c': RobotSettings(alpha_v=0.2, alpha_pi=0.2),  # docs/robots.md: unit-norm pair coding
}
ROBOT_PROFILES = {'paper': PAPER_ROBOT, 'tuned': TUNED_ROBOT,
                  **{f'tuned-{robot}': rates for robot, rates in TUNED_ROBOTS.items()}}
"""Named robot settings profiles; 'paper' is the reproduction (sec. 5), 'tuned' the one
setting for all simulated robots of docs/tuning.md, 'tuned-<robot>' each robot's own (all
departures from the paper)."""


@dataclass(frozen=True)
class RobotTask:
    """The robots' task: servo positions, control period, run length, wheel, reward (sec. 5)."""

    wheel_diameter: float = setting(0.03, 'measuring wheel diameter in m (sec. 5: 3 cm)')
    pulses_per_rev: int = setting(200, 'encoder pulses per wheel revolution (sec. 5: 200)')
    reward_min: int = setting(-128, 'reward clip, lowest (sec. 5: -128)')
    reward_max: int = setting(127, 'reward clip, highest (sec. 5: 127)')
    positions: int = setting(8, 'target positions per joint (sec. 5: 8, indices 0..7)')
    control_period: float = setting(0.2, 'control period in s (sec. 5: "about 0.2 sec")')
    steps: int = setting(3000, 'steps of one learning run (sec. 5: 3,000 steps)')

    @property
    def metres_per_pulse(self) -> float:
        """Return the floor distance of one pulse of the paper's wheel (m)."""
        return metres_per_pulse(self.wheel_diameter, self.pulses_per_rev)


def metres_per_pulse(diameter: float, pulses_per_rev: int) -> float:
    """Return the floor distance of one pulse of a wheel: pi * diameter / pulses_per_rev (m)."""
    return math.pi * diameter / pulses_per_rev


def read_yaml(path: Any, missing: str = 'no such file') -> Any:
    """Return the YAML document in ``path``; ValueError (one line, without the path) if not.

    ``missing``: the line for a file that is not there. A parse error names where and what,
    and where an item left open began.
    """
    import yaml
    try:
        with open(path, encoding='utf-8') as stream:
            return yaml.safe_load(stream)
    except FileNotFoundError:
        raise ValueError(missing) from None
    except OSError as exc:
        raise ValueError(f'cannot read: {exc.strerror}') from None
    except UnicodeDecodeError as exc:
        raise ValueError(f'not a text file ({exc.reason})') from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        problem = getattr(exc, 'problem', None) or str(exc).splitlines()[0]
        context, start = getattr(exc, 'context', None), getattr(exc, 'context_mark', None)
        if context and start:
            problem += f' ({context} from line {start.line + 1}, column {start.column + 1})'
        raise ValueError(f'not valid YAML{where}: {problem}') from None


def split_seed(seed: int) -> Tuple[int, Any]:
    """Return (world seed, learner SeedSequence) of a run's ``seed``: the one split.

    The world seed (start poses, the simulator) is the first spawned child's first word;
    the learner takes the second child (its own stream, or its first word as a node seed).
    """
    import numpy as np
    world, learner = np.random.SeedSequence(seed).spawn(2)
    return int(world.generate_state(1)[0]), learner


PAPER_TASK = RobotTask()
MAX_JOINTS = 32
"""The most servo joints of a robot: a robot file, the learner, a driver."""


def _yaml_value(value):
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_yaml_value(v) for v in value) + ']'
    if isinstance(value, str):
        return value if value and value.replace('_', '').replace('-', '').isalnum() \
            and not value[0].isdigit() else repr(value)
    return repr(value)


def param_yaml(node: str, params: Sequence['Param'], header: str) -> str:
    """Return the text of ``config/<node>.yaml``: every parameter, its meaning as a comment.

    The files in ``config/`` are this text (a test compares them); ``header`` is the opening
    comment (one or more lines).
    """
    lines = [f'# {line}'.rstrip() for line in header.splitlines()]
    lines += [f'{node}:', '  ros__parameters:']
    for p in params:
        lines.append(f'    # {p.description}' + (' [live]' if p.live else ''))
        lines.append(f'    {p.name}: {_yaml_value(p.default)}')
    return '\n'.join(lines) + '\n'
