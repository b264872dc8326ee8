"""The learner's per-step CSV ``step,reward,distance_cm``, resumable after a crash."""
import os
import pathlib

HEADER = 'step,reward,distance_cm\n'
FLUSH_EVERY = 100  # rows between flushes (and at every checkpoint)


def keep_rows_up_to(path, step):
    """Rewrite the log at ``path`` with only its complete rows of steps <= ``step``.

    Steps done after the checkpoint a learner resumes from were lost with it: they are
    dropped, so every step appears once. The rewrite is atomic (a temporary file, then
    ``os.replace``). Step 0 or no file: a fresh log with just the header.
    """
    path = pathlib.Path(path)
    rows = []
    if step and path.exists():
        for line in path.read_text().splitlines(keepends=True)[1:]:
            head = line.split(',', 1)[0]
            if line.endswith('\n') and head.isdigit() and int(head) <= step:
                rows.append(line)
    tmp = path.with_suffix('.tmp')
    tmp.write_text(HEADER + ''.join(rows))
    os.replace(tmp, path)
    return len(rows)


class StepLog:
    """Append-only step log: one row per learning step, flushed every ``FLUSH_EVERY`` rows."""

    def __init__(self, path, resume_step=0):
        path = pathlib.Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self.kept = keep_rows_up_to(path, resume_step)
        self._file = open(path, 'a')

    def write(self, step, reward, distance_m):
        """Append the row of ``step`` (distance in m, written in cm)."""
        self._file.write(f'{step},{reward},{distance_m * 100:.4f}\n')
        if step % FLUSH_EVERY == 0:
            self._file.flush()

    def flush(self):
        """Write the buffered rows to the file."""
        self._file.flush()

    def close(self):
        """Flush and close."""
        self._file.close()
