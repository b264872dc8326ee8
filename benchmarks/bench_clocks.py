"""One step per control period on every clock, and the real-time jitter at the 0.2 s period.

Runs the learner node (realtime, or lockstep) against ``test/clock_driver.py`` in each clock
set-up and prints the periods stepped once, twice and missed (target: >= 99.5 % once, none
twice), and, from the learner's summary, the command-to-command interval p50 / p99 / max
(target in wall-clock real time at 0.2 s: p99 within 5 ms of the period on an idle machine)
and the age of the observations used. The machine's load average is printed with it.

    .venv/bin/python benchmarks/bench_clocks.py --periods 1000 --wall-periods 1000
"""
import argparse
import json
import os
import pathlib
import random
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
DRIVER = HERE.parent / 'test' / 'clock_driver.py'


def setups(periods, wall_periods, wall_period):
    """Return {name: (driver mode, periods, driver options, learner parameters)}."""
    sim = {'mode': 'realtime', 'use_sim_time': 'true'}
    return {
        'sim time, steady 10x': ('steady', periods, ['--wall-tick', '0.002'], sim),
        'sim time, stops at boundaries': ('gated', periods, ['--wall-tick', '0.002'], sim),
        'lockstep': ('lockstep', periods, ['--wall-tick', '0'],
                     {'mode': 'lockstep', 'use_sim_time': 'true', 'resend_timeout': 5.0}),
        f'wall clock, {wall_period:g} s': (
            'wall', wall_periods, ['--period', str(wall_period), '--tick', '0.02'],
            {'mode': 'realtime', 'control_period': wall_period}),
    }


def run(mode, periods, driver_args, params, folder):
    """Run one set-up; return (driver result, learner summary)."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_DOMAIN_ID=str(random.SystemRandom().randint(1, 90)),
               ROS_LOG_DIR=str(folder / 'log'), PYTHONUNBUFFERED='1')
    learner = [sys.executable, '-m', 'btac_ros.ros.learner_node', '--ros-args']
    for k, v in {**params, 'summary_path': folder / 'summary.json'}.items():
        learner += ['-p', f'{k}:={v}']
    with open(folder / 'learner.log', 'w') as log:
        proc = subprocess.Popen(learner, env=env, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)
    try:
        subprocess.run([sys.executable, str(DRIVER), '--mode', mode, '--periods', str(periods),
                        '--out', str(folder / 'result.json'), '--timeout',
                        str(60 + periods * 0.3), *driver_args], env=env, check=True,
                       timeout=120 + periods * 0.3)
    finally:
        from btac_ros.control.processes import stop
        stop(proc)
    return (json.loads((folder / 'result.json').read_text()),
            json.loads((folder / 'summary.json').read_text()))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--periods', type=int, default=1000, help='periods in sim time')
    parser.add_argument('--wall-periods', type=int, default=1000)
    parser.add_argument('--wall-period', type=float, default=0.2)
    parser.add_argument('--out', default=None)
    args = parser.parse_args(argv)
    out = pathlib.Path(args.out or tempfile.mkdtemp(prefix='bench_clocks_'))
    load = os.getloadavg()[0]
    print(f'bench_clocks: one step per period (load average {load:.2f} on '
          f'{os.cpu_count()} cores)')
    for i, (name, (mode, periods, driver_args, params)) in enumerate(
            setups(args.periods, args.wall_periods, args.wall_period).items()):
        folder = out / str(i)
        folder.mkdir(parents=True, exist_ok=True)
        result, summary = run(mode, periods, driver_args, params, folder)
        iv, age = summary['interval_ms'], summary['observation_age_ms']
        line = (f'  {name}: {result["once"]} of {result["periods"]} periods stepped once '
                f'({100 * result["once"] / result["periods"]:.1f} %), {result["twice"]} '
                f'twice, {result["missed"]} missed, {result["bad_claims"]} from the future, '
                f'{result["late"]} more than a period late')
        if iv['n']:
            line += (f'; command interval p50 {iv["p50"]:.2f} ms, p99 {iv["p99"]:.2f} ms, '
                     f'max {iv["max"]:.2f} ms')
        if age['n']:
            line += f'; observation age p50 {age["p50"]:.1f} ms, max {age["max"]:.1f} ms'
        print(line, flush=True)
    print(f'  load average after: {os.getloadavg()[0]:.2f}; run folder: {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
