"""The causal half-Gaussian filter of the seed paper, equations (4)-(5).

    y_t = sum_{i=n}^{0} w_i u_{t+i} / sum_{i=n}^{0} w_i,   w_i = exp(-i^2 / (2 sigma^2)) / (sigma sqrt(2 pi))

with ``n <= 0``: only the present and past samples are used, so the filter runs in real time. At the
start of a contiguous segment, where fewer than ``window_samples`` past samples exist, the sums run
over the samples that exist (the weights are renormalized), as a streaming implementation would.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from smasense.features.segments import segment_slices


def half_gaussian_weights(window_samples: int, sigma_samples: float) -> np.ndarray:
    """``w_0, w_-1, ..., w_{-(window-1)}``: the weight of the present sample first (eq. 5)."""
    if window_samples < 1 or sigma_samples <= 0:
        raise ValueError(f"need window_samples >= 1 and sigma_samples > 0, got {window_samples}, {sigma_samples}")
    i = np.arange(window_samples, dtype=np.float64)
    return np.exp(-(i * i) / (2.0 * sigma_samples**2)) / (sigma_samples * np.sqrt(2.0 * np.pi))


def half_gaussian_filter(u: np.ndarray, window_samples: int, sigma_samples: float,
                         segment: np.ndarray | None = None) -> np.ndarray:
    """Filter ``u`` causally (eq. 4); restarts at every change of ``segment`` (a run or a gap).

    NaN inputs propagate into the outputs whose window covers them (never silently averaged away).
    """
    u = np.asarray(u, dtype=np.float64)
    w = half_gaussian_weights(window_samples, sigma_samples)
    out = np.empty_like(u)
    for s in segment_slices(segment, len(u)):
        num = lfilter(w, 1.0, u[s])
        den = lfilter(w, 1.0, np.ones(s.stop - s.start))  # the weight sum over the samples that exist
        out[s] = num / den
    return out
