"""``btac graph``: the simulator node and the learner node as two processes, one ROS 2 graph.

Each run gets ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, ``ROS_LOG_DIR`` inside the
run folder and a ROS domain (:func:`graph_domain`: ``--domain``, else the environment's
``ROS_DOMAIN_ID``, else a random one of 1-90; the summary prints it); the children inherit
the rest of the environment. Progress is the learner's step log. When the learner has done
``--steps`` steps it saves its checkpoint and exits; the simulator is then stopped with
SIGINT (then SIGTERM, then SIGKILL if it hangs).

Run folder (``--out``): ``steps.csv`` (step,reward,distance_cm), ``learning_curve.png``,
``checkpoint.npz``, ``summary.json``, ``learner.log``, ``simulator.log``, ``ros_log/``.
Earlier results in the folder are replaced: each run starts from scratch.
``--bag`` records the run into ``<out>/bag`` (rosbag2, MCAP; ``recorder.log``), see
:mod:`btac_ros.cli.record`; ``--hosts 2`` runs the simulator and the learner on two
hosts (network namespaces), see :mod:`btac_ros.cli.hosts`.
"""
from dataclasses import dataclass
import json
import os
import pathlib
import random
import shutil
import signal
import subprocess
import sys
import threading
import time

import numpy as np

from btac_ros.control import progress
from btac_ros.control.bag import DEFAULT_TOPICS
from btac_ros.control.contract import LEARNER_NODE, LEARNER_STEP
from btac_ros.core.settings import split_seed
from btac_ros.cli import record
from btac_ros.cli.args import fail
from btac_ros.control.processes import start, stop

BUS_LINK, COUNTER_LINK = 'servo_bus', 'wheel_counter'  # --bus: links to the ptys
JOY_SOURCES = ('gamepad', 'keyboard')
RUN_FILES = ('steps.csv', 'checkpoint.npz', 'summary.json', 'learning_curve.png', 'tracker.csv',
             'tracker.png', 'truth.csv', 'tracker_estimates.csv')
# --progress: the learner's progress_source (btac_ros.control.progress).
PROGRESS = {'wheel': progress.WHEEL, 'odometry': progress.ODOMETRY, 'camera': progress.POSE}


