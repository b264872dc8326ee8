"""Child processes of the ``btac`` commands: every node is started and stopped here.

A node runs in its own process group (so SIGINT reaches it and its children, never the
command itself), inherits the environment as it is (the ROS wheels re-execute Python with
their library path), and writes stdout and stderr to one log file.
"""
import os
import signal
import subprocess

STOP_WAIT = (5.0, 3.0)  # s to wait after SIGINT, then after SIGTERM, before SIGKILL


def start(argv, env, log_path=None):
    """Start ``argv`` in its own process group, output to ``log_path`` (None: inherited)."""
    if log_path is None:
        return subprocess.Popen(argv, env=env, stdin=subprocess.DEVNULL,
                                start_new_session=True)
    log = open(log_path, 'w')
    try:
        return subprocess.Popen(argv, env=env, stdout=log, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True)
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
        try:
            proc.wait(timeout=wait)
        except subprocess.TimeoutExpired:
            continue
    return proc.wait()
