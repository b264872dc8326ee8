"""Deferred eligibility traces (``puddle.traces``) equal the dense updates of Fig. 3."""
import numpy as np

from btac_ros.puddle import traces
from btac_ros.puddle.traces import (
    FOLD_SCALE, new_column_trace, new_packed_trace, new_scale, new_trace, packed_add,
    packed_fold, packed_read, trace_add, trace_advance, trace_fold, trace_fold_columns,
    trace_read)


def test_deferred_trace_equals_dense_update():
    """E/S/H deferral with folds reproduces e <- c e + phi; w <- w + alpha delta e."""
    rng = np.random.default_rng(7)
    size, c, alpha = 50, 0.9, 0.1
    w_dense = np.zeros(size)
    e = np.zeros(size)
    tr, sc = new_trace(np.zeros(size)), new_scale()
    folds = 0
    for t in range(400):
        if t == 250:  # episode boundary: traces reset
            e[:] = 0.0
            sc = trace_fold(tr, sc, False, 0.0)
        p = rng.choice(size, 3, replace=False)
        phi = rng.normal(size=3)
        delta = rng.normal()
        read = np.array([trace_read(tr, sc, q) for q in range(size)])
        np.testing.assert_allclose(read, w_dense, rtol=1e-10, atol=1e-12)
        e[p] += phi
        w_dense += alpha * delta * e
        e *= c
        for q, g in zip(p, phi):
            trace_add(tr, sc, q, g)
        sc = trace_advance(sc, alpha * delta, 1.0 / c)
        if sc.c_neg_t > FOLD_SCALE:
            sc = trace_fold(tr, sc, True, 0.0)
            folds += 1
            np.testing.assert_allclose(tr.E, e, rtol=1e-10, atol=1e-14)
            assert sc == (0.0, 1.0)
    sc = trace_fold(tr, sc, False, 0.0)
    np.testing.assert_allclose(tr.w0, w_dense, rtol=1e-10, atol=1e-12)
    assert folds > 3 and tr.live[-1] == 0 and not tr.E.any()


def test_column_trace_equals_dense_update():
    """A feature-major n x m trace touched by whole features (the flat actor's)."""
    rng = np.random.default_rng(9)
    n, m, c, alpha = 12, 5, 0.9, 0.1
    w_dense = np.zeros(n * m)
    e = np.zeros(n * m)
    tr, sc = new_column_trace(np.zeros(n * m), n), new_scale()
    out = np.empty(m)
    for _ in range(300):
        idx = np.sort(rng.choice(n, 3, replace=False)).astype(np.int64)
        val = rng.random(3)
        coef = rng.normal(size=m)
        delta = rng.normal()
        traces.row_values(out, tr, sc, idx, val)
        np.testing.assert_allclose(out, w_dense.reshape(n, m)[idx].T @ val, rtol=1e-9,
                                   atol=1e-12)
        e.reshape(n, m)[idx] += np.outer(val, coef)
        w_dense += alpha * delta * e
        e *= c
        for i in idx:
            traces.mark_live(tr.live, tr.live_idx, i)
        traces.accumulate_rows(tr, sc, idx, val, coef)
        sc = trace_advance(sc, alpha * delta, 1.0 / c)
        if sc.c_neg_t > FOLD_SCALE:
            sc = trace_fold_columns(tr, sc, m, True, 0.0)
            np.testing.assert_allclose(tr.E, e, rtol=1e-10, atol=1e-14)
    trace_fold_columns(tr, sc, m, False, 0.0)
    np.testing.assert_allclose(tr.w0, w_dense, rtol=1e-10, atol=1e-12)
    assert tr.live[-1] == 0 and not tr.E.any()


def test_packed_trace_equals_separate_arrays():
    """The tree actor's packed rows give the separate arrays' values, bit for bit."""
    rng = np.random.default_rng(8)
    size, inv_c = 40, 1.0 / 0.9
    tr, sc = new_trace(rng.normal(size=size)), new_scale()
    pt, packed_sc = new_packed_trace(tr.w0), new_scale()
    for t in range(300):
        if t == 200:
            sc = trace_fold(tr, sc, False, 1e-6)
            packed_sc = packed_fold(pt, packed_sc, False, 1e-6)
        for q, phi in zip(rng.choice(size, 4, replace=False), rng.normal(size=4)):
            trace_add(tr, sc, q, phi)
            packed_add(pt, packed_sc, q, phi)
        alpha_delta = 0.1 * rng.normal()
        sc = trace_advance(sc, alpha_delta, inv_c)
        packed_sc = trace_advance(packed_sc, alpha_delta, inv_c)
        if sc.c_neg_t > FOLD_SCALE:
            sc = trace_fold(tr, sc, True, 1e-6)
            packed_sc = packed_fold(pt, packed_sc, True, 1e-6)
            assert pt.n_live[0] == tr.live[-1] > 0
        reads = [trace_read(tr, sc, q) for q in range(size)]
        assert reads == [packed_read(pt, packed_sc, q) for q in range(size)]
    np.testing.assert_array_equal(pt.T[:, 0], tr.w0)
    np.testing.assert_array_equal(pt.T[:, 1], tr.E)
    np.testing.assert_array_equal(pt.T[:, 3], tr.live[:-1])
