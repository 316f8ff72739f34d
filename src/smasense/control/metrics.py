"""Tracking metrics of the seed's Table 2 and of step responses; errors in mm against the true displacement."""

from __future__ import annotations

import numpy as np


def tracking_metrics(target_mm: np.ndarray, actual_mm: np.ndarray) -> dict[str, float]:
    """RMSE, MAE and PE(95 %): the 95th percentile of |error| (the peak error without the largest 5 %)."""
    e = np.asarray(actual_mm, dtype=float) - np.asarray(target_mm, dtype=float)
    a = np.abs(e)
    return {"rmse_mm": float(np.sqrt(np.mean(e * e))), "mae_mm": float(np.mean(a)),
            "pe95_mm": float(np.percentile(a, 95)), "max_abs_mm": float(a.max())}


def static_error_after_holds(target_mm: np.ndarray, actual_mm: np.ndarray, rate_Hz: float,
                             min_hold_s: float = 3.0, settle_s: float = 2.0) -> float:
    """Mean |error| over the last part of every hold (constant target for at least ``min_hold_s``),
    skipping the first ``settle_s``; NaN if the target never holds that long."""
    t = np.asarray(target_mm, dtype=float)
    still = np.r_[False, np.abs(np.diff(t)) < 1e-12]
    errors = []
    k, n = 0, len(t)
    while k < n:
        if still[k]:
            j = k
            while j < n and still[j]:
                j += 1
            if (j - k) / rate_Hz >= min_hold_s:
                a = k + int(settle_s * rate_Hz)
                errors.append(np.abs(np.asarray(actual_mm[a:j]) - t[a:j]))
            k = j
        else:
            k += 1
    return float(np.mean(np.concatenate(errors))) if errors else float("nan")


def step_metrics(target_mm: np.ndarray, actual_mm: np.ndarray, rate_Hz: float, band: float = 0.02) -> dict:
    """Overshoot (% of the step) and settling time (into +-``band`` of the step, for good) of the first step."""
    t = np.asarray(target_mm, dtype=float)
    y = np.asarray(actual_mm, dtype=float)
    jumps = np.flatnonzero(np.abs(np.diff(t)) > 1e-9)
    if not len(jumps):
        return {"overshoot_pct": float("nan"), "settling_time_s": float("nan")}
    k = jumps[0] + 1
    end = jumps[1] + 1 if len(jumps) > 1 else len(t)
    initial, final = t[k - 1], t[k]
    size = final - initial
    seg = y[k:end]
    overshoot = max(0.0, float(np.max((seg - final) * np.sign(size)))) / abs(size) * 100.0
    outside = np.flatnonzero(np.abs(seg - final) > band * abs(size))
    settle = (outside[-1] + 1) / rate_Hz if len(outside) else 0.0
    if len(outside) and outside[-1] == len(seg) - 1:
        settle = float("nan")  # never settles
    return {"overshoot_pct": overshoot, "settling_time_s": float(settle)}
