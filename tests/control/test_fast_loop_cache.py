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