def add_arguments(parser):
    from btac_ros.core.agents import ALGORITHMS
    from btac_ros.cli.args import domain_id, nonnegative_int, positive_float, \
        positive_int
    from btac_ros.cli.args import add_robot_argument
    add_robot_argument(parser)
    parser.add_argument('--steps', type=positive_int, default=3000,
                        help='learning steps (3000)')
    parser.add_argument('--seed', type=nonnegative_int, default=0,
                        help='seed of simulator and learner (0)')
    parser.add_argument('--out', default='runs/graph', help='run folder (runs/graph)')
    parser.add_argument('--realtime', action='store_true',
                        help='physics at wall-clock rate, learner on a 0.2 s timer '
                             '(default: lockstep, as fast as the machine allows)')
    parser.add_argument('--algorithm', default='btac', choices=ALGORITHMS,
                        help='learner algorithm (btac)')
    parser.add_argument('--params-file', metavar='YAML',
                        help="learner parameter file; the run sets mode, seed, the robot's "
                             'joints, limits and tree layout, and paths on top of it')
    parser.add_argument('--timeout', type=positive_float, default=None,
                        help='give up after this many s (default: generous for --steps)')
    parser.add_argument('--no-progress', action='store_true', help='no progress bar')
    parser.add_argument('--hosts', type=int, choices=(1, 2), default=1,
                        help='2: simulator and learner on two hosts, network namespaces '
                             'joined by a veth pair (needs root; docs/two_hosts.md) (1)')
    parser.add_argument('--progress', choices=tuple(PROGRESS), default='wheel',
                        help="the learner's reward: the measuring 'wheel' (sec. 5), the "
                             "simulator's 'odometry' (nav_msgs/Odometry on odom), or the "
                             "'camera': the simulator's camera and the marker tracker "
                             "(writes tracker.csv); a pose counts along the robot's heading "
                             '(progress_axis body) (wheel)')
    parser.add_argument('--bag', action='store_true',
                        help='record the run as a rosbag2 bag (MCAP) into <out>/bag')
    parser.add_argument('--bag-images', action='store_true',
                        help='--bag with the camera images too (camera/image_raw, about 230 '
                             'KB a frame; with --progress camera)')
    from btac_ros.drivers.vendors import NAMES
    parser.add_argument('--bus', choices=NAMES, default=None,
                        help='the simulator exposes the robot as a serial servo bus on a pty '
                             'and servo_driver drives it, as on hardware (realtime)')
    parser.add_argument('--variant-seed', type=nonnegative_int, default=0,
                        help='randomized robot (btac_ros/robots/variants.py; 1000 and up are '
                             'held out) (0: as built)')
    parser.add_argument('--variant-scale', type=positive_float, default=1.0, metavar='K',
                        help='with --variant-seed 1000 and up: widen every range of the '
                             'variant K times, out of distribution (1)')
    parser.add_argument('--domain', type=domain_id, default=None, metavar='N',
                        help="ROS_DOMAIN_ID of the run (default: the environment's "
                             'ROS_DOMAIN_ID when set, else a random one of 1-90)')
    parser.add_argument('--joy', choices=JOY_SOURCES, default=None,
                        help="a hand on the robot (docs/hands_on.md): the gamepad node reads "
                             "a 'gamepad' (evdev) or this terminal's keys ('keyboard'); the "
                             'learner takes e-stop, pause, carry back and intervention from '
                             'it')
    parser.add_argument('--view', action='store_true',
                        help='watch it live: the viewer node serves the web viewer on a free '
                             'port of 127.0.0.1 and the URL is printed (docs/live_view.md)')
    parser.add_argument('--view-rrd', metavar='FILE', default=None,
                        help='the viewer node writes the run as a Rerun recording to FILE')
    parser.add_argument('--checkpoint', metavar='FILE', default=None,
                        help='start the learner from this checkpoint (btac pretrain); it is '
                             'copied to <out>/checkpoint.npz, which the learner continues')


def seeds(seed):
    """Return (simulator seed, learner seed) of ``seed`` (:func:`split_seed`)."""
    sim_seed, learner_ss = split_seed(seed)
    return sim_seed, int(learner_ss.generate_state(1)[0])


def graph_domain(domain_id=None):
    """Return a run's ROS domain: ``domain_id``, else ``ROS_DOMAIN_ID`` if set, else 1-90."""
    if domain_id is not None:
        return int(domain_id)
    if os.environ.get('ROS_DOMAIN_ID', '').strip():
        return int(os.environ['ROS_DOMAIN_ID'])
    return random.SystemRandom().randint(1, 90)


def ros_env(out, domain_id=None):
    """Return the children's environment: os.environ plus loopback, domain and log folder."""
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['ROS_DOMAIN_ID'] = str(graph_domain(domain_id))
    env['ROS_LOG_DIR'] = str(pathlib.Path(out) / 'ros_log')
    env.setdefault('PYTHONUNBUFFERED', '1')
    return env


