"""The compiled closed loop is cached on disk, and its cache goes stale when a kernel compiled into it changes."""

from __future__ import annotations

import hashlib
from pathlib import Path

from smasense.control import fast_loop, monitor
from smasense.rig import physics


def test_cached_and_keyed_on_the_kernels_compiled_into_it():
    stamp = fast_loop._loop._cache._cache_file._source_stamp   # what numba compares with a cache index's stamp
    digest = hashlib.sha256(b"".join(Path(m.__file__).read_bytes() for m in (physics, monitor))).hexdigest()
    # numba's own stamp alone (this file's mtime and size) would keep a loop compiled with an older physics.py
    assert isinstance(stamp, tuple) and stamp[1] == digest


def test_a_numba_without_the_stamp_attribute_gets_no_cache_rather_than_a_stale_one():
    """numba internals may change: where the cache index has no ``_source_stamp``, the loop is compiled per
    process (never served from a cache keyed on fast_loop.py alone)."""
    from numba.core.caching import NullCache

    class Dispatcher:
        class _cache:
            _cache_file = object()   # no _source_stamp

    d = Dispatcher()
    assert fast_loop._key_cache_on_dependencies(d) is False and isinstance(d._cache, NullCache)
    assert fast_loop.LOOP_CACHED is True    # the pinned numba: cached, keyed on the kernels (test above)
