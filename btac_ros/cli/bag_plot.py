"""``btac plot BAG``: learning curve and reward histogram from a rosbag2 bag alone.

Reads the learner's per-step topics by name and type (std_msgs/msg/Float64): the distance
(metres since the start, one message per step) and the reward (clipped pulses). The
defaults are ``/learner/distance`` and ``/learner/reward``; in a bag without them, the one
Float64 topic whose name ends in ``/distance`` (``/reward``) is taken, so a bag recorded
with ``ros2 bag record`` on a robot whose learner runs in a namespace works too. Step k is
the k-th distance message. Writes one PNG (default ``<BAG>.png``): distance (cm) against
step, as the paper's Fig. 14, and the histogram of the rewards.
"""
import pathlib

from btac_ros.control import contract
from btac_ros.cli.args import fail

FLOAT64 = contract.DISTANCE.type


def add_arguments(parser):
    parser.add_argument('bag', metavar='BAG', help='rosbag2 bag folder (metadata.yaml + .mcap)')
    parser.add_argument('--out', help='PNG to write (default: <BAG>.png)')
    parser.add_argument('--distance-topic', help='distance topic (default: /learner/distance '
                                                 'or the Float64 topic ending in /distance)')
    parser.add_argument('--reward-topic', help='reward topic (default: /learner/reward '
                                               'or the Float64 topic ending in /reward)')


def pick_topic(types, suffix, chosen=None):
    """Return the topic of the learner's ``suffix`` values in {topic: type}; ValueError."""
    if chosen:
        if types.get(chosen) != FLOAT64:
            raise ValueError(f'{chosen}: no {FLOAT64} topic of that name in the bag')
        return chosen
    default = {'distance': contract.DISTANCE, 'reward': contract.REWARD}[suffix].absolute()
    if types.get(default) == FLOAT64:
        return default
    found = sorted(t for t, ty in types.items() if ty == FLOAT64 and t.endswith(f'/{suffix}'))
    if len(found) != 1:
        raise ValueError(f'expected one {FLOAT64} topic ending in /{suffix}, found '
                         f'{found or "none"} (choose one with --{suffix}-topic)')
    return found[0]


def curve(bag, distance_topic=None, reward_topic=None):
    """Return (step, distance_cm, reward) arrays of a bag; ValueError if the topics lack."""
    import numpy as np
    from rosbags.highlevel import AnyReader
    with AnyReader([pathlib.Path(bag)]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        dist = pick_topic(types, 'distance', distance_topic)
        rew = pick_topic(types, 'reward', reward_topic)
        values = {dist: [], rew: []}
        conns = [c for c in reader.connections if c.topic in values]
        for conn, _, raw in reader.messages(connections=conns):
            values[conn.topic].append(reader.deserialize(raw, conn.msgtype).data)
    distance_cm = np.array(values[dist]) * 100.0
    return np.arange(1, len(distance_cm) + 1), distance_cm, np.array(values[rew])


def draw(path, step, distance_cm, reward, title):
    """Write the two panels: learning curve and reward histogram."""
    from btac_ros.cli.figures import pyplot
    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    ax1.plot(step, distance_cm, lw=1.5)
    ax1.set_xlabel('step')
    ax1.set_ylabel('distance (cm)')
    ax1.set_title('learning curve')
    ax1.grid(alpha=0.3)
    if len(reward):
        ax2.hist(reward, bins=min(50, max(1, len(set(reward.tolist())))))
    ax2.set_xlabel('reward (pulses per step)')
    ax2.set_ylabel('steps')
    ax2.set_title('reward histogram')
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(args):
    bag = pathlib.Path(args.bag)
    if not (bag / 'metadata.yaml').exists():
        hint = ' (a cut recording: run `btac record --recover BAG` first)' \
            if any(bag.glob('*.mcap')) else ''
        return fail('plot', f'{bag}: no rosbag2 bag (metadata.yaml missing){hint}')
    try:
        step, distance_cm, reward = curve(bag, args.distance_topic, args.reward_topic)
    except ValueError as exc:
        return fail('plot', str(exc))
    except Exception as exc:  # noqa: BLE001 - rosbags' reader errors: one line, no trace
        return fail('plot', f'{bag}: cannot read the bag: {exc}')
    if not len(step):
        return fail('plot', f'{bag}: no distance messages')
    out = pathlib.Path(args.out) if args.out else bag.with_name(bag.name + '.png')
    draw(out, step, distance_cm, reward, str(bag))
    mean = f'{reward.mean():.2f}' if len(reward) else 'n/a'
    print(f'btac plot: {len(step)} steps; distance {distance_cm[-1]:.4f} cm at step '
          f'{step[-1]}; {len(reward)} rewards, mean {mean} pulses/step')
    print(f'  figure: {out}')
    return 0
