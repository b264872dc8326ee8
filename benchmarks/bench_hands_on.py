"""A hand on the robot, measured: e-stop latency on the live graph, what a demonstration teaches.

1. E-stop: a realtime learner drives ``servo_driver`` (mock PCA9685, its register log on
   disk); this process plays the person on ``joy``. For each of ``--presses`` e-stops it
   measures, from the Joy message's publication: the last command the learner sent (as
   received), and the driver's full-off registers (``~/relax``) in the log. Then Start.
2. Demonstration: :func:`btac_ros.cli.hands_on.demonstrated_life` on Robot A, paired
   seeds: ``--shown`` demonstrated gait steps, then the learner alone, against the same seed
   with no demonstration; the distance over the last ``--alone`` steps, and the gait's own.

    python benchmarks/bench_hands_on.py [--presses 10] [--seeds 10] [--shown 200] [--alone 500]
"""
import argparse
import os
import pathlib
import random
import statistics
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
CM_PER_PULSE = np.pi * 3.0 / 200  # the paper's wheel (sec. 5)


def estop_latency(presses):
    """Return [(commands after the press, ms to full-off in the driver)] of each e-stop.

    Each press comes at a random moment of a control period.
    """
    sys.path.insert(0, str(ROOT / 'test'))
    from ros_helpers import child_env, Children, node_argv, wait_for
    from test_hands_on import B, Hand, START
    from test_servo_driver_node import full_off, read_log
    domain = random.SystemRandom().randint(1, 90)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        log = tmp / 'mock.csv'
        kids = Children(child_env(domain, tmp), tmp)
        person = Hand(domain)
        try:
            kids.start('driver', node_argv('servo_driver_node', hardware='mock', mock_log=log,
                                           encoder='none', command_timeout=0.0))
            kids.start('learner', node_argv('learner_node', mode='realtime'))
            wait_for(lambda: person.pub.get_subscription_count(), 30, person.g.spin, 'learner')
            rng = random.Random(0)
            for _ in range(presses):
                person.wait_commands(3)
                person.g.spin_for(rng.uniform(0.0, 0.2))
                t0 = person.send(B)
                relaxed = None
                end = t0 + 2.0
                while time.monotonic() < end:
                    person.g.spin(0.002)
                    if relaxed is None and read_log(log)[-2:] == full_off((0, 1)):
                        relaxed = time.monotonic()
                after = sum(t > t0 for t, _ in person.commands)
                results.append((after, 1e3 * ((relaxed or float('nan')) - t0)))
                person.send()
                person.send(START)
        finally:
            person.close()
            kids.close()
    return results


def demonstrations(seeds, shown, alone):
    from btac_ros.cli.hands_on import demonstrated_life
    from btac_ros.robots.crawler import CrawlerSim
    from btac_ros.robots.gaits import run_gait
    rows = []
    for seed in range(seeds):
        steps = shown + alone
        with_demo = demonstrated_life('a', seed, shown, steps)
        without = demonstrated_life('a', seed, 0, steps)
        rows.append((seed, with_demo[-1] - with_demo[-alone - 1],
                     without[-1] - without[-alone - 1]))
    with CrawlerSim('a') as sim:
        counts = run_gait(sim, shown + alone, seed=0)
    return rows, counts[-1] - counts[-alone - 1]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--presses', type=int, default=10)
    parser.add_argument('--seeds', type=int, default=10)
    parser.add_argument('--shown', type=int, default=200)
    parser.add_argument('--alone', type=int, default=500)
    args = parser.parse_args()
    latency = estop_latency(args.presses)
    after = [a for a, _ in latency]
    relax = [b for _, b in latency]
    print(f'e-stop, {len(latency)} presses at random moments (realtime learner, 0.2 s period, '
          'mock PCA9685):')
    print(f'  commands received after the press: {sum(after)} in all ({max(after)} at most '
          'after one press)')
    print(f'  Joy sent -> full-off registers written by servo_driver: median '
          f'{statistics.median(relax):.1f} ms, max {max(relax):.1f} ms')
    rows, gait = demonstrations(args.seeds, args.shown, args.alone)
    print(f'Robot A, {args.shown} demonstrated gait steps then {args.alone} alone, against '
          f'{args.shown + args.alone} alone; distance over the last {args.alone} steps, cm:')
    print('  seed  demonstrated  alone')
    for seed, a, b in rows:
        print(f'  {seed:4d}  {a * CM_PER_PULSE:12.1f}  {b * CM_PER_PULSE:5.1f}')
    shown = np.array([a for _, a, _ in rows]) * CM_PER_PULSE
    alone = np.array([b for _, _, b in rows]) * CM_PER_PULSE
    print(f'  median {np.median(shown):.1f} vs {np.median(alone):.1f} cm; demonstrated ahead '
          f'on {int((shown > alone).sum())} of {len(rows)} seeds; the gait itself '
          f'{gait * CM_PER_PULSE:.1f} cm')


if __name__ == '__main__':
    main()