def node_commands(robot, steps, seed, out, realtime=False, algorithm='btac', extra=(),
                  params_file=None, source='wheel', variant=0, bus=None, variant_scale=1.0):
    """Return (simulator argv, learner argv) of one run.

    The learner gets the robot's joint names, limits and positions (any number of joints)
    from its robot file (:meth:`btac_ros.robots.robot_file.RobotModel.learner_values`).
    """
    from btac_ros.robots.models import model, spec
    out = pathlib.Path(out)
    sim_seed, learner_seed = seeds(seed)
    mode = 'realtime' if realtime else 'lockstep'
    sim_time = 'false' if realtime else 'true'

    def params(**kw):
        args = []
        for k, v in kw.items():
            args += ['-p', f'{k}:={v}']
        return args

    # The simulator is the clock: it does not listen to its own /clock (use_sim_time off).
    sim = [sys.executable, '-m', 'btac_ros.ros.simulator_node', '--ros-args',
           *params(robot=spec(robot), mode=mode, seed=sim_seed, variant=variant)]
    if variant_scale != 1:
        sim += params(variant_scale=float(variant_scale))
    if source == 'camera':
        sim += params(camera='true', truth_csv=out / 'truth.csv')
    if bus:
        sim += params(bus=bus, bus_port=out / BUS_LINK, encoder_port=out / COUNTER_LINK)
    learner = [sys.executable, '-m', 'btac_ros.ros.learner_node', '--ros-args',
               *(['--params-file', str(params_file)] if params_file else []),
               *params(mode=mode, seed=learner_seed, algorithm=algorithm, max_steps=steps,
                       **model(robot).learner_values(), use_sim_time=sim_time,
                       checkpoint_path=out / 'checkpoint.npz', steps_csv=out / 'steps.csv',
                       summary_path=out / 'summary.json',
                       progress_source=PROGRESS[source],
                       # A pose's progress along the robot's heading, as the wheel counts.
                       **({} if source == 'wheel' else {'progress_axis': 'body'})),
               *extra]
    return sim, learner


def driver_command(robot, bus, out):
    """Return servo_driver's argv on the simulator's bus (ids 1..N, its calibration)."""
    from btac_ros.control.sim_bus import sim_ticks
    from btac_ros.robots.models import model
    m = model(robot)
    out = pathlib.Path(out)
    values = {'hardware': bus, 'port': out / BUS_LINK, 'joints': list(m.joint_names),
              'ids': list(range(1, m.n_joints + 1)), 'joint_low': list(m.servo.low),
              'joint_high': list(m.servo.high), 'ticks_low': sim_ticks(bus, m.servo.low),
              'ticks_high': sim_ticks(bus, m.servo.high), 'encoder': 'serial',
              'serial_port': out / COUNTER_LINK}
    argv = [sys.executable, '-m', 'btac_ros.ros.servo_driver_node', '--ros-args']
    for k, v in values.items():
        argv += ['-p', f'{k}:={v}']
    return argv


def wait_links(out, sim, timeout=30.0):
    """Wait until the simulator has made its bus and counter links (RuntimeError if not)."""
    end = time.monotonic() + timeout
    while not all((pathlib.Path(out) / n).exists() for n in (BUS_LINK, COUNTER_LINK)):
        if sim.poll() is not None or time.monotonic() > end:
            raise RuntimeError(f'the simulator made no servo bus (see {out}/simulator.log)')
        time.sleep(0.05)


def wait_viewer(proc, log, timeout=60.0):
    """Wait until the viewer node subscribes; print its web viewer's URL if it serves one."""
    end = time.monotonic() + timeout
    while True:
        text = log.read_text() if log.exists() else ''
        if 'viewing ' in text:
            for line in text.splitlines():
                if line.startswith('live view: '):
                    print(f'btac graph: {line}', flush=True)
            return
        if proc.poll() is not None or time.monotonic() > end:
            raise RuntimeError(f'the viewer did not start (see {log}): '
                               f'{text.strip().splitlines()[-1] if text.strip() else ""}')
        time.sleep(0.1)


def tracker_command(robot, seed, out):
    """Return the marker tracker's argv for the simulator's camera (marker height measured)."""
    from btac_ros.robots.camera import marker_height
    sim_seed, _ = seeds(seed)
    return [sys.executable, '-m', 'btac_ros.ros.marker_tracker_node', '--ros-args',
            '-p', f'marker_height:={marker_height(robot, sim_seed):.6f}',
            '-p', f'csv_path:={pathlib.Path(out) / "tracker_estimates.csv"}']


