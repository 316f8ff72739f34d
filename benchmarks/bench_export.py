"""Host latency of one self-sensing estimate: the C streaming tick, an onnxruntime single-window call and
torch eager, side by side (medians of many calls, one thread).

    python benchmarks/bench_export.py [--wire type1] [--model nn10]

Needs the export stage's outputs (models/exports/<wire>/<model>/).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from smasense.export.c_build import HostModel, compile_shared
from smasense.export.onnx_export import NormalizedNet
from smasense.features.normalization import Normalization
from smasense.nets.train import load_net
from smasense.profiling.latency import median_latency_us, onnxruntime_latency_us, torch_latency_us


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--wire", default="type1")
    ap.add_argument("--model", default="nn10")
    ap.add_argument("--calls", type=int, default=20000)
    args = ap.parse_args()
    net, card = load_net(Path("models") / args.wire / args.model)
    export_dir = Path("models") / "exports" / args.wire / args.model
    norm = Normalization.from_dict(card["normalization"])
    window = np.asarray(norm.mean, dtype=np.float32)[None, None, :].repeat(card["window"]["n_samples"], axis=1)
    prefix = f"sma_{args.model}"
    with tempfile.TemporaryDirectory() as tmp:
        host = HostModel(compile_shared(export_dir / "c" / f"{prefix}.c", Path(tmp) / "m.so"), prefix,
                         window.shape[1], window.shape[2])
        host.stream(np.full(2000, 5.0), np.full(2000, 50.0))  # steady state: window full
        c_tick = median_latency_us(lambda: host.step(5.0, 50.0), args.calls)
        c_net = median_latency_us(lambda: host.net(window), args.calls)
        n = 300_000
        v, i = np.full(n, 5.0, np.float32), np.full(n, 50.0, np.float32)
        t0 = time.perf_counter()
        host.stream(v, i)
        c_batch_tick = (time.perf_counter() - t0) / n * 1e6
    ort = onnxruntime_latency_us(export_dir / "model.onnx", window, args.calls // 4)
    tor = torch_latency_us(NormalizedNet(net, norm).eval(), window, args.calls // 4)
    print(f"{args.model} on {args.wire}, one thread, median per call")
    print(f"C streaming tick via ctypes   : {c_tick:8.2f} us   (inside C, whole log in one call: {c_batch_tick:.2f} us/tick)")
    print(f"C network only via ctypes     : {c_net:8.2f} us")
    print(f"onnxruntime single window     : {ort:8.2f} us   ratio to C tick {ort / c_tick:.1f}, to C in-loop {ort / c_batch_tick:.1f}")
    print(f"torch eager single window     : {tor:8.2f} us   ratio to C tick {tor / c_tick:.1f}, to C in-loop {tor / c_batch_tick:.1f}")


if __name__ == "__main__":
    torch.set_num_threads(1)
    main()
