"""The tune stage never sees an evaluation scenario; the aggregate stage adds closed-loop logs to training."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from smasense.config import compose_config
from smasense.errors import ConfigError


def test_tuning_refuses_a_scenario_the_closed_loop_evaluates_on():
    from smasense.control.tuning import tuning_view

    with pytest.raises(ConfigError, match="evaluates on"):
        tuning_view(compose_config("tune", ["tune.scenario=paper_multisine"]))
    view = tuning_view(compose_config("tune"))
    assert list(view.scenarios) == ["tune_multisine"]  # nothing else is there to be read


def test_tuning_reads_only_the_tuning_scenario_and_starts_from_the_seed_gains(wires, rig_params, monkeypatch):
    from smasense.control import stage
    from smasense.control.controllers import fit_cubic_feedforward
    from smasense.control.tuning import tune_controller, tuning_view
    from smasense.rig.excitation import random_amplitude_frequency
    from smasense.rig.simulate import RunSpec, simulate_run

    wire = wires["type1"]
    trace, _ = simulate_run(wire, rig_params, random_amplitude_frequency, RunSpec("type1", "train", 120.0), 3)
    char = trace.i_true_mA, trace.d_true_mm
    ctx = stage.WireContext(wire, char, None, 2.5, {"feedforward": fit_cubic_feedforward(*char)}, {})
    cfg = compose_config("tune", ["tune.duration_scale=0.1", "tune.feedback=laser"])  # no estimator here
    view = tuning_view(cfg)
    seen = []
    real = stage.scenario_target

    def recording(scenario, *args, **kw):
        seen.append(scenario)
        return real(scenario, *args, **kw)

    monkeypatch.setattr(stage, "scenario_target", recording)
    result = tune_controller(view, ctx, rig_params, "pi_feedforward", 3, 0)
    assert len(seen) == 3 and all(s == cfg.scenarios.tune_multisine for s in seen)
    evaluated = [cfg.scenarios[name] for name in cfg.closedloop.scenarios]
    assert not any(s == e for s in seen for e in evaluated)
    assert result["seed_gains"] == {k: float(cfg.controllers.pi_feedforward[k]) for k in ("kp", "ki", "ka")}
    # the reported figures are tracking RMSEs (no temperature penalty), from runs that really tracked
    assert 0.0 < result["tuning_rmse_mm"] < 1.0 and 0.0 < result["seed_tuning_rmse_mm"] < 1.0
    assert not result["tuning_over_temperature"] or result["seed_tuning_over_temperature"]
    for k, bounds in cfg.tune.search_space.pi_feedforward.items():
        assert bounds.low <= result["gains"][k] <= bounds.high


def test_aggregation_refuses_collection_targets_from_an_evaluation_stream():
    from smasense.control.aggregate import check_disjoint

    cfg = compose_config("aggregate")
    check_disjoint(cfg)
    with pytest.raises(ConfigError, match="disjoint"):
        check_disjoint(compose_config("aggregate", [f"aggregate.seed={cfg.closedloop.seed}"]))


def test_aggregation_adds_closed_loop_logs_that_pass_ingest_and_change_the_training_data(smoke_models):
    from smasense.control.aggregate import run_stage
    from smasense.export.stage import run_stage as export

    root, common = smoke_models
    export(compose_config("export", [*common, "export.mcu.enabled=false", "export.models=[nn10]"]))
    cfg = compose_config("aggregate", [*common, "profile=smoke", "aggregate.rounds=1", "aggregate.run_s=6",
                                       "aggregate.controllers=[pi_feedforward,nn_direct_online]",
                                       "closedloop.scenarios=[paper_multisine]", "closedloop.duration_scale=0.05"])
    result = run_stage(cfg)
    cards = sorted((root / "data" / "aggregate" / "raw" / "type1").glob("*.run.yaml"))
    assert len(cards) == 2
    for path in cards:
        card = yaml.safe_load(path.read_text())
        assert card["source"] == "closed_loop" and card["split"] == "train"
        assert card["closed_loop"]["controller"] in ("pi_feedforward", "nn_direct_online")
    base = json.loads((root / "data" / "processed" / "type1" / "spec.json").read_text())["counts"]["train"]
    r0, r1 = result["rounds"]
    assert r1["ingested_files"] == len(list((root / "data" / "raw" / "type1").glob("*.csv"))) + 2  # all passed
    assert r1["training_runs"] == sorted([*base["runs"], *(p.name.removesuffix(".run.yaml") for p in cards)])
    assert r1["training_samples"] > base["samples"]
    model = root / "models" / "aggregate" / "type1" / "nn10" / "model_card.json"
    assert json.loads(model.read_text())["data_sha256"]["train.parquet"] != base_sha(root)
    fit = r1["retrained"]  # the retrained NN10 beside the trivial baselines on the combined training data
    assert set(fit["baselines_rmse_mm"]) == {"constant", "linear"}
    assert fit["verdict"]["vs_linear"] == pytest.approx(fit["val_rmse_mm"] / fit["baselines_rmse_mm"]["linear"]["val"])
    for r in (r0, r1):
        assert set(r["controllers"]) == {"pi_feedforward", "nn_direct_online"}
        assert all(np.isfinite(v) for c in r["controllers"].values() for v in c["estimate_rmse_mm"].values())
    assert json.loads((root / "reports" / "aggregate.json").read_text()) == json.loads(json.dumps(result))


AGGREGATE_SMOKE = ["profile=smoke", "aggregate.rounds=1", "aggregate.run_s=6", "aggregate.controllers=[pi_feedforward]",
                   "closedloop.scenarios=[paper_multisine]", "closedloop.duration_scale=0.05"]


def test_zero_rounds_writes_round_0_and_every_declared_output(smoke_models, tmp_path):
    from smasense.control.aggregate import run_stage
    from smasense.export.stage import run_stage as export

    root, common = smoke_models
    export(compose_config("export", [*common, "export.mcu.enabled=false", "export.models=[nn10]"]))
    reports = tmp_path / "reports"
    result = run_stage(compose_config("aggregate", [*common, *AGGREGATE_SMOKE, "aggregate.rounds=0",
                                                    f"paths.reports={reports}", f"aggregate.raw_dir={tmp_path}/raw",
                                                    f"aggregate.models_dir={tmp_path}/models"]))
    assert [r["round"] for r in result["rounds"]] == [0]
    assert json.loads((reports / "aggregate.json").read_text()) == json.loads(json.dumps(result))
    assert (tmp_path / "raw" / "type1").is_dir() and not any((tmp_path / "raw" / "type1").iterdir())
    # round 0's model is the pipeline's own, trained and exported, in the layout of a retrained one
    for part in ("type1/nn10/model_card.json", "exports/type1/nn10/c/sma_nn10.c"):
        assert (tmp_path / "models" / part).read_bytes() == (root / "models" / part).read_bytes()


def test_a_retrained_model_that_does_not_beat_its_baselines_stops_the_stage(smoke_models, tmp_path):
    from smasense.control.aggregate import run_stage
    from smasense.export.stage import run_stage as export
    from smasense.nets.baselines import FailedFitError

    root, common = smoke_models
    export(compose_config("export", [*common, "export.mcu.enabled=false", "export.models=[nn10]"]))
    # a margin no network meets (100x better than the linear fit): the verdict must be a failed fit
    with pytest.raises(FailedFitError, match="retrained nn10 .* a failed fit"):
        run_stage(compose_config("aggregate", [*common, *AGGREGATE_SMOKE, "baselines.required=[nn10]",
                                               "baselines.min_improvement=0.99", f"paths.reports={tmp_path}",
                                               f"aggregate.raw_dir={tmp_path}/raw",
                                               f"aggregate.models_dir={tmp_path}/models"]))
    assert not (tmp_path / "aggregate.json").exists() and not (tmp_path / "models").exists()


def base_sha(root):
    return json.loads((root / "data" / "processed" / "type1" / "spec.json").read_text())["sha256"]["train.parquet"]
