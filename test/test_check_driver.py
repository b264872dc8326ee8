"""``btac check-driver``: verdicts, option errors, and runs against live fake drivers."""
import math
import os
import pathlib
import signal
import subprocess
import sys

import pytest

from btac_ros import cli
from btac_ros.control import driver_checks as dc
from btac_ros.control.encoder import wrap_difference
from btac_ros.cli import check_driver_cli as cd
from btac_ros.control import contract as c

ROOT = pathlib.Path(__file__).resolve().parents[1]
FAKE = ROOT / 'test' / 'fake_drivers.py'
LIMITS = '--limits=-0.7:0.7'


def parse(*argv):
    return cli.build_parser(['check-driver', *argv]).parse_args(['check-driver', *argv])


def table(stdout):
    """Rows of the printed table: {check name: (PASS|FAIL|SKIP, reason)}."""
    rows = {}
    for line in stdout.splitlines()[1:]:
        for result in ('  PASS  ', '  FAIL  ', '  SKIP  '):
            if result in line:
                name, reason = line.split(result, 1)
                rows[name.strip()] = (result.strip(), reason.strip())
    return rows


# --- verdicts (btac_ros.control.driver_checks) ------------------------------------------------

def test_encoder_difference_wraps_at_the_counter_width():
    assert wrap_difference(4, 65530, 16) == 10           # forward over the 16-bit wrap
    assert wrap_difference(65530, 4, 16) == -10
    assert wrap_difference(-2**31 + 2, 2**31 - 3, 32) == 5
    assert wrap_difference(2**31 - 3, -2**31 + 2, 32) == -5
    assert wrap_difference(40, 100, 32) == -60
    assert wrap_difference(-2**31, 2**31 - 1, 64) == -(2**32 - 1)  # no wrap at 64 bits


def test_move_targets_stay_inside_and_head_for_the_middle():
    low, high = (-0.7, 0.0), (0.7, 0.2)
    targets = dc.move_targets([0.69, 0.01], low, high, 0.1)
    assert targets[0] == pytest.approx(0.59)              # near the top: moves down
    assert targets[1] == pytest.approx(0.06)              # range/4 = 0.05 caps the step
    for t, lo, hi in zip(dc.move_targets([0.7, 0.2], low, high, 5.0), low, high):
        assert lo <= t <= hi


def test_encoder_stats_flags_an_impossible_jump_but_not_a_wrap():
    stats = dc.EncoderStats(16, max_pulse_rate=2000.0)
    for i, count in enumerate((65530, 65534, 2, 6)):        # wraps, 4 pulses per 20 ms
        stats.add(i * 0.02, count)
    assert stats.jumps == [] and stats.total == 12
    stats.add(0.08, 30000)                                   # 29994 pulses in 20 ms
    assert len(stats.jumps) == 1
    check = dc.encoder_check(stats, cd.config_from_args(parse('--encoder-bits', '16')))
    assert check.ok is False and 'impossible jump' in check.reason


def test_joint_state_stats_count_each_kind_of_bad_message():
    stats = dc.JointStateStats(('joint1', 'joint2'), (-0.7, -0.7), (0.7, 0.7), 0.05)
    stats.add(0.0, ['joint2', 'joint1'], [0.2, 0.1])        # matched by name, not order
    assert stats.latest == [0.1, 0.2]
    stats.add(0.1, ['joint1'], [0.1])                       # joint2 missing
    stats.add(0.2, ['joint1', 'joint2'], [0.1])             # arrays of different lengths
    stats.add(0.3, ['joint1', 'joint2'], [math.nan, 0.0])
    stats.add(0.4, ['joint1', 'joint2'], [0.0, 0.9])        # beyond 0.7 + 0.05
    assert (stats.missing, stats.malformed) == (1, 1)
    assert stats.non_finite == {'joint1': 1} and stats.out_of_range == {'joint2': 0.9}
    assert stats.latest == [0.0, 0.9]


