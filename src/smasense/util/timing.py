"""Timing that leaves out numba's JIT: a real-time factor or latency is the work, not its compilation.

Generic (no torch, no project imports): the simulate stage, the closed loop and the profiling use it alike.
"""

from __future__ import annotations

import time


class JitExcludingTimer:
    """Wall time of a region and, apart, the time numba spent compiling or loading compiled code in it:
    every compile and every load from numba's cache holds its compiler lock, so the lock's outermost
    intervals are the JIT time. ``timer = JitExcludingTimer().start()`` ... ``timer.stop()``."""

    KIND = "numba:compiler_lock"

    def __init__(self):
        from numba.core.event import RecordingListener

        self._listener = RecordingListener()
        self.wall_s = self.jit_s = 0.0

    def start(self) -> "JitExcludingTimer":
        from numba.core.event import register

        register(self.KIND, self._listener)
        self._t0 = time.perf_counter()
        return self

    def stop(self) -> "JitExcludingTimer":
        from numba.core.event import unregister

        self.wall_s = time.perf_counter() - self._t0
        unregister(self.KIND, self._listener)
        self.jit_s = _outermost_seconds(self._listener.buffer)
        return self

    @property
    def run_s(self) -> float:
        """The region without JIT compilation: what a real-time factor is computed from."""
        return max(self.wall_s - self.jit_s, 1e-9)


def _outermost_seconds(events: list) -> float:
    """Total time inside the outermost of nested (start, end) events (numba nests its compiler lock)."""
    total, depth, started = 0.0, 0, 0.0
    for stamp, event in events:
        if event.is_start:
            if depth == 0:
                started = stamp
            depth += 1
        else:
            depth -= 1
            if depth == 0:
                total += stamp - started
    return total
