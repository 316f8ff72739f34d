"""The `simulate` stage: raw logs in the documented format, byte-identical per seed, tracked in MLflow."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import yaml

from smasense.config import compose_config
from smasense.logs.calibration import card_to_physical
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


def test_stage_writes_raw_logs_reports_and_mlflow_run(tmp_path, monkeypatch):
    import time

    import mlflow

    from smasense.rig import simulate

    # the seconds spent simulating, timed here around each run the stage simulates (and the whole stage): what
    # its real-time factor must agree with, measured apart from the stage's own timer
    simulated_s, real_simulate_run = [], simulate.simulate_run

    def timed_simulate_run(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return real_simulate_run(*args, **kwargs)
        finally:
            simulated_s.append(time.perf_counter() - t0)

    monkeypatch.setattr(simulate, "simulate_run", timed_simulate_run)

    class SlowFirstCompile(simulate.JitExcludingTimer):
        """As if each run had spent 5 s more compiling: the real-time factor must not see them."""

        def stop(self):
            super().stop()
            self.wall_s, self.jit_s = self.wall_s + 5.0, self.jit_s + 5.0
            return self

    monkeypatch.setattr(simulate, "JitExcludingTimer", SlowFirstCompile)

    # 30 s of training log: long enough that the wire moves and its statistics say something
    stage_t0 = time.perf_counter()
    summary = run_stage(_cfg(tmp_path, "simulate.wires=[type1,type3]", "simulate.splits.train_s=30",
                             "simulate.n_jobs=1"))   # in this process: the wrappers above see every run
    stage_s = time.perf_counter() - stage_t0
    report = json.loads((tmp_path / "reports" / "simulate.json").read_text())
    assert report == json.loads(json.dumps(summary))  # the file holds what the stage returned ...
    for wire in ("type1", "type3"):
        for split, seconds in (("train", 30), ("val", 2), ("test", 2)):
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
            # ... and each figure in it is what the written log shows, recomputed from the CSV
            stats = report["wires"][wire][split]
            card_leads_ohm = 0.17  # conf/rig/stm32h743.yaml leads.resistance_ohm (not on the run card)
            full_scale = (1 << card["adc"]["bits"]) - 1
            assert stats["samples"] == len(frame)
            assert stats["adc_saturated_samples"] == int(((frame[["v_adc", "i_adc", "laser_adc"]] == full_scale)
                                                          .any(axis=1)).sum())
            d_mm = card_to_physical(card, "laser", frame["laser_adc"].to_numpy())
            assert abs(stats["displacement_max_mm"] - d_mm.max()) < 0.006  # laser resolution and noise
            v_V = card_to_physical(card, "v", frame["v_adc"].to_numpy())
            i_mA = card_to_physical(card, "i", frame["i_adc"].to_numpy())
            sensed = i_mA > 20.0  # well above the noise: v/i within 0.05 % of the wire's R, + 0.17 ohm of leads
            R_ohm = v_V[sensed] / (i_mA[sensed] * 1e-3) - card_leads_ohm
            if sensed.sum() > 1000:
                assert stats["resistance_min_ohm"] == pytest.approx(np.percentile(R_ohm, 0.1), rel=0.003)
                assert stats["resistance_max_ohm"] >= np.percentile(R_ohm, 99.9) * 0.997
    assert report["wires"]["type3"]["train"]["displacement_max_mm"] > 0.5  # the checks above had something to check
    assert 0.0 < report["isobaric_max_error_K"] <= 4.0
    # the factor is the seconds of log written (the CSVs' rows at 1 kHz) over the seconds spent simulating them
    written = sum(len(pd.read_csv(p)) for p in (tmp_path / "data" / "raw").rglob("*.csv"))
    assert written == 2 * (30 + 2 + 2) * 1000 and len(simulated_s) == 6
    jit_s = report["jit_compile_s"] - 6 * 5.0   # the real JIT time, reported apart (without the 5 s added above)
    assert 0.0 <= jit_s < sum(simulated_s)
    assert report["throughput_samples_per_s"] == pytest.approx(written / (sum(simulated_s) - jit_s), rel=0.02)
    assert report["realtime_factor"] == pytest.approx(written / 1000.0 / (sum(simulated_s) - jit_s), rel=0.02)
    assert report["realtime_factor"] > written / 1000.0 / stage_s  # the stage does more than simulate
    figures = {p.name for p in (tmp_path / "reports" / "figures" / "simulate").glob("*.png")}
    assert {"type1_loops.png", "type1_timeseries.png", "type3_loops.png", "isobaric.png"} <= figures

    runs = mlflow.search_runs(experiment_names=["simulate"], output_format="list")
    assert len(runs) == 1
    run = runs[0]
    assert run.data.tags["stage"] == "simulate" and run.data.params["profile.name"] == "smoke"
    assert run.data.tags["git_commit"] and len(run.data.tags["config_hash"]) == 12
    assert run.data.metrics["type1_train.samples"] == 30000
    assert run.data.metrics["realtime_factor"] == pytest.approx(report["realtime_factor"])
    artifacts = {a.path for a in mlflow.MlflowClient().list_artifacts(run.info.run_id, "figures")}
    assert "figures/isobaric.png" in artifacts and "figures/type1_loops.png" in artifacts
