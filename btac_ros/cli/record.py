"""``btac record``: record topics as a rosbag2 bag (format 9, MCAP) without ``ros2 bag``.

``btac record --out DIR [TOPIC ...]`` starts the recorder node
(:mod:`btac_ros.ros.recorder_node`) as a child process in the environment as it is (so
it sees the graph that ``ROS_DOMAIN_ID`` and ``ROS_AUTOMATIC_DISCOVERY_RANGE`` give) and
stops it with SIGINT on Ctrl-C, SIGTERM or after ``--duration`` s: the bag is then closed
(summary and ``metadata.yaml``). Default topics: the robot contract's, ``/clock``,
``/diagnostics``, ``/learner/reward`` and ``/learner/distance``.
``btac record --recover DIR`` restores a bag whose recorder was killed (kill -9, power
loss): every chunk written before the kill is kept.
"""
import os
import pathlib
import signal
import subprocess
import sys
import time

from btac_ros.control import contract
from btac_ros.control.bag import read_status
from btac_ros.cli.args import fail, positive_float
from btac_ros.control.processes import start, stop

SIM_TOPICS = tuple(t.absolute() for t in (*contract.SENSOR_TOPICS, contract.CLOCK))
LEARNER_TOPICS = tuple(t.absolute() for t in contract.LEARNER_TOPICS)


def add_arguments(parser):
    parser.add_argument('topics', nargs='*', metavar='TOPIC',
                        help='topics to record (default: contract topics, /clock, '
                             '/diagnostics, /learner/reward, /learner/distance)')
    parser.add_argument('--out', help='bag folder to create (must not exist)')
    parser.add_argument('--duration', type=positive_float, default=None,
                        help='stop after this many s (default: until Ctrl-C or SIGTERM)')
    parser.add_argument('--recover', metavar='BAG',
                        help='restore the bag of a killed recorder, then exit')
    parser.add_argument('--images', action='store_true',
                        help='also record camera/image_raw (about 230 KB a frame)')


def recorder_argv(out, topics=(), status=None, images=False):
    """Return the argv of the recorder node writing the bag ``out`` (and ``status``)."""
    argv = [sys.executable, '-m', 'btac_ros.ros.recorder_node', '--ros-args',
            '-p', f'out:={out}']
    if images:
        argv += ['-p', 'images:=true']
    if status is not None:
        argv += ['-p', f'status_path:={status}']
    if topics:
        argv += ['-p', 'topics:=[' + ', '.join(f"'{t}'" for t in topics) + ']']
    return argv


def wait_ready(proc, status_path, timeout=30.0, topics=(), others=None, received=()):
    """Wait until the recorder's status file shows its subscriptions.

    Also until each of ``topics`` has matched a publisher and each of ``received`` has a
    message in the bag. RuntimeError if the recorder or one of ``others``
    ({name: process}) exits, or ``timeout`` s pass first.
    """
    deadline = time.monotonic() + timeout
    path = pathlib.Path(status_path)
    while True:
        status = read_status(path)
        if status is not None and set(topics) <= set(status['matched']) \
                and set(received) <= set(status['received']):
            return
        if proc.poll() is not None:
            raise RuntimeError(f'the recorder exited with code {proc.returncode} '
                               f'(see {path.with_name("recorder.log")})')
        for name, other in (others or {}).items():
            if other.poll() is not None:
                raise RuntimeError(f'the {name} exited with code {other.returncode} '
                                   f'(see {path.with_name(name + ".log")})')
        if time.monotonic() > deadline:
            what = f'match {", ".join(topics)}' if topics else \
                f'receive {", ".join(received)}' if received else 'start'
            raise RuntimeError(f'the recorder did not {what} within {timeout:.0f} s '
                               f'(see {path.with_name("recorder.log")})')
        time.sleep(0.05)


def start_recorder(bag, env, log_path, launch=lambda argv, host: argv, topics=(), images=False):
    """Start the recorder of ``bag`` (removed first if it exists) on the learner's host.

    Its status file is ``recorder.json`` beside ``log_path``. Returns (process, status
    path) once its subscriptions exist; the caller stops it (``processes.stop``).
    """
    import shutil
    shutil.rmtree(bag, ignore_errors=True)
    status = pathlib.Path(log_path).with_name('recorder.json')
    status.unlink(missing_ok=True)
    proc = start(launch(recorder_argv(bag, topics, status, images), 'learner'), env, log_path)
    try:
        wait_ready(proc, status)
    except BaseException:
        stop(proc)
        raise
    return proc, status


def bag_line(bag, steps):
    """Return the summary line of a recorded run's bag: size and bytes per step."""
    from btac_ros.control.bag import mcap_bytes
    size = mcap_bytes(bag)
    return f'  bag: {bag} ({size} bytes, {size / max(steps, 1):.0f} bytes/step)'


def describe(bag):
    """Return a one-line-per-topic description of a closed bag from its metadata.yaml."""
    import yaml
    info = yaml.safe_load((pathlib.Path(bag) / 'metadata.yaml').read_text())
    info = info['rosbag2_bagfile_information']
    lines = [f'bag {bag}: {info["message_count"]} messages, '
             f'{info["duration"]["nanoseconds"] / 1e9:.1f} s, '
             f'format {info["version"]}, {info["storage_identifier"]}']
    for t in info['topics_with_message_count']:
        meta = t['topic_metadata']
        lines.append(f'  {meta["name"]}  {meta["type"]}  {t["message_count"]}')
    return '\n'.join(lines)


def run(args):
    from btac_ros.control import bag
    if args.recover:
        try:
            counts = bag.recover(args.recover)
        except (OSError, ValueError) as exc:
            return fail('record', str(exc))
        print(f'recovered {sum(counts.values())} messages')
        print(describe(args.recover))
        return 0
    if not args.out:
        return fail('record', '--out DIR is required (or --recover BAG)')
    if pathlib.Path(args.out).exists():
        return fail('record', f'--out {args.out} exists already')
    proc = start(recorder_argv(args.out, args.topics, images=args.images), dict(os.environ))

    def on_term(signum, frame):
        raise KeyboardInterrupt
    old = signal.signal(signal.SIGTERM, on_term)
    try:
        proc.wait(timeout=args.duration)
    except (KeyboardInterrupt, subprocess.TimeoutExpired):
        pass
    finally:
        signal.signal(signal.SIGTERM, old)
        code = stop(proc)
    if code != 0:
        return fail('record', f'the recorder exited with code {code}')
    print(describe(args.out))
    return 0