class StepCounter:
    """Count the rows of a growing CSV file without re-reading it."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        self.offset = 0
        self.rows = -1  # the header line

    def poll(self):
        """Return the number of data rows written so far."""
        try:
            with open(self.path, 'rb') as f:
                f.seek(self.offset)
                chunk = f.read()
        except FileNotFoundError:
            return 0
        self.offset += len(chunk)
        self.rows += chunk.count(b'\n')
        return max(self.rows, 0)


def read_steps(path):
    """Return (step, reward, distance_cm) arrays of a steps.csv."""
    data = np.loadtxt(path, delimiter=',', skiprows=1, ndmin=2)
    if data.size == 0:
        return np.zeros(0, int), np.zeros(0), np.zeros(0)
    return data[:, 0].astype(int), data[:, 1], data[:, 2]


def plot_curve(path, step, distance_cm, title):
    """Write the learning curve (distance against step, as the paper's Fig. 14)."""
    from btac_ros.cli.figures import pyplot
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(step, distance_cm, lw=1.5)
    ax.set_xlabel('step')
    ax.set_ylabel('distance (cm)')
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


@dataclass(frozen=True)
class GraphRun:
    """One run of the graph: what ``btac graph``, the benchmarks and the tests describe.

    ``robot``: a name or a robot file; ``out``: the run folder; ``timeout``: s for the
    learner's run (None: from the steps). ``extra``: more learner ``--ros-args``;
    ``params_file``: the learner's parameters file. ``net``: a
    :class:`btac_ros.cli.hosts.TwoHosts` (entered): the simulator runs on its robot
    host, the learner on its learner host. ``bag``: record the run into ``<out>/bag`` (the
    recorder runs beside the learner); ``bag_images``: the camera's images too.
    ``on_step(n)`` is called with the steps done so far while the run goes on (e.g. to cut
    the link at a step). ``source``: the learner's progress (``PROGRESS``); 'camera' adds
    the marker tracker. ``variant``: the simulated robot's variant (``variant_scale``: its
    ranges widened); ``checkpoint``: a file the learner starts from (copied to
    ``<out>/checkpoint.npz``). ``bus``: a vendor's name:
    the simulator serves its robot as a servo bus and ``servo_driver`` drives it (realtime).
    ``joy``: 'gamepad' or 'keyboard': the gamepad node beside the learner (the keyboard's
    keys are this process's standard input). ``view``: the viewer node's options
    (``--web-port N``, ``--rrd FILE``): it starts first.
    """

    robot: str = 'a'
    steps: int = 3000
    seed: int = 0
    out: object = 'runs/graph'
    realtime: bool = False
    algorithm: str = 'btac'
    timeout: float = None
    progress: bool = True
    domain_id: int = None
    extra: tuple = ()
    params_file: str = None
    net: object = None
    bag: bool = False
    bag_images: bool = False
    on_step: object = None
    source: str = 'wheel'
    variant: int = 0
    variant_scale: float = 1.0
    checkpoint: str = None
    bus: str = None
    joy: str = None
    view: tuple = ()


def run_graph(run):
    """Run one :class:`GraphRun`; return (learner exit code, wall s). Children always stop."""
    from btac_ros.robots.models import label, spec
    robot, steps, seed, algorithm, timeout = run.robot, run.steps, run.seed, run.algorithm, \
        run.timeout
    net, bag, on_step, source, bus, joy, view = run.net, run.bag, run.on_step, run.source, \
        run.bus, run.joy, run.view
    realtime = run.realtime or bool(bus)
    out = pathlib.Path(run.out)
    out.mkdir(parents=True, exist_ok=True)
    for name in RUN_FILES:
        (out / name).unlink(missing_ok=True)
    if run.checkpoint is not None:
        shutil.copyfile(run.checkpoint, out / 'checkpoint.npz')
    env = ros_env(out, run.domain_id)
    launch = (lambda argv, host: argv) if net is None else net.argv
    if net is not None:
        env = net.env(env)
    sim_argv, learner_argv = node_commands(robot, steps, seed, out, realtime, algorithm,
                                           run.extra, run.params_file, source, run.variant,
                                           bus, run.variant_scale)
    if timeout is None:
        timeout = 60.0 + steps * (0.6 if realtime else 0.05)
    bar = None
    if run.progress:
        from tqdm import tqdm
        bar = tqdm(total=steps, unit='step', file=sys.stderr, desc=f'robot {label(robot)}')
    t0 = time.monotonic()
    recorder = sim = learner = tracker = driver = pad = viewer = None
    # SIGTERM ends the run as Ctrl-C does: through the finally below, which stops the nodes
    # (each runs in a session of its own, so nothing else would).
    main = threading.current_thread() is threading.main_thread()
    old_term = signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum)) \
        if main else None
    try:
        if view:
            viewer = start(launch([sys.executable, '-m', 'btac_ros.ros.viewer_node', '--robot',
                                   spec(robot), *view], 'learner'), env,
                           out / 'viewer.log')
            wait_viewer(viewer, out / 'viewer.log')
        if joy is not None:
            pad = start(launch([sys.executable, '-m', 'btac_ros.ros.gamepad_node', '--ros-args',
                                '-p', f'keyboard:={str(joy == "keyboard").lower()}'],
                               'learner'), env, out / 'gamepad.log',
                        stdin=None if joy == 'keyboard' else subprocess.DEVNULL)
        if source == 'camera':
            tracker = start(launch(tracker_command(robot, seed, out), 'learner'), env,
                            out / 'tracker.log')
        if bag:
            recorder, status = record.start_recorder(
                out / 'bag', env, out / 'recorder.log', launch,
                topics=(*DEFAULT_TOPICS, LEARNER_STEP.absolute()) if view else (),
                images=run.bag_images)
        if recorder is None:
            sim = start(launch(sim_argv, 'robot'), env, out / 'simulator.log')
            if bus:
                wait_links(out, sim)
                driver = start(launch(driver_command(robot, bus, out), 'robot'), env,
                               out / 'driver.log')
            learner = start(launch(learner_argv, 'learner'), env, out / 'learner.log')
        else:
            # The bag has the whole run: the learner starts first and, once the recorder
            # has matched its topics, is held (SIGSTOP) until the recorder has received
            # the simulator's first observation.
            learner = start(launch(learner_argv, 'learner'), env, out / 'learner.log')
            record.wait_ready(recorder, status, topics=record.LEARNER_TOPICS,
                              others={'learner': learner})
            os.killpg(learner.pid, signal.SIGSTOP)
            try:
                sim = start(launch(sim_argv, 'robot'), env, out / 'simulator.log')
                record.wait_ready(recorder, status, received=record.SIM_TOPICS,
                                  others={'simulator': sim})
            finally:
                os.killpg(learner.pid, signal.SIGCONT)
        counter = StepCounter(out / 'steps.csv')
        while learner.poll() is None:
            if sim.poll() is not None:
                raise RuntimeError(f'the simulator exited with code {sim.returncode} '
                                   f'(see {out / "simulator.log"})')
            if viewer is not None and viewer.poll() is not None:
                raise RuntimeError(f'the viewer exited with code {viewer.returncode} (see '
                                   f'{out / "viewer.log"})')
            if pad is not None and pad.poll() is not None:
                raise RuntimeError(f'the gamepad node exited with code {pad.returncode}: '
                                   f'{(out / "gamepad.log").read_text().strip()}')
            if driver is not None and driver.poll() is not None:
                raise RuntimeError(f'servo_driver exited with code {driver.returncode} '
                                   f'(see {out / "driver.log"})')
            if time.monotonic() - t0 > timeout:
                raise TimeoutError(f'no end after {timeout:.0f} s (see {out / "learner.log"})')
            done = counter.poll()
            if bar is not None:
                bar.update(done - bar.n)
            if on_step is not None:
                on_step(done)
            time.sleep(0.05 if on_step is not None else 0.2)
        if bar is not None:
            bar.update(counter.poll() - bar.n)
    finally:
        # The recorder last, so that it has the graph's last messages.
        for proc in (learner, driver, sim, tracker, pad, recorder, viewer):
            if proc is not None:
                stop(proc)
        if main:
            signal.signal(signal.SIGTERM, old_term)
        if bar is not None:
            bar.close()
    return learner.returncode, time.monotonic() - t0


