"""A smoke Table 1 sweep through the real Hydra multirun (joblib) with MLflow in a temporary store."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from smasense.errors import SmasenseError
from smasense.paths import repo_root


@pytest.fixture(scope="module")
def smoke_sweep(smoke_data, tmp_path_factory):
    root, _ = smoke_data
    out = tmp_path_factory.mktemp("sweep")
    uri = f"sqlite:///{out / 'mlflow.db'}"
    env = {**os.environ, "MLFLOW_TRACKING_URI": uri}
    cmd = [sys.executable, str(repo_root() / "pipelines" / "train.py"), "-m", "model=nn01,nn10", "wire=type1",
           "profile=smoke", f"paths.processed={root / 'data' / 'processed'}", f"paths.models={out / 'models'}",
           f"hydra.sweep.dir={out / 'multirun'}", "train.progress_bar=false"]
    result = subprocess.run(cmd, cwd=out, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    table = subprocess.run([sys.executable, str(repo_root() / "pipelines" / "table1.py"), "profile=smoke",
                            f"paths.models={out / 'models'}", f"paths.reports={out / 'reports'}",
                            f"paths.processed={root / 'data' / 'processed'}",
                            "baselines.required=[]"],  # smoke-trained: report failed fits, do not stop
                           cwd=out, env=env, capture_output=True, text=True, timeout=300)
    assert table.returncode == 0, table.stdout[-3000:] + table.stderr[-3000:]
    return out, uri, root


def test_parent_and_child_runs_with_metrics(smoke_sweep):
    from mlflow import MlflowClient

    out, uri, _ = smoke_sweep
    client = MlflowClient(uri)
    exp = client.get_experiment_by_name("sweep")
    runs = client.search_runs([exp.experiment_id])
    parents = [r for r in runs if r.data.tags.get("sweep") == "parent"]
    assert len(parents) == 1
    parent = parents[0]
    children = [r for r in runs if r.data.tags.get("mlflow.parentRunId") == parent.info.run_id]
    assert sorted(c.data.tags["architecture"] for c in children) == ["nn01", "nn10"]
    assert parent.data.metrics["children"] == 2 and parent.info.status == "FINISHED"
    for c in children:
        for key in ("val_rmse_mm", "train_rmse_mm", "test_rmse_mm", "val_rmse_pct_of_max", "train_loss",
                    "val_loss", "onnxruntime_latency_us", "torch_latency_us"):
            assert key in c.data.metrics, key
        assert c.data.params["model.name"] == c.data.tags["architecture"]
        assert c.data.tags["wire"] == "type1" and len(c.data.tags["config_hash"]) == 12
        artifacts = {a.path for a in client.list_artifacts(c.info.run_id)}
        assert {"model_card.json", "prediction_vs_laser.png", "onnx"} <= artifacts


def test_logged_metrics_equal_metrics_recomputed_from_saved_predictions(smoke_sweep):
    from mlflow import MlflowClient

    out, uri, _ = smoke_sweep
    client = MlflowClient(uri)
    for arch in ("nn01", "nn10"):
        model_dir = out / "models" / "type1" / arch
        card = json.loads((model_dir / "model_card.json").read_text())
        logged = client.get_run(card["mlflow_run_id"]).data.metrics
        for split in ("train", "val", "test"):
            p = np.load(model_dir / f"predictions_{split}.npz")
            recomputed = np.sqrt(np.mean((p["d_pred_mm"].astype(float) - p["d_true_mm"]) ** 2))
            assert logged[f"{split}_rmse_mm"] == pytest.approx(recomputed, rel=1e-9)
            assert card["metrics"][f"{split}_rmse_mm"] == pytest.approx(recomputed, rel=1e-9)
        assert card["normalization"]["names"] == card["architecture"]["inputs"]
        assert set(card["data_sha256"]) >= {"train.parquet", "val.parquet"}


def test_table1_reports(smoke_sweep):
    out, _, _ = smoke_sweep
    table = json.loads((out / "reports" / "table1.json").read_text())
    assert [r["name"] for r in table["rows"]] == ["nn01", "nn10"]
    md = (out / "reports" / "table1.md").read_text()
    assert "| NN10 | R, P | 16 (recurrent) | 8 (simple) |" in md and "0.020 / 0.019" in md
    assert "MAC-based estimate" in md
    assert any(c["check"].startswith("NN10 validation RMSE") for c in table["checks"])
    assert (out / "reports" / "figures" / "sweep" / "accuracy_vs_cost.png").exists()


def test_table1_rows_beside_their_baselines(smoke_sweep):
    """Every row is judged beside the constant and the line on the window's R and P (NN1, on R alone, too), an
    R-only row also beside the line on R, all scored on the same splits; a row that does not clearly beat them all
    is flagged in both reports."""
    import pyarrow.parquet as pq

    out, _, root = smoke_sweep
    table = json.loads((out / "reports" / "table1.json").read_text())
    rows = {r["name"]: r for r in table["rows"]}
    t = {s: pq.read_table(root / "data" / "processed" / "type1" / f"{s}.parquet", columns=["d_mm", "window_end"])
         for s in ("train", "val")}
    d = {s: x.column("d_mm").to_numpy()[x.column("window_end").to_numpy(zero_copy_only=False)] for s, x in t.items()}
    const_val = float(np.sqrt(np.mean((d["val"] - d["train"].mean()) ** 2)))
    for r in rows.values():
        assert r["baselines_rmse_mm"]["constant"]["val"] == pytest.approx(const_val, rel=1e-6)
        assert r["verdict"]["vs_linear"] == pytest.approx(r["val_rmse_mm"] / r["baselines_rmse_mm"]["linear"]["val"])
        assert (not r["verdict"]["passed"]) == any(m.startswith(f"{r['name']}:") for m in table["failed_fits"])
        best = min(b["val"] for b in r["baselines_rmse_mm"].values())
        assert r["verdict"]["passed"] == (r["verdict"]["judged_rmse_mm"] <= 0.8 * best)
    nn01, nn10 = rows["nn01"]["baselines_rmse_mm"], rows["nn10"]["baselines_rmse_mm"]
    assert nn01["linear"] == nn10["linear"]  # the R and P line judges the R-only model too
    assert "linear_own_inputs" not in nn10 and nn01["linear_own_inputs"]["train"] > nn01["linear"]["train"]  # R only
    md = (out / "reports" / "table1.md").read_text()
    assert "linear (R, P) train / val [mm]" in md and "R-only line train / val [mm]" in md
    assert md.count("**FAILED FIT**") == len(table["failed_fits"])


def _table1_here(models, reports, root, *overrides) -> dict:
    """The table1 stage in this process (the entry point's exit codes are tested once, below), not tracked (an
    MLflow run here would write its artifacts under the working directory)."""
    from smasense.config import compose_config
    from smasense.nets.table1 import run_stage

    return run_stage(compose_config("table1", ["profile=smoke", f"paths.models={models}", f"paths.reports={reports}",
                                               f"paths.processed={root / 'data' / 'processed'}", "tracking.enabled=false",
                                               *overrides]))


def _table1(models, reports, root, uri, cwd, *overrides) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(repo_root() / "pipelines" / "table1.py"), "profile=smoke",
                           f"paths.models={models}", f"paths.reports={reports}",
                           f"paths.processed={root / 'data' / 'processed'}", *overrides],
                          cwd=cwd, env={**os.environ, "MLFLOW_TRACKING_URI": uri},
                          capture_output=True, text=True, timeout=300)


def test_table1_stops_on_a_failed_nn10_and_only_then(smoke_sweep, tmp_path):
    """NN10 is exported and used downstream: a dead NN10 (its saved weights output 0 everywhere, its card
    honest about it) is an error (exit 2, one clear line), and only because NN10 is required; an NN10 whose
    card claims better than its weights give is an error too: the verdict judges the weights."""
    import shutil

    from dead_nets import make_dead

    out, uri, root = smoke_sweep
    models = tmp_path / "models"
    shutil.copytree(out / "models" / "type1", models / "type1")
    make_dead(models / "type1" / "nn10", root / "data" / "processed" / "type1")
    # not required: reported, not fatal (in this process); required: the entry point exits 2 with one clear line
    table = _table1_here(models, tmp_path / "reports_0", root, "baselines.required=[]", "baselines.min_improvement=0.0")
    assert any(m.startswith("nn10:") for m in table["failed_fits"])
    reports = tmp_path / "reports_2"
    result = _table1(models, reports, root, uri, tmp_path, "baselines.required=[nn10]", "baselines.min_improvement=0.0")
    assert result.returncode == 2, result.stderr[-2000:]
    assert "nn10: val RMSE" in result.stderr + result.stdout and "a failed fit" in result.stderr + result.stdout
    assert "Traceback" not in result.stderr
    assert "**FAILED FIT**" in (reports / "table1.md").read_text()  # the report says why


def test_table1_judges_the_saved_weights_not_the_card(smoke_sweep, tmp_path):
    """A card claiming a validation RMSE its weights do not give (1e-6 mm: it would pass any verdict) stops
    the stage with the model named, the weights' figure and the card's."""
    import shutil

    out, uri, root = smoke_sweep
    models = tmp_path / "models"
    shutil.copytree(out / "models" / "type1", models / "type1")
    card_path = models / "type1" / "nn10" / "model_card.json"
    card = json.loads(card_path.read_text())
    card["metrics"]["val_rmse_mm"] = 1.0e-6
    card_path.write_text(json.dumps(card))
    with pytest.raises(SmasenseError, match=r"its card says 0\.000001 mm") as stopped:  # the entry point: exit 2
        _table1_here(models, tmp_path / "reports", root, "baselines.required=[]")
    assert "nn10" in str(stopped.value)


def test_table1_rejects_an_unknown_judge_split_before_any_work(smoke_sweep, tmp_path):
    out, _, root = smoke_sweep
    with pytest.raises(SmasenseError, match="baselines.judge_split must be one of val, test, got 'vall'"):
        _table1_here(out / "models", tmp_path / "reports", root, "baselines.judge_split=vall")
    assert not (tmp_path / "reports").exists()
