"""Host timing: latency of one single-window inference as the median of many calls (after warm-up), and
wall time with numba's JIT compilation measured apart (real-time factors exclude it)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import torch


def median_latency_us(fn, calls: int = 2000, warmup: int = 100) -> float:
    for _ in range(warmup):
        fn()
    times = np.empty(calls)
    for k in range(calls):
        t0 = time.perf_counter_ns()
        fn()
        times[k] = time.perf_counter_ns() - t0
    return float(np.median(times) / 1e3)


def torch_latency_us(model: torch.nn.Module, window: np.ndarray, calls: int = 2000) -> float:
    """Eager torch, one window ``(1, 10, n_inputs)``, one thread."""
    x = torch.from_numpy(np.ascontiguousarray(window, dtype=np.float32))
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with torch.inference_mode():
            return median_latency_us(lambda: model(x), calls)
    finally:
        torch.set_num_threads(threads)


def onnxruntime_latency_us(onnx_path: Path, window: np.ndarray, calls: int = 2000) -> float:
    from smasense.export.onnx_export import onnx_session

    session = onnx_session(onnx_path)
    feed = {session.get_inputs()[0].name: np.ascontiguousarray(window, dtype=np.float32)}
    return median_latency_us(lambda: session.run(None, feed), calls)
