"""numba's on-disk cache is keyed on a module's dependencies too (``fast.jit_cache``)."""
import os
import subprocess
import sys

from btac_ros.core import puddle_dp
from btac_ros.core.envs import puddle_world
from btac_ros.core.fast import jit_cache, kernels

USER_MODULE = """
import dep_mod
from dep_mod import VALUE
from numba import njit

from btac_ros.core.fast.jit_cache import key_cache_on_sources


@njit(cache=True)
def frozen():
    return VALUE


key_cache_on_sources(globals(), dep_mod)
"""


def frozen_value(folder):
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE='1')
    env.pop('NUMBA_CACHE_DIR', None)
    result = subprocess.run([sys.executable, '-c', 'import user_mod; print(user_mod.frozen())'],
                            cwd=folder, env=env, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    return int(result.stdout)


def test_editing_a_dependency_recompiles(tmp_path):
    # numba alone would load the cached machine code (VALUE = 1) after dep_mod changed.
    (tmp_path / 'user_mod.py').write_text(USER_MODULE)
    (tmp_path / 'dep_mod.py').write_text('VALUE = 1\n')
    assert frozen_value(tmp_path) == 1
    assert list((tmp_path / '__pycache__').glob('user_mod.frozen-*.nbi'))  # it was cached
    (tmp_path / 'dep_mod.py').write_text('VALUE = 22\n')
    assert frozen_value(tmp_path) == 22


def test_kernels_and_dp_are_stamped_with_their_dependencies():
    assert kernels.SOURCE_STAMP == jit_cache.source_stamp(kernels.__file__,
                                                         puddle_world.__file__)
    assert puddle_dp.SOURCE_STAMP == jit_cache.source_stamp(
        puddle_dp.__file__, kernels.__file__, puddle_world.__file__)
    for module in (kernels, puddle_dp):
        dispatchers = jit_cache.cached_dispatchers(vars(module))
        assert len(dispatchers) > 5
        for d in dispatchers:
            assert d._cache._cache_file._source_stamp == module.SOURCE_STAMP, d
