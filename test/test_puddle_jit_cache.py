"""numba's on-disk cache is keyed on a module's dependencies too (``puddle.jit_cache``)."""
import importlib
import sys

from btac_ros.core import tree_policy
from btac_ros.puddle import dp, env, jit_cache, kernels, traces

USER_MODULE = """
import dep_mod
from dep_mod import VALUE
from numba import njit

from btac_ros.puddle.jit_cache import key_cache_on_sources


@njit(cache=True)
def frozen():
    return VALUE


key_cache_on_sources(globals(), dep_mod)
"""


def import_fresh(name):
    """Import module ``name`` anew: new dispatchers, which read numba's index from disk."""
    sys.modules.pop(name, None)
    importlib.invalidate_caches()
    return importlib.import_module(name)


def test_editing_a_dependency_recompiles(tmp_path, monkeypatch):
    # numba alone would load the cached machine code (VALUE = 1) after dep_mod changed.
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(sys, 'dont_write_bytecode', True)
    (tmp_path / 'user_mod.py').write_text(USER_MODULE)
    (tmp_path / 'dep_mod.py').write_text('VALUE = 1\n')
    try:
        import_fresh('dep_mod')
        assert import_fresh('user_mod').frozen() == 1
        frozen = import_fresh('user_mod').frozen
        assert frozen() == 1 and frozen.stats.cache_hits  # loaded from the disk cache
        (tmp_path / 'dep_mod.py').write_text('VALUE = 22\n')
        import_fresh('dep_mod')
        assert import_fresh('user_mod').frozen() == 22
    finally:
        sys.modules.pop('user_mod', None)
        sys.modules.pop('dep_mod', None)


def test_kernels_traces_and_dp_are_stamped_with_their_dependencies():
    assert traces.SOURCE_STAMP == jit_cache.source_stamp(traces.__file__)
    assert kernels.SOURCE_STAMP == jit_cache.source_stamp(
        kernels.__file__, env.__file__, traces.__file__, tree_policy.__file__)
    assert dp.SOURCE_STAMP == jit_cache.source_stamp(dp.__file__, kernels.__file__,
                                                     env.__file__)
    for module in (traces, kernels, dp):
        dispatchers = jit_cache.cached_dispatchers(vars(module))
        assert len(dispatchers) > 5
        for d in dispatchers:
            assert d._cache._cache_file._source_stamp == module.SOURCE_STAMP, d
