"""Key numba's on-disk cache on a module's source and on the sources it depends on.

numba stamps a cached function with a SHA-256 of its own file only. Code it calls
in another module, and constants it freezes from another module (``PENALTY``,
``PUDDLES``, ...), can change without invalidating the cache, and the stale
machine code would then run silently. ``key_cache_on_sources`` replaces the stamp
of every cached dispatcher of a module by a hash of the module's file and of the
files it depends on, so editing any of them recompiles. Where numba's cache
object does not look as expected, or a source file cannot be read, caching is
turned off instead (slower, never stale).
"""
import hashlib
from pathlib import Path

from numba.core.caching import NullCache
from numba.core.registry import CPUDispatcher


def source_stamp(*files):
    """Return the SHA-256 digest of the given files' bytes, in order."""
    digest = hashlib.sha256()
    for name in files:
        digest.update(Path(name).read_bytes())
    return digest.digest()


def cached_dispatchers(namespace):
    """Return the jitted functions defined in module ``namespace`` (a globals() dict)."""
    return [obj for obj in namespace.values()
            if isinstance(obj, CPUDispatcher) and obj.__module__ == namespace['__name__']]


def key_cache_on_sources(namespace, *modules):
    """Stamp the numba cache of every jitted function of ``namespace`` with its sources.

    ``namespace`` is the calling module's ``globals()``; ``modules`` are the
    modules its jitted code calls or takes constants from. Call it at the end of
    the module, before any jitted function runs (numba reads the cache at the
    first call). Returns the stamp (None, with caching off, if a file is unreadable).
    """
    try:
        stamp = source_stamp(namespace['__file__'], *(m.__file__ for m in modules))
    except (OSError, TypeError):  # a source file is missing (e.g. only bytecode installed)
        stamp = None
    for dispatcher in cached_dispatchers(namespace):
        cache = dispatcher._cache
        if isinstance(cache, NullCache):
            continue
        cache_file = getattr(cache, '_cache_file', None)
        if stamp is not None and hasattr(cache_file, '_source_stamp'):
            cache_file._source_stamp = stamp
        else:
            dispatcher._cache = NullCache()
    return stamp
