"""Per-feature standardization, fitted on the training split only and stored with the data and models."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class Normalization:
    names: tuple[str, ...]
    mean: tuple[float, ...]
    std: tuple[float, ...]

    @classmethod
    def fit(cls, names: tuple[str, ...], columns: list[np.ndarray]) -> "Normalization":
        means, stds = [], []
        for name, col in zip(names, columns):
            col = col[np.isfinite(col)]
            if len(col) < 2:
                raise ValueError(f"cannot fit normalization of '{name}': fewer than 2 finite training samples")
            std = float(col.std())
            means.append(float(col.mean()))
            stds.append(std if std > 0 else 1.0)
        return cls(tuple(names), tuple(means), tuple(stds))

    def apply(self, x: np.ndarray) -> np.ndarray:
        """Standardize the last axis of ``x`` (features in ``names`` order)."""
        return (x - np.asarray(self.mean, dtype=x.dtype)) / np.asarray(self.std, dtype=x.dtype)

    def select(self, names: tuple[str, ...] | list[str]) -> "Normalization":
        k = [self.names.index(n) for n in names]
        return Normalization(tuple(names), tuple(self.mean[i] for i in k), tuple(self.std[i] for i in k))

    def to_dict(self) -> dict:
        return {k: list(v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d: dict) -> "Normalization":
        return cls(tuple(d["names"]), tuple(d["mean"]), tuple(d["std"]))
