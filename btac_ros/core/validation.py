"""Input checks shared by the core: each raises ValueError naming what is wrong.

Feature vectors are accepted in two forms (``check_features``):

* dense: a 1-D float array of length ``n_features``;
* sparse: a pair ``(idx, val)`` of equal-length 1-D arrays, ``idx`` integer
  feature indices in ``[0, n_features)`` and strictly increasing (as
  ``TileCoder.active`` returns them), ``val`` their values; features not listed
  are 0.

Both are converted to a sparse pair of new arrays (so a caller may reuse its
buffers), which every learner uses internally.
"""
import math
import numbers
import operator

import numpy as np

_SMALL = 64


def check_n_actions(n_actions, name='n_actions'):
    """Return ``n_actions`` as an int, or raise ValueError unless it is an integer >= 2."""
    if isinstance(n_actions, (bool, np.bool_)) or not isinstance(n_actions, numbers.Integral):
        raise ValueError(f'{name} must be an integer >= 2, got {n_actions!r}')
    if n_actions < 2:
        raise ValueError(f'{name} must be >= 2, got {n_actions}')
    return int(n_actions)


def check_positive_int(value, name):
    """Return ``value`` as an int, or raise ValueError unless it is an integer >= 1."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral) \
            or value < 1:
        raise ValueError(f'{name} must be a positive integer, got {value!r}')
    return int(value)


def check_shape(shape, name='shape'):
    """Return an action grid ``shape`` as a tuple of ints >= 1, at least 2 actions, or raise."""
    shape = tuple(np.atleast_1d(np.asarray(shape)).tolist())
    if not shape:
        raise ValueError(f'{name} must have at least one dimension')
    shape = tuple(check_positive_int(n, f'{name} entry') for n in shape)
    check_n_actions(math.prod(shape), f'number of actions (prod({name}))')
    return shape


def check_action(action, n_actions, name='action'):
    """Return ``action`` as an int in [0, n_actions), or raise ValueError."""
    if isinstance(action, np.ndarray) and action.shape == () \
            and np.issubdtype(action.dtype, np.integer):
        action = action.item()
    if isinstance(action, (bool, np.bool_)) or not isinstance(action, numbers.Integral):
        raise ValueError(f'{name} must be an integer in [0, {n_actions}), got {action!r}')
    if not 0 <= action < n_actions:
        raise ValueError(f'{name} must be in [0, {n_actions}), got {action}')
    return int(action)


def check_rate(value, name, low=0.0, high=None):
    """Return ``value`` as a float in [low, high] (no upper bound if None), or raise."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a number, got {value!r}') from None
    if not np.isfinite(v) or v < low or (high is not None and v > high):
        bound = f'[{low}, {high}]' if high is not None else f'>= {low}'
        raise ValueError(f'{name} must be a finite number {bound}, got {value!r}')
    return v


def _as_float_array(x, name, copy=None):
    try:
        return np.array(x, dtype=np.float64, copy=copy)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be numeric, got {x!r}') from None


def check_features(x, n_features, name='x'):
    """Return feature vector ``x`` as a new sparse pair ``(idx int64, val float64)``.

    ``x`` is dense (1-D, length ``n_features``) or sparse ``(idx, val)`` (see the
    module docstring). Raises ValueError on a wrong size, non-finite values,
    out-of-range or non-increasing indices.
    """
    if isinstance(x, tuple):
        if len(x) != 2:
            raise ValueError(f'{name} as a sparse pair must be (idx, val), got {len(x)} items')
        idx, val = x
        if isinstance(idx, np.ndarray) and idx.dtype == np.int64:
            idx = idx.copy()
        else:
            idx = np.asarray(idx)
            if idx.dtype == object or idx.size and not np.issubdtype(idx.dtype, np.integer):
                raise ValueError(f'{name}: sparse idx must be integers, got dtype {idx.dtype}')
            idx = idx.astype(np.int64)
        val = _as_float_array(val, name, copy=True)
        if idx.ndim != 1 or val.shape != idx.shape:
            raise ValueError(f'{name}: sparse idx and val must be 1-D of equal length, got '
                             f'shapes {idx.shape} and {val.shape}')
        if idx.size <= _SMALL:
            # Plain Python is cheaper than numpy calls on a handful of entries.
            il = idx.tolist()
            increasing = all(map(operator.lt, il, il[1:]))
            in_range = not il or (il[0] >= 0 and il[-1] < n_features)
            finite = all(map(math.isfinite, val.tolist()))
        else:
            increasing = bool(np.all(idx[1:] > idx[:-1]))
            in_range = bool(idx[0] >= 0 and idx[-1] < n_features)
            finite = bool(np.all(np.isfinite(val)))
        if not increasing:
            raise ValueError(f'{name}: sparse idx must be strictly increasing, got {idx}')
        if not in_range:
            raise ValueError(f'{name}: sparse idx must lie in [0, {n_features}), got {idx}')
        if not finite:
            raise ValueError(f'{name} has non-finite values')
        return idx, val
    dense = _as_float_array(x, name)
    if dense.shape != (n_features,):
        raise ValueError(f'{name} must have shape ({n_features},), got {dense.shape}')
    if not np.all(np.isfinite(dense)):
        raise ValueError(f'{name} has non-finite values')
    idx = np.flatnonzero(dense)
    return idx, dense[idx]


def check_reward(reward):
    """Return ``reward`` as a finite float, or raise ValueError."""
    try:
        r = float(reward)
    except (TypeError, ValueError):
        raise ValueError(f'reward must be a number, got {reward!r}') from None
    if not math.isfinite(r):
        raise ValueError(f'reward must be finite, got {reward!r}')
    return r


def as_rng(rng):
    """Return a numpy Generator: ``rng`` itself, or ``default_rng(rng)`` for a seed/None."""
    if isinstance(rng, np.random.Generator):
        return rng
    return np.random.default_rng(rng)


def check_state_dict(state, expected):
    """Check ``state`` has exactly the keys of ``expected`` {key: shape}; return float copies.

    Raises ValueError naming the first missing, unknown, wrongly shaped or
    non-finite key.
    """
    if not isinstance(state, dict):
        raise ValueError(f'state_dict must be a dict, got {type(state).__name__}')
    missing = sorted(set(expected) - set(state))
    extra = sorted(set(state) - set(expected))
    if missing:
        raise ValueError(f'state_dict is missing key {missing[0]!r}')
    if extra:
        raise ValueError(f'state_dict has unknown key {extra[0]!r}')
    out = {}
    for key, shape in expected.items():
        try:
            arr = np.array(state[key], dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f'state_dict[{key!r}] is not a numeric array') from None
        if arr.shape != tuple(shape):
            raise ValueError(f'state_dict[{key!r}] must have shape {tuple(shape)}, '
                             f'got {arr.shape}')
        if not np.all(np.isfinite(arr)):
            raise ValueError(f'state_dict[{key!r}] has non-finite values')
        out[key] = arr
    return out
