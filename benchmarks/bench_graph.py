"""Speed of the ROS 2 graph in lockstep, against the same work in one process and a bare ping-pong.

Measured in one run, so the machine's load is the same for all three:

* in-process step: the same robot (PyBullet, one control period) and the same learner
  (``LearningController.act``) in one Python loop, no ROS (as ``btac robot`` runs them);
* marginal graph step: a ``--long``-step minus a ``--short``-step ``btac graph`` run (two
  processes, DDS), divided by the difference in steps: start-up and shutdown cancel out;
* ping-pong: ``benchmarks/ros_pingpong.py``, two processes exchanging the graph's messages
  with the same QoS and sizes and nothing else, so the part of the graph step that is ROS
  itself is visible.

It prints the steps/s of each, the ratio marginal graph step / in-process step (target:
<= 2.0), the learner's latency percentiles and the CPU per step of both nodes, with the
machine's load average. The target is the median of three runs: run it three times.

    .venv/bin/python benchmarks/bench_graph.py --short 1000 --long 4000
"""
import argparse
import json
import os
import pathlib
import random
import re
import statistics
import subprocess
import sys
import tempfile
import time

from btac_ros.control import processes
from btac_ros.cli import graph

HERE = pathlib.Path(__file__).resolve().parent


def in_process_ms(robot, steps, seed, repeats=3):
    """Return the median (wall ms, CPU ms) per step of robot + learner in one process."""
    from btac_ros.control.learner_config import LearnerConfig
    from btac_ros.control.controller import LearningController
    from btac_ros.control.encoder import wrap_count
    from btac_ros.robots.crawler import CrawlerSim, default_servo
    servo = default_servo(robot)
    sim_seed, learner_seed = graph.seeds(seed)
    times, cpus = [], []
    for _ in range(repeats):
        sim = CrawlerSim(robot, control_period=0.2, servo=servo, seed=sim_seed)
        ctl = LearningController(LearnerConfig(
            joints=sim.joint_names, positions=servo.positions, joint_low=servo.low,
            joint_high=servo.high, seed=learner_seed))
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            command, _, _ = ctl.act(wrap_count(sim.encoder_count(), 32), sim.joint_positions())
            sim.step_period(command)
        times.append((time.perf_counter() - t0) / steps * 1e3)
        cpus.append((time.process_time() - c0) / steps * 1e3)
        sim.close()
    return statistics.median(times), statistics.median(cpus)


def pingpong_ms(rounds, joints):
    """Return (wall ms, sim-role CPU ms) per round trip of the bare ping-pong, or None."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_DOMAIN_ID=str(random.SystemRandom().randint(1, 90)),
               ROS_LOG_DIR=tempfile.mkdtemp(prefix='pingpong_log_'))
    script = str(HERE / 'ros_pingpong.py')
    learner = subprocess.Popen([sys.executable, script, '--role', 'learner', '--joints',
                                str(joints)], env=env, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        out = subprocess.run([sys.executable, script, '--role', 'sim', '--rounds', str(rounds),
                              '--joints', str(joints)], env=env, capture_output=True,
                             text=True, timeout=300)
    finally:
        processes.stop(learner)
    found = re.search(r'\(([\d.]+) ms each\); sim-role CPU ([\d.]+) ms', out.stdout)
    return (float(found.group(1)), float(found.group(2))) if found else None


def graph_run(robot, steps, seed, out):
    """Run ``btac graph``; return (wall s, summary dict, simulator CPU ms per step or None)."""
    code, wall = graph.run_graph(graph.GraphRun(robot, steps, seed, out, progress=False))
    if code != 0:
        raise SystemExit(f'learner exited with {code}; see {out / "learner.log"}')
    info = json.loads((out / 'summary.json').read_text())
    found = re.search(r'stepped \d+ commands; CPU over (\d+) steps after the first: ([\d.]+) s',
                      (out / 'simulator.log').read_text())
    sim_ms = float(found.group(2)) / int(found.group(1)) * 1e3 if found else None
    return wall, info, sim_ms


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--short', type=int, default=1000, help='steps of the short run')
    parser.add_argument('--long', type=int, default=4000, help='steps of the long run')
    parser.add_argument('--robot', default='a')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--rounds', type=int, default=3000, help='ping-pong round trips')
    parser.add_argument('--out', default=None, help='run folder (default: a temporary one)')
    args = parser.parse_args(argv)
    out = pathlib.Path(args.out or tempfile.mkdtemp(prefix='bench_graph_'))
    load_before = os.getloadavg()
    inproc, inproc_cpu = in_process_ms(args.robot, 1000, args.seed)
    wall_short, _, _ = graph_run(args.robot, args.short, args.seed, out / 'short')
    wall_long, info, sim_ms = graph_run(args.robot, args.long, args.seed, out / 'long')
    joints = len(info['joints'])
    pong = pingpong_ms(args.rounds, joints)
    inproc_after, inproc_cpu_after = in_process_ms(args.robot, 1000, args.seed)
    marginal = (wall_long - wall_short) / (args.long - args.short) * 1e3
    inproc_ms = (inproc + inproc_after) / 2
    inproc_cpu_ms = (inproc_cpu + inproc_cpu_after) / 2
    lat = info['latency_ms']
    print(f'bench_graph: robot {args.robot} ({joints} joints), lockstep, 2 processes')
    print(f'  in-process step (robot + learner, no ROS): {inproc_ms:.3f} ms '
          f'({inproc:.3f} before, {inproc_after:.3f} after the graph runs) -> '
          f'{1e3 / inproc_ms:.0f} steps/s; CPU {inproc_cpu_ms:.3f} ms per step')
    print(f'  marginal graph step ({args.long} - {args.short} steps): {marginal:.3f} ms -> '
          f'{1e3 / marginal:.0f} steps/s; ratio to in-process {marginal / inproc_ms:.2f} '
          '(target <= 2.0)')
    print(f'  stepping rate of the {args.long}-step run (first to last step): '
          f'{info["steps_per_s"]:.0f} steps/s')
    if pong is not None:
        pong, pong_cpu = pong
        print(f'  ping-pong (same messages and QoS, no physics, no learning): {pong:.3f} ms '
              f'per round trip -> {1e3 / pong:.0f}/s (simulator-side CPU {pong_cpu:.3f} ms); '
              f'graph step - in-process step = {marginal - inproc_ms:.3f} ms')
    else:
        print('  ping-pong: failed')
    print(f'  learner observation-to-command latency (n={lat["n"]}): p50 {lat["p50"]:.3f} ms, '
          f'p90 {lat["p90"]:.3f} ms, p99 {lat["p99"]:.3f} ms, max {lat["max"]:.3f} ms')
    if sim_ms is not None:
        learner_ms = info['cpu_stepping_s'] / max(info['cpu_steps'], 1) * 1e3
        both = sim_ms + learner_ms
        print(f'  CPU per step while stepping: simulator {sim_ms:.3f} ms, learner '
              f'{learner_ms:.3f} ms, together {both:.3f} ms = {both / inproc_cpu_ms:.2f} x the '
              'in-process CPU per step (what the nodes add, apart from waiting on each other)')
    print(f'  load average before/after (1 min): {load_before[0]:.2f} / '
          f'{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores')
    print(f'  run folder: {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
