"""Resistance and power from the measured voltage and current (seed eq. 3), with a low-current policy.

At near-zero current R = v/i is undefined (0/0 plus noise). Below ``threshold_mA``:

- ``hold``: R keeps its last value from a sample above the threshold (what the embedded C does);
  before the first such sample of a segment it is NaN, and windows covering it are not used;
- ``mask``: R is NaN; windows covering it are not used.

P = v i is defined at any current and is never masked.
"""

from __future__ import annotations

import numpy as np

from smasense.features.segments import segment_slices

LOW_CURRENT_POLICIES = ("hold", "mask")


def resistance_power(v_V: np.ndarray, i_mA: np.ndarray, threshold_mA: float, policy: str,
                     segment: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(R_ohm, P_W, low)``: resistance, power and the mask of low-current samples."""
    if policy not in LOW_CURRENT_POLICIES:
        raise ValueError(f"low-current policy must be one of {LOW_CURRENT_POLICIES}, got {policy!r}")
    v = np.asarray(v_V, dtype=np.float64)
    i_A = np.asarray(i_mA, dtype=np.float64) * 1e-3
    P_W = v * i_A
    low = ~(np.asarray(i_mA) >= threshold_mA)  # NaN current counts as low
    R = np.full_like(v, np.nan)
    np.divide(v, i_A, out=R, where=~low)
    if policy == "hold":
        for s in segment_slices(segment, len(R)):  # never hold across a run or gap boundary
            last = np.maximum.accumulate(np.where(~low[s], np.arange(s.stop - s.start), -1))
            R[s] = np.where(last >= 0, R[s][np.maximum(last, 0)], np.nan)
    return R, P_W, low
