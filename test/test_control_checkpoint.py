"""Checkpoints: round trip, atomic writes, version / hash / shape checks, no pickle."""
import json
import os

import numpy as np
import pytest

from btac_ros.control import checkpoint as ck

SHAPES = {'w': (4,), 'theta': (3, 4)}


def save(path, **kw):
    args = {'params': {'w': np.arange(4.0), 'theta': np.ones((3, 4))}, 'step': 7,
            'rng_state': np.random.default_rng(3).bit_generator.state, 'config_hash': 'abc',
            'extra': {'distance_pulses': np.int64(-12)}}
    args.update(kw)
    return ck.save_checkpoint(path, **args)


def test_round_trip(tmp_path):
    path = save(tmp_path / 'c.npz')
    out = ck.load_checkpoint(path, config_hash='abc', shapes=SHAPES)
    np.testing.assert_array_equal(out['params']['w'], np.arange(4.0))
    assert out['step'] == 7 and int(out['extra']['distance_pulses']) == -12
    rng = np.random.default_rng()
    rng.bit_generator.state = out['rng_state']
    assert rng.random() == np.random.default_rng(3).random()
    with np.load(path, allow_pickle=False) as z:  # loads without pickle
        assert 'param/theta' in z.files
    assert os.listdir(tmp_path) == ['c.npz']  # no temporary file left


def test_a_failed_write_keeps_the_old_file(tmp_path, monkeypatch):
    path = save(tmp_path / 'c.npz')
    before = path.read_bytes()

    def boom(*a, **k):
        raise OSError('disk full')
    monkeypatch.setattr(ck.os, 'fsync', boom)
    with pytest.raises(OSError):
        save(path, step=8)
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ['c.npz']


@pytest.mark.parametrize('change, words', [
    ({'config_hash': 'other'}, 'another learner set-up'),
    ({'params': {'w': np.zeros(5), 'theta': np.ones((3, 4))}}, "'w' has shape"),
    ({'params': {'w': np.zeros(4)}}, "missing parameter 'theta'"),
    ({'params': {'w': np.array([0, np.nan, 0, 0]), 'theta': np.ones((3, 4))}}, 'not finite'),
])
def test_mismatches_are_refused(tmp_path, change, words):
    path = save(tmp_path / 'c.npz', **change)
    with pytest.raises(ck.CheckpointError, match=words):
        ck.load_checkpoint(path, config_hash='abc', shapes=SHAPES)


def test_wrong_version_and_corrupt_file(tmp_path, monkeypatch):
    path = save(tmp_path / 'c.npz')
    monkeypatch.setattr(ck, 'VERSION', 2)
    with pytest.raises(ck.CheckpointError, match='version 1, expected 2'):
        ck.load_checkpoint(path, config_hash='abc', shapes=SHAPES)
    bad = tmp_path / 'bad.npz'
    bad.write_bytes(path.read_bytes()[:100])
    with pytest.raises(ck.CheckpointError, match='unreadable'):
        ck.load_checkpoint(bad, config_hash='abc', shapes=SHAPES)


def test_object_arrays_are_not_loaded(tmp_path):
    path = tmp_path / 'p.npz'
    np.savez(path, version=np.array(1), config_hash=np.array('abc'), step=np.array(0),
             rng_state=np.array(json.dumps({})), **{'param/w': np.array([{}], dtype=object)})
    with pytest.raises(ck.CheckpointError, match='unreadable'):
        ck.load_checkpoint(path, config_hash='abc', shapes={'w': (1,)})


def test_stale_temporaries_of_a_killed_writer_are_removed(tmp_path):
    path = save(tmp_path / 'c.npz')
    (tmp_path / 'c.npz.ab12cd.tmp').write_bytes(b'half a file')  # as kill -9 leaves it
    (tmp_path / 'other.npz.ab12cd.tmp').write_bytes(b'not ours')
    assert ck.remove_stale_temporaries(path) == 1
    assert sorted(os.listdir(tmp_path)) == ['c.npz', 'other.npz.ab12cd.tmp']
    assert ck.remove_stale_temporaries(tmp_path / 'missing' / 'c.npz') == 0
    ck.load_checkpoint(path, config_hash='abc', shapes=SHAPES)  # the checkpoint is untouched


def test_live_parameters_round_trip(tmp_path):
    path = save(tmp_path / 'c.npz', live={'alpha_pi': 0.05, 'checkpoint_interval': 100})
    out = ck.load_checkpoint(path, config_hash='abc', shapes=SHAPES)
    assert out['live'] == {'alpha_pi': 0.05, 'checkpoint_interval': 100}
    assert ck.load_checkpoint(save(tmp_path / 'd.npz'), config_hash='abc',
                              shapes=SHAPES)['live'] == {}
