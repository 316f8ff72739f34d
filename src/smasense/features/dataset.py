"""Training data straight from the processed arrays: batches of (window, target) by index arithmetic.

>>> ds = WindowDataset.from_processed("data/processed/type1", "train", inputs=("R_ohm", "P_W"))
>>> loader = window_loader(ds, batch_size=512, shuffle=True, seed=0)
>>> x, y = next(iter(loader))    # x: (512, 10, 2) float32, normalized; y: (512,) float32, mm

The per-sample arrays are loaded once (normalized with the training split's statistics); a batch is
gathered from them when it is asked for, so memory holds one copy of the data, not ten.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import torch
from torch.utils.data import BatchSampler, DataLoader, Dataset, RandomSampler, SequentialSampler

from smasense.errors import SmasenseError
from smasense.features.normalization import Normalization
from smasense.features.preprocess import FEATURES, TARGET, load_spec
from smasense.features.windows import WindowSpec, gather


class WindowDataset(Dataset):
    """Windows ending at ``ends`` over per-sample ``features`` (N, F) and ``target`` (N,).

    ``ds[i]`` is one window; ``ds[[i, j, ...]]`` (what :func:`window_loader` asks for) a whole batch.
    """

    def __init__(self, features: np.ndarray, target: np.ndarray, ends: np.ndarray, spec: WindowSpec):
        self.features = torch.from_numpy(np.ascontiguousarray(features, dtype=np.float32))
        self.target = torch.from_numpy(np.ascontiguousarray(target, dtype=np.float32))
        self.ends = torch.from_numpy(np.asarray(ends, dtype=np.int64))
        self.spec = spec
        self._offsets = torch.from_numpy(spec.offsets)

    @classmethod
    def from_processed(cls, processed_wire_dir: Path | str, split: str, inputs: tuple[str, ...] = FEATURES,
                       normalization: Normalization | None = None) -> "WindowDataset":
        """Load one split; normalization defaults to the one fitted on the training split (spec.json)."""
        d = Path(processed_wire_dir)
        spec = load_spec(d)
        unknown = [n for n in inputs if n not in spec["features"]]
        if unknown:
            raise SmasenseError(f"unknown input(s) {unknown}; the processed data has {spec['features']}")
        path = d / f"{split}.parquet"
        if not path.exists():
            raise SmasenseError(f"{path}: no {split} split for wire {spec['wire']}")
        table = pq.read_table(path, columns=[*inputs, TARGET, "window_end"])
        norm = (normalization or Normalization.from_dict(spec["normalization"])).select(list(inputs))
        x = norm.apply(np.stack([table.column(n).to_numpy() for n in inputs], axis=1)).astype(np.float32)
        ends = np.flatnonzero(table.column("window_end").to_numpy(zero_copy_only=False))
        window = WindowSpec(spec["window"]["n_samples"], spec["window"]["lag_samples"])
        return cls(x, table.column(TARGET).to_numpy(), ends, window)

    def __len__(self) -> int:
        return len(self.ends)

    def __getitem__(self, index):
        ends = self.ends[index]
        idx = ends.reshape(-1, 1) - self._offsets if ends.ndim else ends - self._offsets
        return self.features[idx], self.target[ends]

    def windows(self) -> np.ndarray:
        """Every window at once (for evaluation of small sets; training uses batches)."""
        return gather(self.features.numpy(), self.ends.numpy(), self.spec)


def window_loader(ds: WindowDataset, batch_size: int, shuffle: bool, seed: int = 0,
                  drop_last: bool = False) -> DataLoader:
    """A DataLoader that fetches whole batches with one gather (no per-sample Python calls)."""
    if shuffle:
        sampler = RandomSampler(ds, generator=torch.Generator().manual_seed(seed))
    else:
        sampler = SequentialSampler(ds)
    return DataLoader(ds, sampler=BatchSampler(sampler, batch_size=batch_size, drop_last=drop_last),
                      batch_size=None)