def tracker_table(out, control_period=0.2):
    """Write ``tracker.csv`` (step, x, y, true_x, true_y) of a camera run; return the errors.

    Joins the tracker's estimates and the simulator's true positions by stamp; step k is the
    observation at k control periods. Returns the distances (m) between the two, per step.
    """
    out = pathlib.Path(out)
    truth = {}
    for stamp, x, y in np.loadtxt(out / 'truth.csv', delimiter=',', skiprows=1, ndmin=2):
        truth.setdefault(int(stamp), (x, y))
    rows = {}
    for stamp, x, y in np.loadtxt(out / 'tracker_estimates.csv', delimiter=',', skiprows=1,
                                  ndmin=2):
        if int(stamp) in truth:
            rows.setdefault(int(round(stamp / 1e9 / control_period)), (x, y, *truth[int(stamp)]))
    table = np.array([(k, *v) for k, v in sorted(rows.items())]).reshape(-1, 5)
    np.savetxt(out / 'tracker.csv', table, delimiter=',', header='step,x,y,true_x,true_y',
               comments='', fmt=['%d', '%.6f', '%.6f', '%.6f', '%.6f'])
    return np.hypot(table[:, 1] - table[:, 3], table[:, 2] - table[:, 4])


def plot_track(path, table_path, title):
    """Draw a camera run's tracked floor position beside the true one, and the error."""
    from btac_ros.cli.figures import pyplot
    data = np.loadtxt(table_path, delimiter=',', skiprows=1, ndmin=2)
    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True,
                                   gridspec_kw={'height_ratios': (2, 1)})
    ax1.plot(data[:, 0], data[:, 3], '-', lw=3, color='0.75', label='true x (simulator)')
    ax1.plot(data[:, 0], data[:, 1], '.', ms=2, color='C0', label='tracked x (camera)')
    ax1.set_ylabel('floor x (m)')
    ax1.set_title(title)
    ax1.legend(fontsize=8)
    ax2.plot(data[:, 0], 1e3 * np.hypot(data[:, 1] - data[:, 3], data[:, 2] - data[:, 4]),
             '.', ms=2, color='C3')
    ax2.set_xlabel('step')
    ax2.set_ylabel('error (mm)')
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def summarize(out, robot, algorithm, wall_s, domain_id):
    """Return the printed summary of a finished run in ``out`` (on ROS domain ``domain_id``)."""
    from btac_ros.robots.models import label
    out = pathlib.Path(out)
    step, reward, distance = read_steps(out / 'steps.csv')
    info = json.loads((out / 'summary.json').read_text())
    lat = info['latency_ms']
    n = len(step)
    last = min(1000, n)
    lines = [
        f'btac graph: robot {label(robot)}, {algorithm}, {n} steps in {wall_s:.1f} s '
        f'({n / max(wall_s, 1e-9):.0f} steps/s including start-up), ROS domain {domain_id}',
        f'  distance: {distance[-1] if n else 0.0:.1f} cm in total, '
        f'{distance[-1] - (distance[-last - 1] if n > last else 0.0) if n else 0.0:.1f} cm '
        f'over the last {last} steps; mean reward {reward.mean() if n else 0.0:.2f} pulses/step',
        f'  learner observation-to-command latency: p50 {lat.get("p50", float("nan")):.2f} ms, '
        f'p99 {lat.get("p99", float("nan")):.2f} ms',
    ]
    bad = {k: v for k, v in info['counters'].items() if v}
    lines.append(f'  counters: {bad if bad else "none"}')
    lines.append(f'  files: {out / "steps.csv"}, {out / "learning_curve.png"}, '
                 f'{out / "checkpoint.npz"}')
    return '\n'.join(lines)