def test_verdicts_follow_any_number_of_joints():
    joints = tuple(f'j{i}' for i in range(5))
    stats = dc.JointStateStats(joints, (-0.7,) * 5, (0.7,) * 5, 0.05)
    stats.add(0.0, list(reversed(joints)), [0.4, 0.3, 0.2, 0.1, 0.0])
    assert stats.latest == [0.0, 0.1, 0.2, 0.3, 0.4]
    stats.add(0.1, joints[:4], [0.0] * 4)                           # j4 missing
    stats.add(0.2, joints, [0.0, 0.0, 0.0, math.inf, 0.0])
    stats.add(0.3, [*joints[:4], 'j3'], [0.0] * 5)                  # a name twice
    assert (stats.missing, stats.malformed) == (1, 1) and stats.non_finite == {'j3': 1}
    targets = dc.move_targets([0.69, -0.69, 0.0, 0.7, 0.1], (-0.7,) * 5, (0.7,) * 5, 0.1)
    assert targets == pytest.approx([0.59, -0.59, 0.1, 0.6, 0.0])     # 0.1: above the middle
    config = cd.config_from_args(parse('--joints', ','.join(f'j{i}' for i in range(32)),
                                       '--limits=-1:1', '--move'))
    assert len(config.joints) == len(config.low) == len(config.high) == 32
    checks = dc.joint_state_checks(stats, cd.config_from_args(parse(
        '--joints', ','.join(joints), '--limits=-0.7:0.7')))
    assert [c.ok for c in checks] == [False, False, True]
    assert '1 of 4 messages lack a configured joint' in checks[0].reason


def test_options_reach_the_probe_unchanged_through_json():
    config = cd.config_from_args(parse('--joints', 'a,b,c', '--namespace', 'robot1/',
                                       '--encoder-bits', '16'))
    assert config.namespace == '/robot1' and config.low == (-math.inf,) * 3
    assert dc.DriverCheckConfig.from_json(config.to_json()) == config
    assert not config.has_limits


def test_options_are_parsed_without_rclpy():
    code = ('import sys; from btac_ros import cli; '
            "from btac_ros.cli import check_driver_cli as cd; "
            "cd.config_from_args(cli.build_parser(['check-driver']).parse_args("
            "['check-driver', '--joints', 'a,b,c', '--limits=-1:1', '--move'])); "
            "print('rclpy' in sys.modules)")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == 'False', out.stderr


def test_format_table_reports_failures():
    text = dc.format_table([dc.Check('a', True, 'fine'), dc.Check('b', False, 'broken'),
                            dc.Check('c', None, 'skipped: x')])
    assert table(text) == {'a': ('PASS', 'fine'), 'b': ('FAIL', 'broken'),
                           'c': ('SKIP', 'skipped: x')}
    assert text.splitlines()[-1] == '1 check(s) failed'


def test_params_file_gives_joints_limits_and_encoder(tmp_path):
    path = tmp_path / 'learner.yaml'
    path.write_text('learner:\n  ros__parameters:\n    joints: [hip, knee]\n'
                    '    joint_low: [-0.5, -0.4]\n    joint_high: [0.6, 0.6]\n'
                    '    encoder_bits: 16\n    max_pulses_per_step: 100\n'
                    '    control_period: 0.25\n    angle_tolerance: 0.1\n')
    config = cd.config_from_args(parse('--params-file', str(path)))
    assert config.joints == ('hip', 'knee')
    assert config.low == (-0.5, -0.4) and config.high == (0.6, 0.6)
    assert config.encoder_bits == 16 and config.max_pulse_rate == pytest.approx(400.0)
    assert config.limit_margin == 0.1
    config = cd.config_from_args(parse('--params-file', str(path), '--encoder-bits', '32',
                                       '--joints', 'a,b', '--limits=-1:1'))
    assert config.encoder_bits == 32 and config.joints == ('a', 'b')   # options win
    assert config.low == (-1.0, -1.0)


def test_params_file_defaults_are_the_learners(tmp_path):
    from btac_ros.control.learner_config import LearnerConfig
    path = tmp_path / 'learner.yaml'
    path.write_text('learner:\n  ros__parameters:\n    joints: [hip, knee]\n')
    config, learner = cd.config_from_args(parse('--params-file', str(path))), LearnerConfig()
    assert config.limit_margin == learner.angle_tolerance == 0.2
    assert (config.low, config.high) == (learner.joint_low, learner.joint_high)
    assert config.max_pulse_rate == learner.max_pulses_per_step / learner.control_period


def test_shipped_learner_config_is_readable():
    config = cd.config_from_args(parse('--params-file', str(ROOT / 'config' / 'learner.yaml')))
    assert len(config.joints) == len(config.low) == len(config.high)
    assert all(lo < hi for lo, hi in zip(config.low, config.high))


