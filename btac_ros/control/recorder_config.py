"""Validated, frozen configuration of the recorder node (ROS-free).

``param_table(RecorderConfig)`` is the node's parameter table and its ``--help``.
"""
from dataclasses import dataclass
import os

from btac_ros.control.bag import CHUNK_BYTES, FLUSH_INTERVAL
from btac_ros.core.settings import check, is_finite_number, setting


@dataclass(frozen=True)
class RecorderConfig:
    """Recorder node settings."""

    out: str = setting('', 'bag folder to create (must not exist yet)')
    topics: tuple = setting((), 'topics to record (absolute or relative names); empty: the '
                                'contract topics, /clock, /diagnostics, /learner/reward and '
                                '/learner/distance')
    queue_size: int = setting(10000, 'messages waiting for the writer thread at most; more '
                                     'are dropped and counted')
    chunk_bytes: int = setting(CHUNK_BYTES, 'MCAP chunk size in bytes: a full chunk is '
                                            'written to disk')
    flush_interval: float = setting(FLUSH_INTERVAL, 'a chunk whose first message is this '
                                                    'many s old is written to disk (the most '
                                                    'a kill -9 loses)')
    discovery_period: float = setting(0.5, 'wall-clock s between looks at the ROS graph for '
                                           'the types of topics not recorded by default')
    status_path: str = setting('', "JSON file the recorder keeps up to date: topics subscribed, "
                                   "matched to a publisher and received ('' = none)")
    images: bool = setting(False, 'also record camera/image_raw (230 KB a 320x240 frame)')
    nice: int = setting(10, 'niceness added to the recorder process (0-19): where the CPU is '
                            'short it yields to the learner and the driver, and catches up '
                            'from its queue')

    def __post_init__(self):
        check(isinstance(self.out, str) and self.out, 'out', 'must name the bag folder')
        check(not os.path.exists(self.out), 'out', f'{self.out!r} exists already')
        check(isinstance(self.status_path, str), 'status_path', 'must be a string')
        topics = tuple(self.topics or ())
        check(all(isinstance(t, str) and t.strip('/') for t in topics), 'topics',
              f'must be topic names, got {list(topics)!r}')
        object.__setattr__(self, 'topics', topics)
        for name, low, high in (('queue_size', 1, None), ('chunk_bytes', 1024, None),
                                ('nice', 0, 19)):
            value = getattr(self, name)
            check(isinstance(value, int) and not isinstance(value, bool) and value >= low
                  and (high is None or value <= high), name,
                  f'must be an integer >= {low}' + (f' and <= {high}' if high else '')
                  + f', got {value!r}')
        for name in ('flush_interval', 'discovery_period'):
            value = getattr(self, name)
            check(is_finite_number(value) and value > 0, name,
                  f'must be a finite number > 0, got {value!r}')
