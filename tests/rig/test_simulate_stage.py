"""The `simulate` stage: raw logs in the documented format, byte-identical per seed, tracked in MLflow."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import yaml

from smasense.config import compose_config
from smasense.logs.schema import ADC_COLUMNS
from smasense.paths import reference_dir
from smasense.rig.simulate import run_stage


def _cfg(root, *overrides):
    return compose_config("simulate", ["profile=smoke", f"paths.root={root}", f"paths.reference={reference_dir()}",
                                       "simulate.splits.train_s=4",
                                       "simulate.splits.val_s=2", "simulate.splits.test_s=2", *overrides])


def test_same_seed_gives_byte_identical_logs(tmp_path):
    for sub in ("a", "b", "c"):
        seed = "simulate.seed=1" if sub != "c" else "simulate.seed=2"
        run_stage(_cfg(tmp_path / sub, "simulate.wires=[type2]", "tracking.enabled=false",
                       "simulate.figures=false", seed))
    files = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a" / "data" / "raw").rglob("*.*"))
    assert len(files) == 6  # three splits, csv + run card
    for rel in files:
        assert (tmp_path / "a" / rel).read_bytes() == (tmp_path / "b" / rel).read_bytes(), rel
    other = (tmp_path / "c" / "data/raw/type2/type2_train.csv").read_bytes()
    assert other != (tmp_path / "a" / "data/raw/type2/type2_train.csv").read_bytes()


def test_stage_writes_raw_logs_reports_and_mlflow_run(tmp_path):
    import mlflow

    summary = run_stage(_cfg(tmp_path, "simulate.wires=[type1,type3]"))
    for wire in ("type1", "type3"):
        for split, seconds in (("train", 4), ("val", 2), ("test", 2)):
            csv = tmp_path / "data" / "raw" / wire / f"{wire}_{split}.csv"
            card = yaml.safe_load(csv.with_suffix(".run.yaml").read_text())
            frame = pd.read_csv(csv)
            assert tuple(frame.columns) == ADC_COLUMNS
            assert all(np.issubdtype(t, np.integer) for t in frame.dtypes)
            assert len(frame) == card["n_samples"] == seconds * 1000
            np.testing.assert_array_equal(frame["sample"], np.arange(len(frame)))
            assert card["wire"] == wire and card["split"] == split and card["sample_rate_Hz"] == 1000
            assert set(card["calibration"]) == {"v", "i", "laser"}
            assert card["simulator"]["seed"] == 20240601
    report = json.loads((tmp_path / "reports" / "simulate.json").read_text())
    assert report == json.loads(json.dumps(summary))
    assert report["isobaric_max_error_K"] <= 4.0
    figures = {p.name for p in (tmp_path / "reports" / "figures" / "simulate").glob("*.png")}
    assert {"type1_loops.png", "type1_timeseries.png", "type3_loops.png", "isobaric.png"} <= figures

    runs = mlflow.search_runs(experiment_names=["simulate"], output_format="list")
    assert len(runs) == 1
    run = runs[0]
    assert run.data.tags["stage"] == "simulate" and run.data.params["profile.name"] == "smoke"
    assert run.data.tags["git_commit"] and len(run.data.tags["config_hash"]) == 12
    assert run.data.metrics["type1_train.samples"] == 4000
    assert run.data.metrics["realtime_factor"] == pytest.approx(report["realtime_factor"])
    artifacts = {a.path for a in mlflow.MlflowClient().list_artifacts(run.info.run_id, "figures")}
    assert "figures/isobaric.png" in artifacts and "figures/type1_loops.png" in artifacts
