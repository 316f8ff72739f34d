"""The crosswire stage on smoke data: per-wire NN10, transfer matrix, few-shot calibration."""

from __future__ import annotations

import json

import numpy as np

from smasense.config import compose_config
from smasense.nets.crosswire import first_seconds, run_stage


def test_few_shot_slice_is_the_first_seconds_with_its_own_normalization(smoke_data):
    root, _ = smoke_data
    ds, norm = first_seconds(root / "data" / "processed" / "type2", 20.0, ("R_ohm", "P_W"))
    assert ds.ends.max() < 20_000 and len(ds) > 10_000
    np.testing.assert_allclose(ds.features.numpy().mean(axis=0), 0.0, atol=1e-3)  # normalized on the slice


def test_crosswire_stage(smoke_models):
    root, common = smoke_models
    result = run_stage(compose_config("crosswire", [*common, "profile=smoke", "crosswire.wires=[type1,type2]",
                                                    "crosswire.few_shot_seconds=20"]))
    assert set(result["transfer_rmse_mm"]) == {"type1", "type2"}
    assert all(np.isfinite(v) for row in result["transfer_rmse_mm"].values() for v in row.values())
    assert (root / "models" / "type2" / "nn10" / "model_card.json").exists()  # trained for the new wire
    fs = result["few_shot"]["targets"]["type2"]
    assert {"fine_tuned", "scratch"} == set(fs) and fs["scratch"]["train_windows"] == fs["fine_tuned"]["train_windows"]
    on_disk = json.loads((root / "reports" / "crosswire.json").read_text())
    assert on_disk["transfer_rmse_mm"]["type1"]["type1"] == result["transfer_rmse_mm"]["type1"]["type1"]
    # the diagonal equals the model's own test RMSE from its card
    card = json.loads((root / "models" / "type2" / "nn10" / "model_card.json").read_text())
    assert abs(result["transfer_rmse_mm"]["type2"]["type2"] - card["metrics"]["test_rmse_mm"]) < 1e-6
    md = (root / "reports" / "crosswire.md").read_text()
    assert "| type2 |" in md and "Few-shot calibration: 20 s" in md
