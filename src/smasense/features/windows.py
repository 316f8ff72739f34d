"""Input windows by index arithmetic: the window ending at sample t holds samples t - 900 ms, ..., t.

Nothing is copied tenfold: a window is an index ``t`` into the per-sample arrays, and a batch of
windows is gathered with ``x[ends[:, None] - offsets]`` when it is used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class WindowSpec:
    n_samples: int = 10   # seed: the 10 previous values ...
    lag_samples: int = 100  # ... 100 ms apart at 1 kHz: 1 s of history

    @property
    def span_samples(self) -> int:
        """How far back the oldest sample of a window lies."""
        return (self.n_samples - 1) * self.lag_samples

    @property
    def offsets(self) -> np.ndarray:
        """Sample offsets behind the window end, oldest first: ``[900, 800, ..., 0]``."""
        return self.lag_samples * np.arange(self.n_samples - 1, -1, -1, dtype=np.int64)


def valid_window_ends(segment: np.ndarray, usable: np.ndarray, spec: WindowSpec, warmup_samples: int = 0) -> np.ndarray:
    """Every ``t`` whose whole window lies inside one segment, past its first ``warmup_samples``,
    and covers only ``usable`` samples (finite inputs and target)."""
    n = len(segment)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    new_segment = np.r_[True, np.diff(segment) != 0]
    seg_start = np.maximum.accumulate(np.where(new_segment, np.arange(n), 0))
    t = np.arange(n)
    ok = t - spec.span_samples >= seg_start + warmup_samples
    for off in spec.offsets:
        shifted = np.zeros(n, dtype=bool)
        shifted[off:] = usable[:n - off] if off else usable
        ok &= shifted
    return np.flatnonzero(ok).astype(np.int64)


def gather(features: np.ndarray, ends: np.ndarray, spec: WindowSpec) -> np.ndarray:
    """``(len(ends), n_samples, n_features)`` windows, oldest sample first."""
    return features[np.asarray(ends)[:, None] - spec.offsets[None, :]]
