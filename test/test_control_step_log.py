"""Step log: rows as the golden graph writes them, resume keeps only checkpointed steps."""
from btac_ros.control.step_log import FLUSH_EVERY, HEADER, keep_rows_up_to, StepLog


def test_rows_and_flushing(tmp_path):
    path = tmp_path / 'sub' / 'steps.csv'
    log = StepLog(path)
    log.write(1, 3, 0.0123456)
    assert path.read_text() == HEADER  # buffered
    for step in range(2, FLUSH_EVERY + 1):
        log.write(step, -1, 0.0)
    lines = path.read_text().splitlines()
    assert lines[1] == '1,3,1.2346' and len(lines) == FLUSH_EVERY + 1
    log.close()


def test_resume_drops_rows_after_the_checkpoint_and_partial_lines(tmp_path):
    path = tmp_path / 'steps.csv'
    path.write_text(HEADER + ''.join(f'{s},1,0.0000\n' for s in range(1, 8)) + '8,1,0.0')
    assert keep_rows_up_to(path, 5) == 5
    log = StepLog(path, resume_step=5)
    log.write(6, 2, 0.01)
    log.close()
    lines = path.read_text().splitlines()
    assert [int(x.split(',')[0]) for x in lines[1:]] == [1, 2, 3, 4, 5, 6]
    assert lines[-1] == '6,2,1.0000'
    assert not (tmp_path / 'steps.tmp').exists()


def test_a_fresh_start_empties_an_old_log(tmp_path):
    path = tmp_path / 'steps.csv'
    path.write_text(HEADER + '1,1,0.0\n')
    StepLog(path, resume_step=0).close()
    assert path.read_text() == HEADER
