"""End to end: `dvc exp run -S profile=smoke` of every stage in a temporary copy of the repository (DVC composes
params.yaml from the Hydra configs); the outputs agree with each other and with MLflow, which a real `mlflow server`
on 127.0.0.1 serves through its REST API; an experiment on one Hydra key reruns only the stages that read it."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from smasense.paths import repo_root

STAGES = ("simulate", "ingest", "preprocess", "sweep", "crosswire", "export", "table1", "tune", "aggregate", "calibrate",
          "closedloop", "report")
# The smoke profile with each stage's jobs in its own process: seconds of work per job, where starting worker
# processes (each imports torch) costs more CPU than it saves, and the suite's other worker has the second core.
# That the jobs side by side give what one after another gives: tests/control/test_closed_loop.py.
SMOKE = ("-S", "profile=smoke", *(arg for stage in ("crosswire", "export", "closedloop", "aggregate", "tune",
                                                       "calibrate") for arg in ("-S", f"{stage}.n_jobs=1")))


def _tracked_files(root: Path) -> list[str]:
    out = subprocess.run(["git", "ls-files"], cwd=root, capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip("needs the repository's git metadata to copy the tracked files")
    return [f for f in out.stdout.splitlines() if (root / f).exists()]


@pytest.fixture(scope="module")
def pipeline(tmp_path_factory):
    src = repo_root()
    dst = tmp_path_factory.mktemp("repo")
    for rel in _tracked_files(src):
        (dst / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src / rel, dst / rel)
    (dst / "dvc.lock").unlink(missing_ok=True)
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
           "MLFLOW_TRACKING_URI": f"sqlite:///{dst / 'mlflow.db'}", "SMASENSE_ROOT": str(dst),
           "DVC_NO_ANALYTICS": "1", "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t",
           "GIT_COMMITTER_EMAIL": "t@t"}
    for cmd in (["git", "init", "-q"], ["git", "add", "-A"], ["git", "commit", "-qm", "copy"]):
        subprocess.run(cmd, cwd=dst, env=env, check=True, capture_output=True)
    started = time.perf_counter()
    # DVC composes params.yaml from conf/pipeline.yaml with the override, then reproduces every stage
    result = _dvc(dst, env, "exp", "run", *SMOKE)
    again = _dvc(dst, env, "repro")
    return dst, env, result.stdout, again.stdout, time.perf_counter() - started


def _dvc(root: Path, env: dict, *args: str) -> subprocess.CompletedProcess:
    result = subprocess.run([sys.executable, "-m", "dvc", *args], cwd=root, env=env, capture_output=True, text=True,
                            timeout=1500)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-4000:]
    return result


def test_every_stage_ran_and_a_second_repro_does_nothing(pipeline):
    root, _, first, second, _ = pipeline
    for stage in STAGES:
        assert f"Running stage '{stage}'" in first, stage
    assert "Running stage" not in second and "up to date" in second
    for path in ("data/raw/type1/type1_train.csv", "data/interim/type1/type1_train.parquet",
                 "data/processed/type1/spec.json", "models/type1/nn10/model_card.json",
                 "models/type2/nn10/model_card.json", "models/exports/type1/nn10/c/sma_nn10.c",
                 "reports/table1.md", "reports/crosswire.md", "reports/export.md", "reports/closed_loop.md",
                 "reports/REPORT.md"):
        assert (root / path).exists(), path


def test_outputs_agree_with_each_other(pipeline):
    root, *_ = pipeline
    report = json.loads((root / "reports" / "report.json").read_text())["reported_model"]
    onnx = root / "models" / "exports" / "type1" / "nn10" / "model.onnx"
    assert report["onnx_sha256"] == hashlib.sha256(onnx.read_bytes()).hexdigest()  # the exported model
    card = json.loads((root / "models" / "type1" / "nn10" / "model_card.json").read_text())
    table = json.loads((root / "reports" / "table1.json").read_text())
    nn10 = next(r for r in table["rows"] if r["name"] == "nn10")
    assert nn10["val_rmse_mm"] == card["metrics"]["val_rmse_mm"] == report["val_rmse_mm"]
    cross = json.loads((root / "reports" / "crosswire.json").read_text())
    assert cross["per_wire"]["type1"]["val_rmse_mm"] == card["metrics"]["val_rmse_mm"]
    spec = json.loads((root / "data" / "processed" / "type1" / "spec.json").read_text())
    assert card["data_sha256"]["train.parquet"] == spec["sha256"]["train.parquet"]
    assert "Table 2" in (root / "reports" / "REPORT.md").read_text()
    closed = json.loads((root / "reports" / "closed_loop.json").read_text())
    for wire, models in closed["inverse_models"].items():  # the PI loop's feedforward: never a failed fit
        verdict = models["pi_feedforward"]["verdict"]
        assert verdict["passed"] or verdict.get("baseline_in_use") == "linear", (wire, verdict)
        if verdict.get("baseline_in_use") == "linear":  # auto: the line only where the cubic did not pass
            ff = models["pi_feedforward"]
            assert ("seed_cubic" in ff and ff["seed_cubic"]["verdict"]["passed"] is False) or \
                "cannot be scored" in ff["model"], (wire, ff)   # smoke: too few samples in the band to score it
    gap = closed["tracking_gap"]  # its reference is the closed loop's own seed-gain laser run, rerun
    assert gap["variants"]["reference"]["rmse_mm"] == pytest.approx(
        closed["rmse_mm"][f"{gap['wire']}.{gap['scenario']}.{gap['controller']}.laser"], rel=1e-9)
    assert gap["variants"]["half_speed_target"]["rmse_mm"] != gap["variants"]["reference"]["rmse_mm"]


def test_metrics_in_reports_equal_metrics_in_mlflow(pipeline):
    from mlflow import MlflowClient

    root, env, *_ = pipeline
    client = MlflowClient(env["MLFLOW_TRACKING_URI"])
    card = json.loads((root / "models" / "type1" / "nn10" / "model_card.json").read_text())
    assert client.get_run(card["mlflow_run_id"]).data.metrics["val_rmse_mm"] == card["metrics"]["val_rmse_mm"]
    closed = json.loads((root / "reports" / "closed_loop.json").read_text())
    run = client.search_runs([client.get_experiment_by_name("closedloop").experiment_id])[0]
    assert len(closed["rmse_mm"]) == len(closed["runs"])
    for key, rmse_mm in closed["rmse_mm"].items():  # the summary DVC shows, the runs and MLflow agree
        assert run.data.metrics[f"{key}.rmse_mm"] == pytest.approx(rmse_mm)
    first = closed["runs"][0]
    assert closed["rmse_mm"][f"{first['wire']}.{first['scenario']}.{first['controller']}.{first['feedback']}"] == \
        first["rmse_mm"]
    for stage in ("simulate", "ingest", "preprocess", "sweep", "crosswire", "export", "closedloop"):
        experiment = client.get_experiment_by_name(stage)
        assert experiment is not None, stage
        for run in client.search_runs([experiment.experiment_id]):
            tags = run.data.tags
            if tags.get("sweep") == "parent":
                continue
            assert tags["stage"] in (stage, "sweep") and tags["git_commit"] and tags["wire"], (stage, tags)
            assert len(tags["config_hash"]) == 12 and run.data.params, (stage, run.info.run_name)
            if stage in ("sweep", "crosswire", "export", "closedloop"):
                assert tags["architecture"], (stage, run.info.run_name)
    versions = client.search_model_versions("name = 'smasense-type1-nn10'")
    assert versions and int(versions[0].version) == 1
    # models fitted without a run of their own name their data on the stage's run (the Dataset column)
    for stage, name in (("crosswire", "few-shot"), ("closedloop", "inverse-models")):
        run = next(r for r in client.search_runs([client.get_experiment_by_name(stage).experiment_id])
                   if r.info.run_name == stage)   # the latest (search_runs: newest first)
        names = {d.dataset.name for d in run.inputs.dataset_inputs}
        assert names and all(name in n for n in names), (stage, names)


def test_mlflow_server_serves_the_runs_metrics_and_artifacts(pipeline, mlflow_server):
    root, env, *_ = pipeline
    rest = mlflow_server(env["MLFLOW_TRACKING_URI"], cwd=root, env=env)
    sweep = rest.get("experiments/get-by-name", experiment_name="sweep")["experiment"]
    runs = rest.post("runs/search", {"experiment_ids": [sweep["experiment_id"]], "max_results": 100})["runs"]
    parents = [r for r in runs if any(t["key"] == "sweep" and t["value"] == "parent"
                                      for t in r["data"].get("tags", []))]
    assert len(parents) == 1
    children = [r for r in runs if any(t["key"] == "mlflow.parentRunId" and t["value"] == parents[0]["info"]["run_id"]
                                       for t in r["data"].get("tags", []))]
    assert len(children) == 12
    child = next(c for c in children if any(t["key"] == "architecture" and t["value"] == "nn10"
                                            for t in c["data"]["tags"]))
    metrics = {m["key"]: m["value"] for m in child["data"]["metrics"]}
    card = json.loads((root / "models" / "type1" / "nn10" / "model_card.json").read_text())
    assert metrics["val_rmse_mm"] == pytest.approx(card["metrics"]["val_rmse_mm"])
    history = rest.get("metrics/get-history", run_id=child["info"]["run_id"], metric_key="val_loss")["metrics"]
    assert len(history) >= 1
    artifacts = {f["path"] for f in rest.get("artifacts/list", run_id=child["info"]["run_id"]).get("files", [])}
    assert {"model_card.json", "prediction_vs_laser.png"} <= artifacts
    assert {t["key"]: t["value"] for t in sweep["tags"]}["mlflow.experimentKind"] == "custom_model_development"
    assert sorted(i["dataset"]["name"] for i in child["inputs"]["dataset_inputs"]) == ["type1-train", "type1-val"]


def test_dvc_metrics_and_plots(pipeline):
    root, env, *_ = pipeline
    metrics = _dvc(root, env, "metrics", "show", "--json")
    assert "reports/table1.json" in metrics.stdout
    _dvc(root, env, "plots", "show", "-o", str(root / "dvc_plots"))
    assert (root / "dvc_plots" / "index.html").exists()


def test_an_experiment_on_a_hydra_key_reruns_only_the_stages_that_read_it(pipeline):
    """Last in this module: it changes the reported model. The key is read by one stage, so the experiment
    costs seconds; which stage reads which section is tested for every stage in tests/test_pipeline_config.py."""
    root, env, *_ = pipeline
    # -S overrides compose from conf/, not from the last params.yaml: the smoke overrides are repeated
    result = _dvc(root, env, "exp", "run", *SMOKE, "-S", "report.model=nn08")
    ran = {stage for stage in STAGES if f"Running stage '{stage}'" in result.stdout}
    assert ran == {"report"}, ran  # the reported model is read by the report stage only
    assert yaml.safe_load((root / "params.yaml").read_text())["report"]["model"] == "nn08"
    cards = {m: json.loads((root / "models" / "type1" / m / "model_card.json").read_text())["metrics"]["val_rmse_mm"]
             for m in ("nn08", "nn10")}
    assert cards["nn08"] != cards["nn10"]
    reported = json.loads((root / "reports" / "report.json").read_text())["reported_model"]
    onnx = root / "models" / "exports" / "type1" / "nn08" / "model.onnx"
    assert reported["model"] == "nn08" and reported["val_rmse_mm"] == cards["nn08"]  # the value reached the stage
    assert reported["onnx_sha256"] == hashlib.sha256(onnx.read_bytes()).hexdigest()
    shown = json.loads(_dvc(root, env, "exp", "show", "--json").stdout)
    runs = [run["data"] for rev in shown for exp in rev.get("experiments") or [] for run in exp["revs"]]
    shown_val = {}  # both experiments side by side in `dvc exp show`, each with the metric its own report wrote
    for run in runs:
        model = run["params"]["params.yaml"]["data"]["report"]["model"]
        shown_val.setdefault(model, set()).add(run["metrics"]["reports/report.json"]["data"]["reported_model"]["val_rmse_mm"])
    assert shown_val == {"nn08": {cards["nn08"]}, "nn10": {cards["nn10"]}}, shown_val