def view_options(args):
    """Return the viewer node's options of ``--view`` / ``--view-rrd`` (empty: no viewer)."""
    options = []
    if args.view:
        from btac_ros.view.session import free_port
        options += ['--web-port', str(free_port())]
    if args.view_rrd:
        options += ['--rrd', str(pathlib.Path(args.view_rrd).resolve())]
    return tuple(options)


def run(args):
    from btac_ros.cli import hosts
    from btac_ros.robots.models import label
    if args.bus and (args.bag or args.progress != 'wheel'):
        return fail('graph', '--bus: the simulated bus carries the servos and the wheel; '
                             'it does not combine with --bag or --progress')
    from btac_ros.robots.variants import check_scale
    try:
        check_scale(args.variant_scale, args.variant_seed)
    except ValueError as exc:
        return fail('graph', f'--variant-scale: {exc}')
    if args.params_file:
        from btac_ros.control.learner_config import LEARNER_PARAMS
        from btac_ros.control.params_file import node_values, ParamsFileError
        try:
            node_values(args.params_file, LEARNER_NODE, LEARNER_PARAMS)
        except ParamsFileError as exc:
            return fail('graph', f'--params-file: {exc}')
    if args.checkpoint is not None and not args.params_file:
        from btac_ros.cli.robot_life import checkpoint_problem
        problem = checkpoint_problem(args.checkpoint, args.robot, algorithm=args.algorithm)
        if problem:
            return fail('graph', f'--checkpoint: {problem}')
    domain = graph_domain(args.domain)
    if args.joy == 'keyboard':
        from btac_ros.drivers.gamepad import KEY_HELP
        print(f'btac graph: {KEY_HELP}', file=sys.stderr)
    try:
        with hosts.network(args.hosts) as net:
            code, wall = run_graph(GraphRun(
                args.robot, args.steps, args.seed, args.out, args.realtime, args.algorithm,
                args.timeout, not args.no_progress, domain_id=domain,
                params_file=args.params_file, net=net, bag=args.bag or args.bag_images,
                bag_images=args.bag_images, source=args.progress,
                variant=args.variant_seed, variant_scale=args.variant_scale,
                checkpoint=args.checkpoint, bus=args.bus,
                joy=args.joy, view=view_options(args)))
    except (RuntimeError, TimeoutError, OSError) as exc:
        return fail('graph', str(exc))
    out = pathlib.Path(args.out)
    if code != 0 or not (out / 'summary.json').exists():
        return fail('graph', f'the learner exited with code {code} (see {out / "learner.log"})')
    step, _, distance = read_steps(out / 'steps.csv')
    plot_curve(out / 'learning_curve.png', step, distance,
               f'robot {label(args.robot)}, {args.algorithm}, seed {args.seed} (ROS 2 graph)')
    print(summarize(out, args.robot, args.algorithm, wall, domain))
    if args.progress == 'camera':
        errors = tracker_table(out)
        if len(errors):  # none when no estimate's stamp met a true pose's
            plot_track(out / 'tracker.png', out / 'tracker.csv',
                       f'robot {label(args.robot)}: the marker tracker and the true path')
            print(f'  tracking: {len(errors)} observations, error median '
                  f'{np.median(errors) * 1e3:.1f} mm, p95 {np.percentile(errors, 95) * 1e3:.1f} '
                  f'mm; {out / "tracker.csv"}, {out / "tracker.png"}')
    if args.bag:
        print(record.bag_line(out / 'bag', len(step)))
    return 0
