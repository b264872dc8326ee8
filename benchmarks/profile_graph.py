"""Profile both nodes of a lockstep graph run with py-spy; print where each spends its time.

The simulator and the learner (``--steps`` lockstep steps on Robot A, the graph's seeds) run
under ``py-spy record`` (sampling at ``--rate`` Hz, raw collapsed stacks into ``--out``).
For each node it prints the functions with the most samples of their own and the per-step
functions' inclusive share, in ms per step (sampling slows the process down: compare the
shares, not the absolute times, with ``bench_graph.py``). Needs ``pip install py-spy``.

    .venv/bin/python benchmarks/profile_graph.py --steps 4000 --out runs/profile
"""
import argparse
import collections
import os
import pathlib
import random
import re
import shutil
import subprocess
import sys
import time

from btac_ros.control import processes
from btac_ros.cli import graph

PER_STEP = {  # node -> (label, frame pattern) of the per-step work shown inclusively
    'simulator': [('command callback', r'SimulatorNode\._on_command'),
                  ('physics (step_period)', r'CrawlerSim\.step_period'),
                  ('publish observation', r'SimulatorNode\._publish \('),
                  ('rclpy publish', r'Publisher\.publish'),
                  ('command check', r'command_angles')],
    'learner': [('joint state callback', r'LearnerNode\._on_joint_state'),
                ('one step (LearnerLoop._step)', r'LearnerLoop\._step'),
                ('controller act', r'LearningController\.act'),
                ('actor-critic update', r'ActorCritic\.step_trusted'),
                ('state coding', r'LearningController\.features'),
                ('message checks', r'joint_angles|split_wheel_count'),
                ('rclpy publish', r'Publisher\.publish'),
                ('/clock (TimeSource)', r'clock_callback'),
                ('watch timer', r'LearnerNode\._on_watch')],
}


def read_stacks(path):
    """Return [(frames, samples)] of a py-spy raw (collapsed) file."""
    rows = []
    for line in pathlib.Path(path).read_text().splitlines():
        stack, _, n = line.rpartition(' ')
        if stack:
            rows.append((stack.split(';'), int(n)))
    return rows


def short(frame):
    """Return 'function (file.py)' of a py-spy frame 'function (path/file.py:line)'."""
    found = re.match(r'(.*) \((.*?):\d+\)', frame)
    return f'{found.group(1)} ({found.group(2).rsplit("/", 1)[-1]})' if found else frame


def report(name, rows, steps, rate, top=12):
    total = sum(n for _, n in rows)
    ms = 1e3 / rate / steps  # ms per step of one sample per step
    own = collections.Counter()
    for frames, n in rows:
        own[short(frames[-1])] += n
    print(f'{name}: {total} samples at {rate} Hz over {steps} steps')
    print('  own time (the leaf frame), share of all samples:')
    for frame, n in own.most_common(top):
        print(f'    {100 * n / total:5.1f} %  {n * ms:6.3f} ms/step  {frame}')
    print('  per-step work (inclusive):')
    for label, pattern in PER_STEP[name]:
        n = sum(k for frames, k in rows if any(re.search(pattern, f) for f in frames))
        print(f'    {100 * n / total:5.1f} %  {n * ms:6.3f} ms/step  {label}')


def main(argv=None):
    parser = argparse.ArgumentParser(description='Profile both nodes of a lockstep graph run '
                                                 'with py-spy.')
    parser.add_argument('--steps', type=int, default=4000)
    parser.add_argument('--rate', type=int, default=1000, help='py-spy samples per s')
    parser.add_argument('--out', default='runs/profile')
    args = parser.parse_args(argv)
    spy = shutil.which('py-spy', path=os.path.dirname(sys.executable)) or shutil.which('py-spy')
    if spy is None:
        raise SystemExit('profile_graph: py-spy not found (pip install py-spy)')
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    # The ROS wheels re-execute Python once to set the library path; py-spy must see the
    # final process, so the environment is set up front.
    lib = subprocess.run([sys.executable, '-c', 'import os; print(os.environ.get('
                          '"LD_LIBRARY_PATH", ""))'], capture_output=True, text=True).stdout
    env = dict(os.environ, LD_LIBRARY_PATH=lib.strip(), _ROS_WHEELS_BOOTSTRAP_COMPLETE='1',
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_DOMAIN_ID=str(random.SystemRandom().randint(1, 90)),
               ROS_LOG_DIR=str(out / 'ros_log'))
    sim_seed, learner_seed = graph.seeds(0)

    def record(name, module, *params):
        argv = [spy, 'record', '--rate', str(args.rate), '--format', 'raw', '-o',
                str(out / f'{name}.txt'), '--', sys.executable, '-m', module, '--ros-args']
        for p in params:
            argv += ['-p', p]
        return processes.start(argv, env, out / f'{name}.log')

    sim = record('simulator', 'btac_ros.ros.simulator_node', 'robot:=a', f'seed:={sim_seed}')
    learner = record('learner', 'btac_ros.ros.learner_node', f'seed:={learner_seed}',
                     f'max_steps:={args.steps}', 'use_sim_time:=true')
    try:
        learner.wait(timeout=60 + args.steps * 0.05)
    finally:
        processes.stop(learner)
        processes.stop(sim, waits=(15.0, 3.0))  # py-spy writes its file on SIGINT
    time.sleep(0.5)
    for name in ('simulator', 'learner'):
        report(name, read_stacks(out / f'{name}.txt'), args.steps, args.rate)
    print(f'raw stacks: {out}/simulator.txt, {out}/learner.txt (flamegraph.pl reads them)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
