"""Compiled loops of ``SparseNodeStore``: its hash table and its per-step trace rules.

The table maps a key ``j * n_features + i`` of entry (node j, feature i) to its slot s >= 1
by open addressing: ``keys`` (int64, -1 = empty) and ``slots`` (int32), linear probing from
a multiplicative hash mapped onto the table's size (any size, so it can grow by 1.5).
The rules are those of the dense arrays, entry
by entry and in the same order (``accumulate_actor_trace``, ``apply_update``,
``decay_trace``), so the results are the same to the last bit. Only this module's own code
is compiled, so numba's cache stamp (this file) is the whole key.
"""
import numpy as np
from numba import njit

EMPTY = -1
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)  # Fibonacci hashing: 2^64 / golden ratio
_OPTS = {'cache': True, 'nogil': True}


@njit(**_OPTS)
def _position(keys, key):
    """Return the table position of ``key``, or of the empty place where it would go."""
    size = keys.size
    high = (np.uint64(key) * _GOLDEN) >> np.uint64(32)
    h = np.int64((high * np.uint64(size)) >> np.uint64(32))
    while keys[h] != key and keys[h] != EMPTY:
        h += 1
        if h == size:
            h = 0
    return h


@njit(**_OPTS)
def lookup(keys, slots, base, idx, out):
    """Set ``out[a]`` to the slot of key ``base + idx[a]`` (0: absent); return how many exist."""
    found = 0
    for a in range(idx.size):
        h = _position(keys, base + idx[a])
        if keys[h] == EMPTY:
            out[a] = 0
        else:
            out[a] = slots[h]
            found += 1
    return found


@njit(**_OPTS)
def insert_all(keys, slots, new_keys, new_slots):
    """Put every (new_keys[k], new_slots[k]) into an empty table (grown or loaded)."""
    for k in range(new_keys.size):
        h = _position(keys, new_keys[k])
        keys[h] = new_keys[k]
        slots[h] = new_slots[k]


@njit(**_OPTS)
def accumulate(keys, slots, n_features, rows, coef, idx, val, e_pi, n_slots, w0,
               revived, n_revived, in_revived):
    """Sec. 3.3 step (6), eq. (9): e_pi_ji <- coef_j x_i + e_pi_ji on the path's entries.

    Absent entries get the next slots, row-major over (rows, idx). An entry older than the
    window (slot < w0) whose trace is 0 becomes live: it joins ``revived`` (once). The
    caller has made room for rows.size * idx.size new slots, table places and revived.
    Returns (n_slots, n_revived).
    """
    for r in range(rows.size):
        base = rows[r] * n_features
        c = coef[r]
        for a in range(idx.size):
            key = base + idx[a]
            h = _position(keys, key)
            if keys[h] == EMPTY:
                keys[h] = key
                slots[h] = n_slots
                s = n_slots
                n_slots += 1
            else:
                s = slots[h]
                if s < w0 and e_pi[s] == 0.0 and not in_revived[s]:
                    revived[n_revived] = s
                    n_revived += 1
                    in_revived[s] = True
            e_pi[s] += c * val[a]
    return n_slots, n_revived


@njit(**_OPTS)
def update(theta, e_pi, w0, n_slots, revived, n_revived, step, c):
    """Sec. 3.3 steps (6) then (7) on the live traces, in one pass over them.

    (6) theta <- theta + step * e_pi (step = alpha_pi delta, Fig. 3 step (4));
    (7) e_pi <- c * e_pi (c = gamma lambda_pi).
    """
    for s in range(w0, n_slots):
        e = e_pi[s]
        theta[s] += e * step
        e_pi[s] = e * c
    for k in range(n_revived):
        s = revived[k]
        e = e_pi[s]
        theta[s] += e * step
        e_pi[s] = e * c