@pytest.mark.parametrize('argv, field', [
    (('--encoder-bits', '12'), '--encoder-bits'),
    (('--limits=0.5:0.1',), '--limits'),
    (('--limits=a:b',), '--limits'),
    (('--limits=-1:1,-1:1,-1:1',), '--limits'),
    (('--duration', '0'), '--duration'),
    (('--min-rate', 'nan'), '--min-rate'),
    (('--joints', 'a,a'), '--joints'),
    (('--namespace', 'robot 1'), '--namespace'),
    (('--move',), '--move'),
    (('--move', LIMITS, '--move-size', '0.01'), '--move-size'),
    (('--params-file', '/nonexistent/learner.yaml'), '--params-file'),
    (('--joints', ','.join(f'j{i}' for i in range(33))), '--joints'),
    (('--joints', 'a,b,c', '--limits=-1:1,-1:1'), '--limits'),
])
def test_bad_options_are_one_line_and_exit_2(argv, field, capsys):
    # Values argparse rejects (type=, choices=) and combinations rejected after parsing.
    try:
        status = cli.main(['check-driver', *argv])
    except SystemExit as exc:
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('btac check-driver: error: '), err
    assert field in err[0], err


@pytest.mark.parametrize('body, field', [
    ('joints: [a, b]\n    joint_low: x\n    joint_high: 1.0', 'joint_low'),
    ('joint_low: [0, 0, 0]\n    joint_high: 1.0', 'joint_low'),
    ('max_pulses_per_step: 100\n    control_period: 0', 'control_period'),
    ('joints: joint1', 'joints'),
    ('angle_tolerence: 0.1', "did you mean 'angle_tolerance'"),
])
def test_bad_params_file_names_the_field(tmp_path, capsys, body, field):
    path = tmp_path / 'learner.yaml'
    path.write_text('learner:\n  ros__parameters:\n    ' + body + '\n')
    assert cd.run(parse('--params-file', str(path))) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0]


# --- against live fake drivers ----------------------------------------------------------------

FAULTS = ('none', 'wrong-names', 'nan', 'silent-encoder', 'encoder-jump', 'command-qos')
FIVE = 'j1,j2,j3,j4,j5'


def namespace(fault):
    return 'fake_' + fault.replace('-', '_')


def spawn(argv):
    """Start a child in its own process group, with this process's environment."""
    return subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=os.environ.copy(), start_new_session=True)


def stop(*procs):
    """End the children's whole process groups: SIGTERM all, then SIGKILL any left."""
    for proc in procs:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGTERM)
    for proc in procs:
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        for stream in (proc.stdout, proc.stderr):
            stream.close()


def check_driver_argv(ns, *extra):
    # Discovery takes about 2 s here; a complete graph ends the wait early. 3 s of listening:
    # some 18 processes start together on 2 cores, so a driver may be starved for a second.
    return [sys.executable, '-m', 'btac_ros.cli', 'check-driver', '--duration', '3',
            '--discovery-timeout', '8', '--namespace', ns, *extra]


def simulator_argv(ns, mode):
    return [sys.executable, '-m', 'btac_ros.ros.simulator_node', '--ros-args', '-p',
            f'mode:={mode}', '-r', f'__ns:=/{ns}']


