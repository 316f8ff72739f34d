"""Build the generated C on the host (warnings as errors) and call it through ctypes."""

from __future__ import annotations

import ctypes
import shutil
import subprocess
from pathlib import Path

import numpy as np

from smasense.errors import SmasenseError

HOST_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2")


def host_compiler() -> str:
    for cc in ("cc", "gcc", "clang"):
        if shutil.which(cc):
            return cc
    raise SmasenseError("no C compiler (cc, gcc or clang) on PATH: needed to build the exported C")


def compile_shared(c_file: Path, out: Path) -> Path:
    """``c_file`` -> shared library ``out`` with ``-std=c99 -Wall -Wextra -Werror``."""
    cmd = [host_compiler(), *HOST_FLAGS, "-shared", "-fPIC", str(c_file), "-o", str(out)]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        raise SmasenseError(f"{c_file}: C build failed ({' '.join(cmd)}):\n{result.stderr}")
    return out


class HostModel:
    """The exported network and streaming API, loaded from a host build."""

    def __init__(self, library: Path, prefix: str, window: int, inputs: int):
        self.lib = ctypes.CDLL(str(library))
        self.prefix, self.window, self.inputs = prefix, window, inputs
        f32p = np.ctypeslib.ndpointer(np.float32, flags="C_CONTIGUOUS")
        i32p = np.ctypeslib.ndpointer(np.int32, flags="C_CONTIGUOUS")
        self._net_batch = getattr(self.lib, f"{prefix}_net_batch")
        self._net_batch.argtypes = [f32p, ctypes.c_int, f32p]
        self._init = getattr(self.lib, f"{prefix}_stream_init")
        self._init.argtypes = [ctypes.c_void_p]
        self._run = getattr(self.lib, f"{prefix}_stream_run")
        self._run.argtypes = [ctypes.c_void_p, f32p, f32p, ctypes.c_int, f32p, i32p]
        self._step = getattr(self.lib, f"{prefix}_stream_step")
        self._step.argtypes = [ctypes.c_void_p, ctypes.c_float, ctypes.c_float, ctypes.POINTER(ctypes.c_int)]
        self._step.restype = ctypes.c_float
        size = getattr(self.lib, f"{prefix}_stream_size")
        size.restype = ctypes.c_uint
        self._state = ctypes.create_string_buffer(int(size()))
        self._ready = ctypes.c_int(0)
        self._ready_ref = ctypes.byref(self._ready)
        # for compiled callers (numba): the tick function with plain pointers, and the addresses to pass
        self.raw_step = self.lib[f"{prefix}_stream_step"]
        self.raw_step.argtypes = [ctypes.c_void_p, ctypes.c_float, ctypes.c_float, ctypes.c_void_p]
        self.raw_step.restype = ctypes.c_float
        self.state_address = ctypes.addressof(self._state)
        self.ready_address = ctypes.addressof(self._ready)
        self.reset()

    def net(self, windows: np.ndarray) -> np.ndarray:
        """``(n, window, inputs)`` physical-unit windows -> ``(n,)`` mm."""
        w = np.ascontiguousarray(windows, dtype=np.float32)
        if w.shape[1:] != (self.window, self.inputs):
            raise ValueError(f"windows must be (n, {self.window}, {self.inputs}), got {w.shape}")
        out = np.empty(len(w), dtype=np.float32)
        self._net_batch(w, len(w), out)
        return out

    def reset(self) -> None:
        self._init(self._state)

    def stream(self, v_V: np.ndarray, i_mA: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Feed whole arrays of raw samples, one tick each; returns (estimate mm, ready)."""
        v = np.ascontiguousarray(v_V, dtype=np.float32)
        i = np.ascontiguousarray(i_mA, dtype=np.float32)
        out = np.empty(len(v), dtype=np.float32)
        ready = np.empty(len(v), dtype=np.int32)
        self._run(self._state, v, i, len(v), out, ready)
        return out, ready.astype(bool)

    def step(self, v_V: float, i_mA: float) -> tuple[float, bool]:
        """One tick (the closed loop's call: no allocation here)."""
        y = self._step(self._state, v_V, i_mA, self._ready_ref)
        return y, self._ready.value != 0
