"""Child processes of the ``btac`` commands: every node is started and stopped here.

A node runs in its own process group (so SIGINT reaches it and its children, never the
command itself), inherits the environment as it is (the ROS wheels re-execute Python with
their library path), and writes stdout and stderr to one log file. A node that had to be
killed (SIGKILL) leaves Fast DDS shared-memory files in /dev/shm; :func:`remove_stale_shm`
removes those whose owner is gone, as ``fastdds shm clean`` does.
"""
import fcntl
import os
import pathlib
import re
import signal
import subprocess

STOP_WAIT = (5.0, 3.0)  # s to wait after SIGINT, then after SIGTERM, before SIGKILL


def start(argv, env, log_path=None, stdin=subprocess.DEVNULL):
    """Start ``argv`` in its own process group, output to ``log_path`` (None: inherited).

    ``stdin``: none by default; None inherits this process's (the keyboard gamepad's keys).
    """
    if log_path is None:
        return subprocess.Popen(argv, env=env, stdin=stdin, start_new_session=True)
    log = open(log_path, 'w')
    try:
        return subprocess.Popen(argv, env=env, stdout=log, stderr=subprocess.STDOUT,
                                stdin=stdin, start_new_session=True)
    finally:
        log.close()


def stop(proc, waits=STOP_WAIT):
    """Stop ``proc``'s process group: SIGINT, then SIGTERM, then SIGKILL; return its code."""
    for sig, wait in ((signal.SIGINT, waits[0]), (signal.SIGTERM, waits[1]),
                      (signal.SIGKILL, None)):
        if proc.poll() is not None:
            break
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        if sig == signal.SIGKILL:
            proc.wait()
            remove_stale_shm()
            break
        try:
            proc.wait(timeout=wait)
        except subprocess.TimeoutExpired:
            continue
    return proc.wait()


# A Fast DDS segment or port and its lock files: '<name>_el' (and '_sl' for ports) are
# locked (flock) while a live process has the segment open.
_SHM_LOCK = re.compile(r'^(fastrtps_[0-9a-z]{16}|fastrtps_port\d{1,5})_(el|sl)$')


def _unlocked(path):
    """Return True when nobody holds a lock on ``path`` (taking it for an instant)."""
    try:
        with open(path, 'rb') as f:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
    except OSError:
        return False


def remove_stale_shm(shm_dir='/dev/shm'):
    """Remove the Fast DDS shared-memory files of processes that are gone; return the count.

    A segment (or port) whose lock file nobody holds is a killed process's: its segment,
    lock files and (ports) semaphore go. Segments in use keep their locks and stay.
    """
    shm = pathlib.Path(shm_dir)
    try:
        names = os.listdir(shm)
    except FileNotFoundError:
        return 0
    removed = 0
    for name in names:
        match = _SHM_LOCK.match(name)
        if match is None or not _unlocked(shm / name):
            continue
        base = match.group(1)
        for stale in (base, f'{base}_el', f'{base}_sl', f'sem.{base}_mutex'):
            try:
                os.remove(shm / stale)
                removed += 1
            except FileNotFoundError:
                pass
    return removed
