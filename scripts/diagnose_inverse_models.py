"""Why the controllers' offline inverse models lost to their linear baselines, and what beats them: held-out RMSE
[mA] in the tracked band (``baselines.inverse_band_fraction_of_stroke``) per model class and input set.

Usage: PYTHONPATH=src python scripts/diagnose_inverse_models.py [processed_wire_dir ...]

1. The class bounds: the best any function of the given inputs does (the training data's conditional mean per
   fine bin, scored on val) beside the linear fit on the same inputs: f(D); f(D, tag) with seed 001's tag (the
   sign of np.gradient(D), noise-driven) and with the dead-band tag of ``inverse_features``.
2. The quasi-static hypothesis: the same on the settled samples only (|dD/dt| below a threshold), where a
   steady-state map should hold if the dynamics were what defeated it.
3. The models: the seed's cubic, the cubic + play-operator feedforward (PI + feedforward's now), the linear fit on
   (D, tag, velocity) and the NN inverse on those inputs (the sliding-mode controller's now), the Preisach inverse.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from smasense.control.controllers import (HystereticFeedforward, fit_cubic_feedforward, fit_hysteretic_feedforward,
                                          train_inverse_model)
from smasense.control.inverse_features import TAG_DEADBAND_FRACTION_OF_STROKE, direction_tag, filtered_velocity
from smasense.control.inverse_scores import score_one, tracked_band_mm
from smasense.control.preisach import identify_inverse
from smasense.nets.baselines import LinearBaseline

BAND_FRACTION_OF_STROKE = (0.1, 0.85)  # conf/pipeline.yaml baselines.inverse_band_fraction_of_stroke
DT_S = 1e-3


def load(p: Path, split: str) -> dict:
    t = pq.read_table(p / f"{split}.parquet", columns=["i_mA", "d_mm"])
    return {k: t.column(k).to_numpy() for k in ("i_mA", "d_mm")}


def rmse(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def bin_keys(parts: list[np.ndarray], edges: list[np.ndarray]) -> np.ndarray:
    key = np.zeros(len(parts[0]), dtype=np.int64)
    for x, e in zip(parts, edges):
        key = key * (len(e) + 1) + np.digitize(x, e)
    return key


def floor_and_linear(xs_tr, y_tr, xs_va, y_va, edges) -> tuple[float, float]:
    """(conditional-mean floor, linear fit) RMSE on val for the inputs ``xs`` (lists of columns)."""
    k_tr, k_va = bin_keys(xs_tr, edges), bin_keys(xs_va, edges)
    uniq, inv = np.unique(k_tr, return_inverse=True)
    means = np.bincount(inv, y_tr) / np.bincount(inv)
    pos = np.clip(np.searchsorted(uniq, k_va), 0, len(uniq) - 1)
    pred = np.where(uniq[pos] == k_va, means[pos], y_tr.mean())
    lin = LinearBaseline.fit(np.c_[tuple(xs_tr)], y_tr).predict(np.c_[tuple(xs_va)])
    return rmse(pred, y_va), rmse(lin, y_va)


def class_bounds(train: dict, val: dict, band: tuple[float, float], stroke_mm: float) -> None:
    d_edges = np.linspace(band[0], band[1], 201)
    tags = {"gradient tag (seed 001)": lambda d: np.where(np.gradient(d) >= 0, 1.0, -1.0),
            "dead-band tag": lambda d: direction_tag(d, TAG_DEADBAND_FRACTION_OF_STROKE * stroke_mm)}
    speed_tr = np.abs(filtered_velocity(train["d_mm"], 0.1, DT_S))
    speed_va = np.abs(filtered_velocity(val["d_mm"], 0.1, DT_S))
    for name, settled in [("all in band", np.inf), ("settled |dD/dt| < 0.05 mm/s", 0.05)]:
        m_tr = (train["d_mm"] >= band[0]) & (train["d_mm"] <= band[1]) & (speed_tr < settled)
        m_va = (val["d_mm"] >= band[0]) & (val["d_mm"] <= band[1]) & (speed_va < settled)
        d_tr, d_va, y_tr, y_va = train["d_mm"][m_tr], val["d_mm"][m_va], train["i_mA"][m_tr], val["i_mA"][m_va]
        fl, lin = floor_and_linear([d_tr], y_tr, [d_va], y_va, [d_edges])
        print(f"  {name} (n={m_va.sum()}): f(D) floor {fl:.2f} mA, linear {lin:.2f} mA, floor/linear {fl / lin:.2f}")
        for tag_name, tag in tags.items():
            t_tr, t_va = tag(train["d_mm"])[m_tr], tag(val["d_mm"])[m_va]
            fl, lin = floor_and_linear([d_tr, t_tr], y_tr, [d_va, t_va], y_va, [d_edges, np.array([0.0])])
            print(f"    f(D, {tag_name}) floor {fl:.2f} mA, linear on (D, tag) {lin:.2f} mA, floor/linear {fl / lin:.2f}"
                  + (f"; tag flips {np.sum(np.diff(tag(train['d_mm'])) != 0) * 1.0 / (len(train['d_mm']) * DT_S):.2f}/s"
                     if name == "all in band" else ""))


def main() -> None:
    for wire in [Path(p) for p in sys.argv[1:]] or [Path("/work/main/data/processed/type1")]:
        train, val = load(wire, "train"), load(wire, "val")
        band = tracked_band_mm(train, BAND_FRACTION_OF_STROKE)
        stroke_mm = float(np.nanpercentile(train["d_mm"], 99.9))
        print(f"{wire}: band {band[0]:.2f}-{band[1]:.2f} mm")
        print(" 1-2. class bounds (conditional mean per bin) beside the linear fit on the same inputs, val:")
        class_bounds(train, val, band, stroke_mm)
        print(" 3. the models, val, tracked band:")
        fits = {"cubic feedforward (seed)": ("feedforward", lambda: HystereticFeedforward(
                    tuple(fit_cubic_feedforward(train["i_mA"], train["d_mm"])))),
                "cubic + play feedforward": ("feedforward", lambda: fit_hysteretic_feedforward(train["i_mA"], train["d_mm"])),
                "NN inverse (D, tag, velocity)": ("nn_inverse", lambda: train_inverse_model(train["i_mA"], train["d_mm"])),
                "Preisach inverse (N=40)": ("preisach", lambda: identify_inverse(train["i_mA"], train["d_mm"], 40))}
        for name, (kind, fit) in fits.items():
            t0 = time.perf_counter()
            model = fit()
            s = score_one(kind, model, train, val, "val", 0.2, band)
            base = s["baselines_rmse_mA"]
            print(f"  {name:32s} fit {time.perf_counter() - t0:5.0f} s  n={s['samples']:6d}  model {s['val_rmse_mA']:5.2f}  "
                  f"linear {base['linear']:5.2f}  constant {base['constant']:5.2f}  model/linear "
                  f"{s['verdict']['vs_linear']:.2f}  {'passes' if s['verdict']['passed'] else 'FAILS'}", flush=True)


if __name__ == "__main__":
    main()