@pytest.fixture(scope='module')
def reports():
    """Run check-driver against every fake driver, the simulator and nobody, all at once.

    DDS discovery takes seconds here, so the runs overlap instead of queueing;
    returns {case: (exit status, table rows, stdout and stderr)}.
    """
    drivers, checks = {}, {}
    params = ('--params-file', str(ROOT / 'config' / 'learner.yaml'))
    # The simulator needs longer to appear (pybullet, URDF); it has no 'ready' line.
    slow = ('--discovery-timeout', '20')
    try:
        for mode in ('realtime', 'lockstep'):
            drivers[mode] = spawn(simulator_argv('sim_' + mode, mode))
        drivers['odometry'] = spawn(simulator_argv('sim_odom', 'realtime'))
        for fault in FAULTS:
            drivers[fault] = spawn([sys.executable, str(FAKE), '--fault', fault, '--low',
                                    '-0.7', '--high', '0.7', '--namespace', namespace(fault)])
        drivers['five'] = spawn([sys.executable, str(FAKE), '--joints', FIVE, '--low', '-0.7',
                                 '--high', '0.7', '--namespace', 'fake_five'])
        for fault in (*FAULTS, 'five'):
            assert 'ready' in drivers[fault].stdout.readline(), f'fake {fault} did not start'
        for mode in ('realtime', 'lockstep'):
            checks[mode] = spawn(check_driver_argv('sim_' + mode, *params, *slow, '--move'))
        checks['odometry'] = spawn(check_driver_argv('sim_odom', *params, *slow, '--move',
                                                     '--progress-source', 'odometry'))
        for fault in FAULTS:
            extra = ('--move',) if fault == 'none' else ()
            checks[fault] = spawn(check_driver_argv(namespace(fault), LIMITS, *extra))
        checks['five'] = spawn(check_driver_argv('fake_five', LIMITS, '--joints', FIVE, '--move'))
        checks['nobody'] = spawn(check_driver_argv('nobody', LIMITS, '--discovery-timeout', '3'))
        results = {}
        for case, proc in checks.items():
            out, err = proc.communicate(timeout=90)
            results[case] = (proc.returncode, table(out), out + err)
        yield results
    finally:
        stop(*checks.values(), *drivers.values())


def assert_passes(rows, out):
    """Every row passes; the simulator and the fake drivers are not managed nodes."""
    lifecycle = rows.pop('driver lifecycle state')
    assert lifecycle[0] == 'SKIP' and 'not a managed node' in lifecycle[1], out
    assert len(rows) == 10 and all(result == 'PASS' for result, _ in rows.values()), out


def test_simulator_in_real_time_passes_with_move(reports):
    status, rows, out = reports['realtime']
    assert status == 0, out
    assert_passes(rows, out)


def test_the_simulators_odometry_is_checked_as_the_progress_topic(reports):
    status, rows, out = reports['odometry']
    assert status == 0, out
    assert {'odom rate', 'odom publishers', 'odom stamped', 'odom moves'} <= set(rows), out
    assert not any(name.startswith(c.WHEEL_ENCODER.name) for name in rows), out
    assert rows.pop('driver lifecycle state')[0] == 'SKIP', out
    assert all(result == 'PASS' for result, _ in rows.values()), out
    assert "frame 'odom'" in rows['odom stamped'][1]


def test_lockstep_simulator_fails_the_rates_and_says_why(reports):
    status, rows, out = reports['lockstep']
    assert status == 1, out
    failed = {name for name, (result, _) in rows.items() if result == 'FAIL'}
    assert failed == {'joint_states rate', 'wheel_encoder rate'}, out
    assert '/clock is published' in rows['joint_states rate'][1], out


def test_conforming_fake_driver_passes_with_move(reports):
    status, rows, out = reports['none']
    assert status == 0, out
    assert_passes(rows, out)
    assert 'reached in' in rows['commanded move'][1]


@pytest.mark.parametrize('fault, row, words', [
    ('wrong-names', 'joint_states names', 'missing joint1, joint2; got elbow, shoulder'),
    ('nan', 'joint_states finite', 'NaN/inf position in joint1'),
    ('silent-encoder', 'wheel_encoder rate', 'no messages'),
    ('encoder-jump', 'wheel_encoder plausible', 'impossible jump'),
    ('command-qos', 'commands subscribers', 'Volatile publisher and transient local'),
])
def test_broken_fake_driver_fails_on_its_line(reports, fault, row, words):
    status, rows, out = reports[fault]
    assert status == 1, out
    assert rows[row][0] == 'FAIL' and words in rows[row][1], out
    failed = {name for name, (result, _) in rows.items() if result == 'FAIL'}
    assert failed == {row}, out


def test_five_joint_fake_driver_passes_with_move(reports):
    status, rows, out = reports['five']
    assert status == 0, out
    assert_passes(rows, out)
    assert rows['joint_states names'][1] == 'j1, j2, j3, j4, j5 in all ' \
        f'{rows["joint_states names"][1].split()[-2]} messages', out
    assert 'j5 +0.000 -> +0.100' not in rows['commanded move'][1], out   # shortened row
    assert '(5 joints)' in rows['commanded move'][1], out


def test_nothing_running_fails_every_rate(reports):
    status, rows, out = reports['nobody']
    assert status == 1, out
    for row in ('joint_states rate', 'wheel_encoder rate', 'joint_states publishers',
                'commands subscribers'):
        assert rows[row][0] == 'FAIL', out
