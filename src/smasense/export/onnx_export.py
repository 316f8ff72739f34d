"""ONNX export of a self-sensing network with its input normalization inside the graph.

The exported graph takes the window in physical units, ``(batch, 10, n_inputs)`` of R [Ω] (and P [W]),
oldest sample first, and returns the displacement [mm] ``(batch,)``: what the microcontroller feeds it.
Fixed window length, dynamic batch, one self-contained file.
"""

from __future__ import annotations

import logging
import warnings
from pathlib import Path

import numpy as np
import torch
from torch import nn

from smasense.features.normalization import Normalization


class NormalizedNet(nn.Module):
    """``net((x - mean) / std)``: the network fed with physical units."""

    def __init__(self, net: nn.Module, normalization: Normalization):
        super().__init__()
        self.net = net
        self.register_buffer("mean", torch.tensor(normalization.mean, dtype=torch.float32))
        self.register_buffer("std", torch.tensor(normalization.std, dtype=torch.float32))

    def forward(self, window: torch.Tensor) -> torch.Tensor:
        return self.net((window - self.mean) / self.std)


def export_onnx(net: nn.Module, normalization: Normalization, window_samples: int, path: Path) -> Path:
    """Write ``path`` (checked with ``onnx.checker``); returns it."""
    import onnx

    for name in ("onnx_ir", "onnxscript", "torch.onnx", "torch._export"):  # exporter chatter
        logging.getLogger(name).setLevel(logging.ERROR)
    model = NormalizedNet(net, normalization).eval()
    example = torch.tensor(np.asarray(normalization.mean, dtype=np.float32)).expand(2, window_samples, -1).contiguous()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    batch = torch.export.Dim("batch", min=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        program = torch.onnx.export(model, (example,), dynamo=True, input_names=["window"], output_names=["d_mm"],
                                    dynamic_shapes={"window": {0: batch}}, external_data=False, verbose=False)
    program.save(str(path), external_data=False)
    onnx.checker.check_model(onnx.load(str(path)), full_check=True)
    return path


def onnx_session(path: Path):
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    return ort.InferenceSession(str(path), sess_options=opts, providers=["CPUExecutionProvider"])
