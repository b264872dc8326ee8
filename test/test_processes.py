"""Child processes of the btac commands: stop escalates, stale Fast DDS files are removed."""
import fcntl
import subprocess
import sys
import time

from btac_ros.control import processes

SEGMENT = 'fastrtps_0123456789abcdef'


def make_shm(folder, names):
    for name in names:
        (folder / name).write_bytes(b'')


def test_stale_segments_and_ports_go_and_the_ones_in_use_stay(tmp_path):
    live = 'fastrtps_fedcba9876543210'
    make_shm(tmp_path, [SEGMENT, f'{SEGMENT}_el', live, f'{live}_el', 'fastrtps_port7411',
                        'fastrtps_port7411_el', 'fastrtps_port7411_sl',
                        'sem.fastrtps_port7411_mutex', 'unrelated_el'])
    with open(tmp_path / f'{live}_el', 'rb') as held:
        fcntl.flock(held, fcntl.LOCK_SH)            # a live participant holds its lock
        removed = processes.remove_stale_shm(tmp_path)
    assert removed == 6
    assert sorted(p.name for p in tmp_path.iterdir()) == [live, f'{live}_el', 'unrelated_el']


def test_a_missing_shm_folder_removes_nothing(tmp_path):
    assert processes.remove_stale_shm(tmp_path / 'none') == 0


def test_stop_escalates_to_sigkill_for_a_process_that_ignores_sigint_and_sigterm(tmp_path):
    code = ('import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); '
            'signal.signal(signal.SIGTERM, signal.SIG_IGN); print("up", flush=True); '
            'time.sleep(60)')
    proc = processes.start([sys.executable, '-c', code], None, tmp_path / 'p.log')
    while 'up' not in (tmp_path / 'p.log').read_text():
        assert proc.poll() is None
        time.sleep(0.01)
    assert processes.stop(proc, waits=(0.2, 0.2)) == -9
    assert isinstance(proc, subprocess.Popen) and proc.poll() == -9
