"""Why the controllers' offline inverse models lost to their baselines: held-out RMSE [mA] per scoring region.

Usage: PYTHONPATH=src python scripts/diagnose_inverse_models.py [processed_wire_dir]
For the cubic feedforward, the old NN inverse (300 fixed Adam steps on all samples: ``max_steps=300, patience
off, d_min_mm=-inf``) and the current NN inverse (early stopping, D >= 0.1 mm) and the Preisach inverse, prints
the val RMSE beside the linear and constant baselines on all samples, at D < 0.1 mm (where i(D) is not a
function) and in the tracked band (``baselines.inverse_band_fraction_of_stroke``), with each fit's time; then
the floor any function of D, or of D and the direction tag, reaches in that band (the model classes' bound).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from smasense.control.controllers import fit_cubic_feedforward, train_inverse_model
from smasense.control.inverse_scores import score_one, tracked_band_mm
from smasense.control.preisach import identify_inverse

BAND_FRACTION_OF_STROKE = (0.1, 0.85)  # conf/pipeline.yaml baselines.inverse_band_fraction_of_stroke


def load(p: Path, split: str) -> dict:
    t = pq.read_table(p / f"{split}.parquet", columns=["i_mA", "d_mm"])
    return {k: t.column(k).to_numpy() for k in ("i_mA", "d_mm")}


def main() -> None:
    wire = Path(sys.argv[1] if len(sys.argv) > 1 else "/work/main/data/processed/type1")
    train, val = load(wire, "train"), load(wire, "val")
    band = tracked_band_mm(train, BAND_FRACTION_OF_STROKE)
    low = val["i_mA"][val["d_mm"] < 0.1]
    print(f"{wire}: band {band[0]:.2f}-{band[1]:.2f} mm; {len(low)} of {len(val['d_mm'])} val samples at D < 0.1 mm, "
          f"their current {low.min():.1f}-{low.max():.1f} mA")
    fits = {"cubic feedforward": ("feedforward", lambda: fit_cubic_feedforward(train["i_mA"], train["d_mm"])),
            "NN inverse, old (300 steps, all D)": ("nn_inverse", lambda: train_inverse_model(
                train["i_mA"], train["d_mm"], max_steps=300, patience=10**9, d_min_mm=-np.inf)),
            "NN inverse, new (early stop, D>=0.1)": ("nn_inverse", lambda: train_inverse_model(train["i_mA"], train["d_mm"])),
            "Preisach inverse (N=40)": ("preisach", lambda: identify_inverse(train["i_mA"], train["d_mm"], 40))}
    for name, (kind, fit) in fits.items():
        t0 = time.perf_counter()
        model = fit()
        fit_s = time.perf_counter() - t0
        for region, b in {"all": (-np.inf, np.inf), "D < 0.1 mm": (-np.inf, 0.1), "tracked band": band}.items():
            s = score_one(kind, model, train, val, "val", 0.2, b)
            base = s["baselines_rmse_mA"]
            print(f"{name:38s} fit {fit_s:5.0f} s  {region:13s} n={s['samples']:7d}  model {s['val_rmse_mA']:6.2f}  "
                  f"linear {base['linear']:6.2f}  constant {base['constant']:6.2f}  model/linear "
                  f"{s['verdict']['vs_linear']:.2f}  {'passes' if s['verdict']['passed'] else 'FAILS'}")
    floor = floor_of_any_function(train, val, band)
    print("the best any function can do in the tracked band (conditional mean per D bin of the training data): "
          + ", ".join(f"{k} {v:.2f} mA" for k, v in floor.items()))



def floor_of_any_function(train: dict, val: dict, band: tuple[float, float], bins: int = 200) -> dict:
    """The best any function of D (or of D and the direction tag) can do in the band: the training data's
    conditional mean current per fine D bin (per tag), scored on val. A model class is bounded by it."""
    from smasense.control.controllers import direction_tag
    edges = np.linspace(band[0], band[1], bins + 1)
    out = {}
    for name, use_tag in (("f(D)", False), ("f(D, tag)", True)):
        def key(s):
            k = np.clip(np.digitize(s["d_mm"], edges) - 1, 0, bins - 1)
            return k * 2 + (direction_tag(s["d_mm"]) > 0) if use_tag else k
        m_tr = (train["d_mm"] >= band[0]) & (train["d_mm"] <= band[1])
        m_va = (val["d_mm"] >= band[0]) & (val["d_mm"] <= band[1])
        k_tr, k_va = key(train)[m_tr], key(val)[m_va]
        sums = np.bincount(k_tr, train["i_mA"][m_tr], minlength=2 * bins)
        counts = np.bincount(k_tr, minlength=2 * bins)
        mean = np.where(counts > 0, sums / np.maximum(counts, 1), train["i_mA"][m_tr].mean())
        out[name] = float(np.sqrt(np.mean((mean[k_va] - val["i_mA"][m_va]) ** 2)))
    return out


if __name__ == "__main__":
    main()
