"""Cross-wire calibration: laser-free normalization, held-out wires, calibrated export parity, clear errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from smasense.config import compose_config
from smasense.errors import ConfigError, SmasenseError
from smasense.features.wire_normalization import (WireCard, WireConstants, air_convection_W_per_m2K,
                                                  cold_resistance_ohm, heat_loss_scale_W)
from smasense.nets.shared import normalized_split

SPEC = {"sample_rate_Hz": 1000.0, "low_current": {"threshold_mA": 2.0, "policy": "hold"},
        "window": {"n_samples": 10, "lag_samples": 100}}
CARD = WireCard("w", 50e-6, 0.2, 23.0, 66.65)


def _table(rng, n=5000, d_mm=None):
    i = np.r_[np.full(100, 5.0), rng.uniform(5, 90, n - 100)]
    R = 110.0 + rng.normal(0, 0.1, n)
    end = np.zeros(n, bool)
    end[1000::7] = True
    return {"run_id": np.array(["a"] * (n // 2) + ["b"] * (n - n // 2)), "v_V": R * i * 1e-3, "i_mA": i,
            "R_ohm": R, "P_W": R * (i * 1e-3) ** 2, "d_mm": rng.uniform(0, 3, n) if d_mm is None else d_mm,
            "window_end": end}


def test_normalization_uses_no_laser_data():
    """Inputs and per-wire constants are the same whatever the laser says; only the target follows it."""
    rng = np.random.default_rng(0)
    table = _table(rng)
    other = {**table, "d_mm": np.random.default_rng(1).uniform(-5, 50, len(table["d_mm"]))}
    a, b = (normalized_split(t, CARD, SPEC, "R+P+D", "test") for t in (table, other))
    np.testing.assert_array_equal(a.x, b.x)
    assert a.constants == b.constants and a.D_scale_mm == b.D_scale_mm
    assert not np.allclose(a.strain, b.strain)
    assert len(a.constants) == 2  # one cold-resistance reading per run


def test_cold_resistance_is_read_in_the_first_50_ms_only():
    v, i = np.full(2000, 0.55), np.full(2000, 5.0)
    hot = v.copy()
    hot[50:] *= 1.2  # the wire heats after the reading
    assert cold_resistance_ohm(v, i, 1000, 2.0) == pytest.approx(110.0)
    assert cold_resistance_ohm(hot, i, 1000, 2.0) == pytest.approx(110.0)
    with pytest.raises(SmasenseError, match="no cold-resistance reading"):
        cold_resistance_ohm(v, np.zeros(2000), 1000, 2.0, where="run x")


def test_heat_loss_scale_from_geometry():
    # Churchill-Chu in still air: ~264 W/m^2K at 80 C for 50 um (conf/wire/type1.yaml's source)
    assert air_convection_W_per_m2K(50e-6, 80.0, 23.0) == pytest.approx(267, rel=0.03)
    longer = WireCard("w", 50e-6, 0.4, 23.0, 66.65)
    assert heat_loss_scale_W(longer) == pytest.approx(2 * heat_loss_scale_W(CARD))
    c = WireConstants.laser_free(CARD, 110.0)
    assert c.D_scale_mm == pytest.approx(1.0)  # 200 mm U-shaped wire: 1 % strain moves the slider 1 mm
    assert c.for_variant("none") == WireConstants(1.0, 1.0, 1.0)


def test_held_out_and_extra_training_wires_are_configured_and_cited(sim_cfg):
    from smasense.rig.params import wire_from_config

    c = compose_config("calibrate").calibrate
    validation, blind, extra = list(c.validation_wires), list(c.blind_wires), list(c.extra_training_wires)
    held = validation + blind
    assert len(validation) >= 2 and len(blind) >= 1 and extra
    assert not set(validation) & set(blind)
    assert not set(extra) & set(held)   # more training wires, never a held-out one
    for w in held + extra:
        assert w in sim_cfg.simulate.wires  # the simulate stage writes their logs
        p = wire_from_config(sim_cfg.wires[w])
        assert p.steady_state_temperature_C(p.current_max_mA, 23.0) <= p.max_temperature_C
        assert "[DS]" in (Path(__file__).parents[2] / "conf" / "wire" / f"{w}.yaml").read_text()


def _cfg(common, *extra):
    return compose_config("calibrate", [*common, "profile=smoke", "calibrate.shared_wires=[type1]",
                                        "calibrate.extra_training_wires=[]", "calibrate.validation_wires=[type2]", "calibrate.curve_seconds=[10,20]",
                                        "calibrate.export_seconds=20", "calibrate.few_shot.steps=20",
                                        "calibrate.few_shot.max_windows=500", "calibrate.scratch_seconds=[20]",
                                        "calibrate.targets.few_shot_seconds=20", "train.progress_bar=false", *extra])


def test_held_out_wire_never_enters_shared_training(smoke_data, tmp_path):
    """The shared model is bit-identical whether the held-out wire's data is there or garbage."""
    from smasense.nets.calibrate import ensure_shared, check_config, run_card_ambient_C, wire_card

    root, common = smoke_data
    for leak in ("calibrate.shared_wires=[type1,type2]", "calibrate.extra_training_wires=[type2]",
                 "calibrate.extra_training_wires=[type3]", ):
        with pytest.raises(ConfigError, match="held-out"):
            check_config(_cfg(common, leak, "calibrate.blind_wires=[type3]"))
    with pytest.raises(ConfigError, match="both calibrate.validation_wires and calibrate.blind_wires"):
        check_config(_cfg(common, "calibrate.blind_wires=[type2]"))
    # ... nor the standardization of its inputs
    from smasense.nets.shared import fit_shared_normalization

    split = normalized_split(_table(np.random.default_rng(0)), WireCard("type2", 50e-6, 0.2, 23.0, 66.65), SPEC,
                             "R+P+D", "test")
    with pytest.raises(ConfigError, match="held-out wire.s. type2"):
        fit_shared_normalization([split], ["type2"])
    # ... nor early stopping (the epoch is chosen on the val splits): refused before any training
    from smasense.nets.shared import train_shared

    train_split = normalized_split(_table(np.random.default_rng(1)), WireCard("type1", 50e-6, 0.2, 23.0, 66.65), SPEC,
                                   "R+P+D", "train")
    with pytest.raises(ConfigError, match="early-stopping wires .* held-out wire.s. type2"):
        train_shared([train_split], [train_split, split], None, None, None, ["type2"], {}, "R+P+D")
    # the extra training wires train the shared model beside the scored ones
    assert check_config(_cfg(common, "calibrate.extra_training_wires=[type2]", "calibrate.validation_wires=[]")) == \
        (["type1", "type2"], [])
    weights = []
    for variant in ("clean", "garbage"):
        cfg = _cfg(common, f"paths.models={tmp_path / variant}")
        shared, held = check_config(cfg)
        cards = {w: wire_card(cfg, w, run_card_ambient_C(root / "data" / "interim" / w)) for w in shared}
        # every split of the held-out wire is garbage: its training, early-stopping (val) and test data
        held_splits = [root / "data" / "processed" / "type2" / f"{k}.parquet" for k in ("train", "val", "test")]
        saved = [p.read_bytes() for p in held_splits]
        if variant == "garbage":
            for p in held_splits:
                p.write_bytes(b"not a parquet file")
        try:
            net, card = ensure_shared(cfg, shared, held, cards)
        finally:
            for p, b in zip(held_splits, saved):
                p.write_bytes(b)
        assert card["training_wires"] == ["type1"] and card["held_out"] == ["type2"]
        assert card["early_stopping_wires"] == ["type1"] and card["normalization_wires"] == ["type1"]
        weights.append({k: v.clone() for k, v in net.state_dict().items()})
    assert all(torch.equal(weights[0][k], weights[1][k]) for k in weights[0])


@pytest.fixture(scope="module")
def calibrated(smoke_models):
    """The calibrate stage run once on the smoke data: its result, and the shared model the tests below use."""
    from smasense.nets.calibrate import run_stage

    root, common = smoke_models
    return run_stage(_cfg(common)), root, common


def test_calibrate_stage_and_calibrated_export(calibrated):
    result, root, common = calibrated
    assert set(result["wires"]) == {"type1", "type2"} and result["wires"]["type2"]["held_out"]
    for r in result["wires"].values():
        assert [row["seconds"] for row in r["curve"]] == [10.0, 20.0]
        assert np.isfinite(r["zero_shot_rmse_mm"]) and r["reference_rmse_mm"] > 0
        assert set(r["curve"][0]["calibration_excitation_baselines_rmse_mm"]) == {"training_mean", "linear"}
        # the per-wire model from scratch on the same seconds, where configured, beside the few-shot
        assert "scratch_rmse_mm" not in r["curve"][0] and r["curve"][1]["scratch_rmse_mm"] > 0
    assert set(result["normalization_ablation_pct_of_stroke"]) == {"none", "R", "R+P", "R+D", "R+P+D"}
    # every calibrated export passed its parity checks (export_calibrated raises otherwise)
    for w in ("type1", "type2"):
        out = root / "models" / "calibrate" / "exports" / w
        on_disk = json.loads((out / "calibrated.json").read_text())
        assert all(on_disk["checks"].values()) and on_disk["c_stream_ticks_compared"] > 0
        assert (out / "c" / "sma_shared.c").exists() and (out / "c" / f"sma_shared_wire_{w}.c").exists()
    # one binary for every wire: the network sources are identical, only the constants differ
    a, b = ((root / "models" / "calibrate" / "exports" / w / "c" / "sma_shared.c").read_text() for w in ("type1", "type2"))
    assert a == b
    # ... and one ONNX file, exported once by the stage
    shared_onnx = (root / "models" / "calibrate" / "shared" / "nn10" / "model.onnx").read_bytes()
    assert all((root / "models" / "calibrate" / "exports" / w / "model.onnx").read_bytes() == shared_onnx
               for w in ("type1", "type2"))
    # the target's reference is each wire's own per-wire NN10, scored on its TEST split (not validation)
    for w, model_dir in (("type1", root / "models" / "type1" / "nn10"),
                         ("type2", root / "models" / "calibrate" / "reference" / "type2" / "nn10")):
        card = json.loads((model_dir / "model_card.json").read_text())
        assert card["wire"] == w and result["wires"][w]["reference_model"] == str(model_dir)
        assert result["wires"][w]["reference_rmse_mm"] == pytest.approx(card["metrics"]["test_rmse_mm"], rel=1e-5)
        assert card["metrics"]["val_rmse_mm"] != pytest.approx(card["metrics"]["test_rmse_mm"], rel=1e-3)
    assert result["wires"]["type1"]["role"] == "training" and result["wires"]["type2"]["role"] == "validation"
    md = (root / "reports" / "calibrate.md").read_text()
    assert "| type2 | validation |" in md and "## Targets" in md and "from scratch on the same 20 s" in md
    assert "**validation wires" in md and "**blind-test wires" not in md   # the smoke profile has none
    assert set(result["stage_seconds"]) == {"shared and reference trainings", "learning curves and exports",
                                            "ablation, embedded cost, figures"}
    assert (root / "reports" / "figures" / "calibrate" / "learning_curves.png").exists()
    # every model of the curves and every export judged beside its baselines; each failed fit in the report
    for w, r in result["wires"].items():
        for row in r["curve"]:
            judged = {k for k in ("calibration_excitation", "compared_method", "random_log", "scratch")
                      if f"{k}_rmse_mm" in row}
            assert set(row["verdicts"]) == judged
        assert "passed" in result["exports"][w]["verdict"] and "passed" in r["reference_verdict"]
    marks = sum(not v["passed"] for r in result["wires"].values() for row in r["curve"] for v in row["verdicts"].values())
    marks += sum(not e["verdict"]["passed"] for e in result["exports"].values())
    marks += sum(not r["reference_verdict"]["passed"] for r in result["wires"].values())
    table_lines = [line for line in md.splitlines() if line.startswith("|")]
    assert sum(line.count("**FAILED FIT**") for line in table_lines) == marks
    assert ("WARNING: failed fits" in md) == bool(result["failed_fits"])


def test_fits_and_early_stopping_never_see_the_test_split(smoke_models, tmp_path, monkeypatch):
    """With every test laser sample at 777 mm, no training of the stage (shared model, per-wire references, the
    models from scratch) and no few-shot fit sees a target of that size, while the scores (the references' too)
    do: the few-shot fits use the calibration recording only, early stopping the validation split only, and
    the target's reference is the per-wire NN10's test RMSE."""
    import shutil

    import pyarrow as pa
    import pyarrow.parquet as pq

    import smasense.nets.calibrate as calibrate
    import smasense.nets.train as train
    from smasense.nets.calibrate import run_stage

    root, common = smoke_models
    shutil.copytree(root / "data", tmp_path / "data")
    for w in ("type1", "type2"):
        path = tmp_path / "data" / "processed" / w / "test.parquet"
        table = pq.read_table(path)
        k = table.schema.get_field_index("d_mm")
        pq.write_table(table.set_column(k, "d_mm", pa.array(np.full(len(table), 777.0))), path)
    fits, few_shot_fits = [], []
    real_fit, real_calibration = train.fit, calibrate.fit_calibration

    def spy_fit(module, train_ds, val_ds, *args, **kwargs):
        fits.append((float(train_ds.target.abs().max()), float(val_ds.target.abs().max())))
        return real_fit(module, train_ds, val_ds, *args, **kwargs)

    def spy_calibration(net, ds, *args, **kwargs):
        few_shot_fits.append(float(ds.target.abs().max()))
        return real_calibration(net, ds, *args, **kwargs)

    calibrations, real_calibrate_on = [], calibrate.calibrate_on

    def spy_calibrate_on(net, norm, rec, c):   # the last window end each few-shot fit sees [samples]
        calibrations.append(int(rec.ends.max()))
        return real_calibrate_on(net, norm, rec, c)

    monkeypatch.setattr(train, "fit", spy_fit)
    monkeypatch.setattr(calibrate, "fit_calibration", spy_calibration)
    monkeypatch.setattr(calibrate, "calibrate_on", spy_calibrate_on)
    moved = [o for o in common if not o.startswith("paths.root=")] + [f"paths.root={tmp_path}"]
    result = run_stage(_cfg(moved, "calibrate.n_jobs=1"))   # one process: the spies see every fit
    assert len(fits) == 5   # the shared model, two references, two models from scratch (20 s)
    assert max(max(f) for f in fits) < 50.0, fits   # mm or % strain: never the test laser's 777 mm
    assert len(few_shot_fits) == 2 * (2 * 3 + 1)   # per wire: 2 lengths x (calib., random, compared), the export
    assert max(few_shot_fits) < 50.0, few_shot_fits
    # each point of the learning curve sees its seconds only (calibration excitation, random log, compared method;
    # then the export's 20 s), from either recording
    rate_Hz = json.loads((tmp_path / "data" / "processed" / "type1" / "spec.json").read_text())["sample_rate_Hz"]
    seconds = [10, 10, 10, 20, 20, 20, 20] * 2
    assert all(end < s * rate_Hz for end, s in zip(calibrations, seconds)), (calibrations, rate_Hz)
    assert sum(end >= 10 * rate_Hz for end in calibrations) >= 6   # the 20 s fits do reach past the first 10 s
    for r in result["wires"].values():   # ... while every score reads the test split
        assert r["reference_rmse_mm"] > 700 and r["zero_shot_rmse_mm"] > 700


def _curve_row(seconds, few_mm, zero_kept=False):
    return {"seconds": seconds, "calibration_excitation_rmse_mm": few_mm, "compared_method_rmse_mm": few_mm,
            "random_log_rmse_mm": few_mm, "calibration_excitation_output_ridge_strength": None if zero_kept else 0.01,
            "calibration_excitation_baselines_rmse_mm": {"linear": 1.0, "training_mean": 2.0}}


def test_targets_judge_each_group_at_the_target_seconds_against_each_wires_own_reference():
    """Few-shot / per-wire NN10 at calibrate.targets.few_shot_seconds (not export_seconds), over the wire's own
    reference; each group (training, validation, blind) judged apart; where few-shot equals zero-shot (the
    output neuron kept) or is worse, the report says so."""
    from omegaconf import OmegaConf

    from smasense.nets.calibrate_report import target_lines, targets

    t = OmegaConf.create({"few_shot_seconds": 60, "few_shot_max_ratio": 1.5, "zero_shot_max_pct_of_stroke": 3.0,
                          "cost_max_ratio": 1.2})
    wires = {  # (role, reference [mm], few-shot at 30 s and 60 s [mm], zero-shot [mm], zero-shot [% stroke])
        "a": ("training", 0.10, 0.50, 0.12, 0.13, 1.0),
        "b": ("validation", 0.02, 0.021, 0.04, 0.04, 2.0),   # few-shot = zero-shot: the CV kept the neuron
        "c": ("blind", 0.05, 0.06, 0.09, 0.08, 4.0),   # few-shot worse than zero-shot; ratio 1.8
    }
    result = {"curve_seconds": [30.0, 60.0], "export_seconds": 30.0, "compared_method": "gradient constants",
              "wires": {w: {"role": role, "held_out": role != "training", "reference_rmse_mm": ref,
                            "zero_shot_rmse_mm": zero, "zero_shot_pct_of_stroke": pct,
                            "curve": [_curve_row(30.0, f30), _curve_row(60.0, f60, zero_kept=f60 == zero)]}
                        for w, (role, ref, f30, f60, zero, pct) in wires.items()}}
    out = targets(result, t)
    assert out["few_shot_ratio_to_reference"] == pytest.approx({"a": 1.2, "b": 2.0, "c": 1.8})
    assert out["roles"] == {"training": ["a"], "validation": ["b"], "blind": ["c"]}
    assert out["few_shot_met_by_role"] == {"training": True, "validation": False, "blind": False}
    assert out["zero_shot_met_by_role"] == {"validation": True, "blind": False} and not out["zero_shot_met"]
    assert {w: v["verdict"] for w, v in out["few_shot_against_zero_shot"].items()} == \
        {"a": "better", "b": "equal", "c": "worse"}
    result["targets"] = out
    text = "\n".join(target_lines({**result, "embedded_cost": {"available": False, "reason": "none"}}))
    assert "- the same test RMSE as zero-shot: b (validation; few-shot / zero-shot 1.000; the ridge " \
           "cross-validation kept the shared output neuron)" in text
    assert "- WORSE than zero-shot: c (blind;" in text and "few-shot (60 s)" in text and "30 s" not in text
    # a target length that is not a point of the learning curve is an error, not a silent "not met"
    with pytest.raises(ConfigError, match="few_shot_seconds = 45 s is not a point of the learning curve"):
        targets(result, OmegaConf.merge(t, {"few_shot_seconds": 45}))


def test_calibrated_c_takes_the_wire_constants(calibrated, tmp_path):
    """The same C binary gives another answer for another wire's constants, and the torch reference agrees."""
    from smasense.export.c_build import compile_shared
    from smasense.export.calibrated import PREFIX, WireHostModel, c_wire_constants
    from smasense.features.normalization import Normalization
    from smasense.nets.calibrate import shared_dir
    from smasense.nets.shared import Calibration, PhysicalCalibratedNet, load_shared

    _, root, common = calibrated
    cfg = _cfg(common)
    exports = root / "models" / "calibrate" / "exports" / "type1" / "c"
    net, card = load_shared(shared_dir(cfg))
    norm = Normalization.from_dict(card["normalization"])
    lib = compile_shared(exports / f"{PREFIX}.c", tmp_path / "shared.so")
    windows = np.stack([np.linspace([100.0, 0.05], [110.0, 0.6], 10)] * 3).astype(np.float32)
    outs = []
    for R_cold, gain in ((111.0, 1.0), (90.0, 1.3)):
        constants = WireConstants(R_cold, 0.3, 1.0)
        calib = Calibration.identity(net.spec)
        with torch.no_grad():
            calib.input_gain.fill_(gain)
        host = WireHostModel(lib, 10, 2, c_wire_constants(net, norm, constants, calib))
        c_out = host.net(windows)
        with torch.inference_mode():
            ref = PhysicalCalibratedNet(net, norm, constants, calib)(torch.from_numpy(windows)).numpy()
        np.testing.assert_allclose(c_out, ref, atol=1e-4)
        outs.append(c_out)
    assert not np.allclose(outs[0], outs[1])


def test_calibrated_export_checks_the_shared_onnx_it_copies(calibrated, tmp_path):
    """The shared ONNX file every calibrated export copies is checked against the wire's torch model: one of
    another network (a weight changed) fails the export."""
    import onnx
    from onnx import numpy_helper

    from smasense.nets.calibrate import calibrate_wire, shared_dir

    _, root, common = calibrated
    cfg = _cfg(common, f"paths.models={root / 'models'}")
    good = shared_dir(cfg) / "model.onnx"
    model = onnx.load(str(good))
    weight = max(model.graph.initializer, key=lambda w: np.prod(w.dims))
    weight.CopyFrom(numpy_helper.from_array(numpy_helper.to_array(weight) + np.float32(0.5), weight.name))
    bad = tmp_path / "other.onnx"
    onnx.save(model, str(bad))
    with pytest.raises(SmasenseError, match="onnx_parity': False"):
        calibrate_wire(cfg, "type1", 20, shared_onnx=bad)
    assert calibrate_wire(cfg, "type1", 20, shared_onnx=good)["checks"]["onnx_parity"]


def test_zero_shot_of_a_new_wire_from_its_run_card_and_a_cold_reading(calibrated):
    """A wire with no logs at all (no data/processed, no data/interim): `wire=<name> seconds=0 R_cold_ohm=<r>`
    writes its zero-shot export, parity-checked on a synthetic electrical log and marked unscored."""
    from smasense.nets.calibrate import run_stage, shared_dir

    _, root, common = calibrated
    wire = "flexinol_25um_150mm"   # a configured wire the smoke profile never simulates
    assert not (root / "data" / "processed" / wire).exists() and not (root / "data" / "interim" / wire).exists()
    assert (shared_dir(_cfg(common)) / "shared_card.json").exists()
    result = run_stage(_cfg(common, f"wire={wire}", "seconds=0", "R_cold_ohm=334.5"))
    out = root / "models" / "calibrate" / "exports" / wire
    on_disk = json.loads((out / "calibrated.json").read_text())
    assert on_disk == result and all(result["checks"].values()) and result["c_stream_ticks_compared"] > 0
    assert result["scored"] is False and result["test_rmse_mm"] is None and "unscored" in result["mode"]
    assert result["constants"]["R_cold_ohm"] == pytest.approx(334.5)
    assert (out / "c" / f"sma_shared_calibration_{wire}.c").exists()
    for bad, match in ((["seconds=0", "R_cold_ohm=0"], "not a positive cold-resistance reading"),
                       (["seconds=30", "R_cold_ohm=334.5"], "calibrates zero-shot")):
        with pytest.raises(SmasenseError, match=match):
            run_stage(_cfg(common, f"wire={wire}", *bad))


def test_a_cold_reading_that_cannot_be_the_wire_is_refused_before_any_work(smoke_models):
    """A reading in kohm or mohm (1000x off), a non-number, an ambient no lab has: one clear error, before the
    shared model is even loaded (no export)."""
    from smasense.nets.calibrate import nominal_cold_resistance_ohm, run_stage

    _, common = smoke_models
    wire = "flexinol_25um_150mm"
    nominal = nominal_cold_resistance_ohm(_cfg(common), wire, 22.0)
    assert 300 < nominal < 340   # rho_M L / A of 25 um over 150 mm; the simulated wire reads 334.5 ohm cold
    for bad, error, match in ((["R_cold_ohm=0.3345"], SmasenseError, r"0\.001\d*x the"),
                              (["R_cold_ohm=334500"], SmasenseError, r"e\+03x the"),
                              (["R_cold_ohm=abc"], ConfigError, "R_cold_ohm='abc' is not a number"),
                              (["R_cold_ohm=334.5", "ambient_C=abc"], ConfigError, "ambient_C='abc' is not a number"),
                              (["R_cold_ohm=334.5", "ambient_C=500"], SmasenseError, "no lab's ambient")):
        with pytest.raises(error, match=match):
            run_stage(_cfg(common, f"wire={wire}", "seconds=0", *bad))


def test_calibrate_errors(smoke_models, monkeypatch):
    from smasense.nets.calibrate import calibrate_wire, check_recording
    from smasense.nets.shared import WireSplit

    root, common = smoke_models
    cfg = _cfg(common)
    with pytest.raises(SmasenseError, match="too little"):
        calibrate_wire(cfg, "type2", 3)
    with pytest.raises(ConfigError, match="unknown wire 'nope'"):
        calibrate_wire(cfg, "nope", 60)
    cold = WireSplit("w", np.ones((2000, 2)), np.full(2000, 0.1), np.full(2000, 0.1), np.arange(1000, 2000),
                     None, [], 1.0)
    with pytest.raises(SmasenseError, match="never left the cold state"):
        check_recording(cold, 30, cfg.calibrate)
    # ... and the entry point's calibrate_wire refuses such a recording before any fit or export
    import smasense.nets.calibrate as calibrate

    monkeypatch.setattr(calibrate, "record_calibration", lambda *args, **kwargs: cold)
    with pytest.raises(SmasenseError, match="never left the cold state"):
        calibrate_wire(cfg, "type2", 30)
    monkeypatch.undo()
    # the entry point: an unknown wire is one clear line naming it and the known ones, no traceback
    run = subprocess.run([sys.executable, "pipelines/calibrate.py", "wire=nope", "seconds=60", *common],
                         capture_output=True, text=True, cwd=Path(__file__).parents[2])
    assert run.returncode != 0 and "wire/nope" in run.stderr and "flexinol_25um" in run.stderr
    assert "Traceback" not in run.stderr


def test_calibration_excitation_crosses_the_transformation_every_few_seconds():
    """It starts with a major loop (the whole stroke: floor -> top of the range -> floor at the band's middle
    rate), then sub-threshold heatings from the floor between transitions through the middle of the current
    range: at 0.1-0.2 Hz a crossing of the middle at least every 10 s, starting from the sensing floor (the
    cold-resistance reading)."""
    from smasense.nets.calibrate import calibration_current

    i = calibration_current(120.0, 1000.0, np.random.default_rng(3), low=5.0, high=90.0,
                            frequency_min_Hz=0.1, frequency_max_Hz=0.2)
    assert len(i) == 120_000 and i[0] == pytest.approx(5.0, abs=0.1) and i.min() >= 5.0 and i.max() <= 90.0
    crossings = np.flatnonzero(np.diff(np.sign(i - 47.5)) != 0)
    assert crossings[0] < 5_000 and np.max(np.diff(crossings)) <= 10_000 and len(crossings) >= 12
    half_s = 1.0 / (2.0 * np.sqrt(0.1 * 0.2))   # the major loop's transitions: 3.5 s each
    top, back = int(round(half_s * 1000)), 2 * int(round(half_s * 1000))
    assert i[top - 1] == pytest.approx(90.0) and i[back - 1] == pytest.approx(5.0)
    # then a heating from the floor that stays below the middle (the cold wire's R rises, its strain does not):
    # before the next crossing of the middle the current comes to rest (a transition ends) below it ...
    nxt = crossings[crossings > back][0]
    slope = np.abs(np.diff(i))
    rest = back + 500 + np.argmin(slope[back + 500:nxt])
    assert slope[rest] < 0.01 * slope[nxt] and 5.0 < i[rest] < 47.5
    # ... and the wire is cooled to the floor again and again
    assert len(np.flatnonzero(np.diff((i[back:] <= 5.0 + 1e-9).astype(int)) == 1)) >= 3


@pytest.mark.parametrize("name", ["nn06", "nn08", "nn10", "nn11", "nn_ff"])
def test_wire_constants_c_matches_the_calibrated_reference(name, tmp_path):
    """generate_c(wire_constants=True) with every calibration field non-trivial (H1 bias shift included, which
    a recurrent sigmoid H1 needs from t = 1 together with the rational sigmoid's folded offset) agrees with
    PhysicalCalibratedNet, per architecture; the wire's constants file builds against the generated header."""
    from omegaconf import OmegaConf

    from smasense.export.c_build import compile_shared
    from smasense.export.c_codegen import generate_c
    from smasense.export.calibrated import PREFIX, WireHostModel, c_wire_constants, c_wire_source
    from smasense.features.normalization import Normalization
    from smasense.nets.architectures import ArchSpec, SelfSensingNet
    from smasense.nets.shared import Calibration, PhysicalCalibratedNet
    from smasense.paths import conf_dir

    spec = ArchSpec.from_config(OmegaConf.load(conf_dir() / "model" / f"{name}.yaml"))
    torch.manual_seed(0)
    net = SelfSensingNet(spec).eval()
    norm_dict = {"names": ["R_ohm", "P_W"], "mean": [1.05, 0.9], "std": [0.04, 0.6]}   # normalized units
    card = {**SPEC, "wire": "any", "filter": {"window_samples": 64, "sigma_samples": 20.0}, "normalization": norm_dict}
    for fname, text in generate_c(net, card, PREFIX, wire_constants=True).items():
        (tmp_path / fname).write_text(text)
    lib = compile_shared(tmp_path / f"{PREFIX}.c", tmp_path / "shared.so")
    norm = Normalization.from_dict(norm_dict)
    constants = WireConstants(95.0, 0.35, 12.0)
    calib = Calibration.identity(spec)
    g = torch.Generator().manual_seed(1)
    with torch.no_grad():
        for p in calib.parameters():
            p.add_(0.3 * torch.randn(p.shape, generator=g))
    fields = c_wire_constants(net, norm, constants, calib)
    (tmp_path / "wire.c").write_text(c_wire_source("w", fields, constants, 2, spec.h1_units))
    compile_shared(tmp_path / "wire.c", tmp_path / "wire.so")
    rng = np.random.default_rng(2)
    windows = np.stack([rng.normal([100.0, 0.3], [4.0, 0.2], (10, 2)) for _ in range(200)]).astype(np.float32)
    c_out = WireHostModel(lib, 10, 2, fields).net(windows)
    with torch.inference_mode():
        ref = PhysicalCalibratedNet(net, norm, constants, calib)(torch.from_numpy(windows)).numpy()
    assert np.mean(ref > 0) > 0.1   # not all clipped by the ReLU: the comparison sees the network
    np.testing.assert_allclose(c_out, ref, atol=1e-4 * constants.D_scale_mm)
    # the same wire set at run time from its physical constants (sma_shared_wire_set): the firmware's route
    from smasense.export.calibrated import (c_calibration_source, c_wire_calibration, c_wire_set, c_wire_set_sources,
                                            shipped_parity)

    for fname, text in c_wire_set_sources(2, spec.h1_units, spec.last_hidden_units).items():
        (tmp_path / fname).write_text(text)
    setter = compile_shared(tmp_path / f"{PREFIX}_wire_set.c", tmp_path / "wire_set.so")
    calibration = c_wire_calibration(net, norm, calib).astype(np.float32)
    (tmp_path / f"{PREFIX}_calibration_w.c").write_text(c_calibration_source("w", calibration, 2, spec.h1_units))
    set_fields = c_wire_set(setter, calibration, 95.0, 0.35, 12.0)
    np.testing.assert_allclose(set_fields, fields, rtol=1e-6, atol=1e-7)
    # the export's parity runs the SHIPPED files: the baked constants and the calibration as their .c files define
    # them (a swapped field in either generator fails here), the setter's struct from the physical constants
    (tmp_path / f"{PREFIX}_wire_w.c").write_text(c_wire_source("w", fields, constants, 2, spec.h1_units))
    tol = 1e-4 * constants.D_scale_mm
    build = tmp_path / "build"
    build.mkdir()
    figures, _ = shipped_parity(tmp_path, "w", constants, 10, len(fields), windows, ref, build)
    assert figures["c_net_vs_onnxruntime_max_abs_mm"] <= tol and figures["c_wire_set_vs_onnxruntime_max_abs_mm"] <= tol
    # ... and the setter's figure is the setter's: a shipped calibration off by 1 % strain in the output bias fails
    # it alone (the baked constants still agree)
    off = calibration.copy()
    off[-1] += 1.0
    (tmp_path / f"{PREFIX}_calibration_w.c").write_text(c_calibration_source("w", off, 2, spec.h1_units))
    figures, _ = shipped_parity(tmp_path, "w", constants, 10, len(fields), windows, ref, build)
    assert figures["c_net_vs_onnxruntime_max_abs_mm"] <= tol
    assert figures["c_wire_set_vs_onnxruntime_max_abs_mm"] > 100 * tol
    other = WireConstants(120.0, 0.2, 3.0)   # another reading: another wire struct, the Python reference agrees
    with torch.inference_mode():
        ref_other = PhysicalCalibratedNet(net, norm, other, calib)(torch.from_numpy(windows)).numpy()
    np.testing.assert_allclose(WireHostModel(lib, 10, 2, c_wire_set(setter, calibration, 120.0, 0.2, 3.0)).net(windows),
                               ref_other, atol=1e-4 * other.D_scale_mm)
    # refused, the wire left unchanged: non-finite, zero, negative, subnormal constants (R_cold = 1e-39 divides a
    # gain to Inf) and constants whose product overflows to Inf
    for bad in ((0.0, 0.35, 12.0), (float("nan"), 0.35, 12.0), (95.0, float("inf"), 12.0), (95.0, 0.35, -1.0),
                (1e-39, 0.35, 12.0), (95.0, 1e-45, 12.0), (95.0, 0.35, 3e38)):
        assert c_wire_set(setter, calibration, *bad) is None, bad


def test_output_ridge_refits_the_output_neuron_and_ignores_clipped_windows():
    """The closed-form refit recovers a wire's output neuron from the frozen hidden features, although most
    windows are clipped by the output ReLU (a plain least-squares line through them would be pulled off)."""
    from omegaconf import OmegaConf

    from smasense.nets.architectures import ArchSpec, SelfSensingNet
    from smasense.nets.shared import Calibration, calibrated_forward, fit_output_ridge, output_layer
    from smasense.paths import conf_dir

    spec = ArchSpec.from_config(OmegaConf.load(conf_dir() / "model" / "nn10.yaml"))
    torch.manual_seed(0)
    net = SelfSensingNet(spec).eval()
    x = torch.randn(3000, 10, 2)
    with torch.no_grad():
        h = net.hidden(x).double().numpy()
    w_true = net.out.weight.detach().double().numpy()[0] + np.random.default_rng(0).normal(0, 0.5, h.shape[1])
    pre = h @ w_true
    b_true = -float(np.quantile(pre, 0.6))    # 60 % of the windows clipped to zero
    y = torch.from_numpy(np.maximum(pre + b_true, 0.0)).float()
    calib = Calibration.identity(spec)
    info = fit_output_ridge(net, calib, x, y, [1e-8], folds=5)
    assert info["strength"] == 1e-8    # the refit predicts held-back stretches better than the shared neuron
    w, b = output_layer(net, calib)
    live = h.std(axis=0) > 1e-6    # a ReLU unit dead on every window: its weight is not identifiable ...
    assert live.sum() >= 4
    np.testing.assert_allclose(w[live], w_true[live], atol=2e-3)
    np.testing.assert_allclose(w[~live], net.out.weight.detach().double().numpy()[0][~live], atol=1e-9)  # ... kept
    assert b == pytest.approx(b_true, abs=2e-3)
    with torch.no_grad():
        np.testing.assert_allclose(calibrated_forward(net, calib, x).numpy(), y.numpy(), atol=2e-3)


def test_the_linear_baseline_reads_the_whole_window():
    """A displacement that follows the window's oldest sample (900 ms back) is a line of the window's inputs:
    the baseline fits it; a line on the current sample alone could not."""
    from smasense.features.windows import WindowSpec
    from smasense.nets.calibrate import baseline_rmse_mm
    from smasense.nets.shared import WireSplit

    rng = np.random.default_rng(0)
    x = rng.standard_normal((20_000, 2))
    d = np.r_[np.zeros(900), 0.5 * x[:-900, 0] + 1.0]
    ends = np.arange(900, 20_000)
    split = lambda e: WireSplit("w", x, d, d, e, WindowSpec(10, 100), [], 1.0)   # noqa: E731
    base = baseline_rmse_mm(split(ends[:15_000]), split(ends[15_000:]))
    assert base["linear"] < 1e-9 and base["training_mean"] > 0.4


def _curve_result(few_shot_mm: float, export_mm: float) -> dict:
    base = {"training_mean": 1.0, "linear": 0.1}
    row = {"seconds": 20.0, "calibration_excitation_rmse_mm": few_shot_mm, "compared_method_rmse_mm": 0.05,
           "random_log_rmse_mm": 0.05, "scratch_rmse_mm": 0.095, "calibration_excitation_baselines_rmse_mm": base,
           "random_log_baselines_rmse_mm": base}
    return {"compared_method": "gradient constants", "export_seconds": 20.0,
            "wires": {"w": {"curve": [row]}},
            "exports": {"w": {"test_rmse_mm": export_mm, "baselines_rmse_mm": base,
                              "verdict": {"passed": export_mm <= 0.08, "vs_linear": export_mm / 0.1}}}}


def test_every_calibrated_model_is_judged_beside_the_baselines_of_its_own_seconds():
    from omegaconf import OmegaConf

    from smasense.nets.calibrate_report import add_verdicts

    b = OmegaConf.create({"min_improvement": 0.2})
    result = _curve_result(few_shot_mm=0.05, export_mm=0.05)
    (name, msg), = add_verdicts(result, b)   # only the scratch model (0.095 of a 0.1 mm line) fails
    assert name == "calibrate_curve" and "from scratch on w (20 s): test RMSE 0.0950 mm" in msg
    v = result["wires"]["w"]["curve"][0]["verdicts"]
    assert v["calibration_excitation"]["passed"] and not v["scratch"]["passed"]
    assert v["scratch"]["vs_linear"] == pytest.approx(0.95) and v["scratch"]["judged_on"] == "test"
    failed = add_verdicts(_curve_result(few_shot_mm=0.09, export_mm=0.09), b)
    assert [n for n, _ in failed] == ["calibrate_curve", "calibrate_curve", "calibrated_export"]
    assert "calibrated export of w (20 s few-shot)" in failed[-1][1]


def test_a_calibrated_export_that_fails_its_baselines_stops_before_it_is_written(calibrated, tmp_path):
    """With a bar no model clears (99 % below its baselines) and calibrated_export required, the one-wire
    calibration stops with the verdict's message and writes no export; not required, it exports and says so."""
    from smasense.nets.baselines import FailedFitError
    from smasense.nets.calibrate import run_stage

    _, root, common = calibrated
    moved = [*common, f"paths.models={tmp_path / 'models'}"]
    import shutil
    shutil.copytree(root / "models" / "calibrate" / "shared", tmp_path / "models" / "calibrate" / "shared")
    out = tmp_path / "models" / "calibrate" / "exports" / "type2"
    with pytest.raises(FailedFitError, match=r"calibrated export of type2 \(20 s few-shot\): test RMSE .* a failed fit"):
        run_stage(_cfg(moved, "wire=type2", "seconds=20", "baselines.min_improvement=0.99",
                       "baselines.required=[calibrated_export]"))
    assert not out.exists()
    result = run_stage(_cfg(moved, "wire=type2", "seconds=20", "baselines.min_improvement=0.99",
                            "baselines.required=[]"))
    assert result["verdict"]["passed"] is False and set(result["baselines_rmse_mm"]) == {"training_mean", "linear"}
    assert (out / "calibrated.json").exists()


def test_the_stage_stops_after_its_reports_where_a_required_export_fails_and_writes_no_export(calibrated, tmp_path):
    """With a bar no model clears and calibrated_export required, the whole stage writes its reports (each
    failed export marked, not exported), writes no calibrated export, and then stops with the verdicts."""
    import shutil

    from smasense.nets.baselines import FailedFitError
    from smasense.nets.calibrate import run_stage

    _, root, common = calibrated
    models = tmp_path / "models"
    shutil.copytree(root / "models", models)
    shutil.rmtree(models / "calibrate" / "exports")
    moved = [*common, f"paths.models={models}", f"paths.reports={tmp_path / 'reports'}", "calibrate.reuse_shared=true"]
    with pytest.raises(FailedFitError, match=r"calibrated export of type1 \(20 s few-shot\).*see .*calibrate.md"):
        run_stage(_cfg(moved, "baselines.min_improvement=0.99", "baselines.required=[calibrated_export]"))
    md = (tmp_path / "reports" / "calibrate.md").read_text()
    assert "WARNING: failed fits" in md and md.count("not exported") == 2
    assert not (models / "calibrate" / "exports").exists() or not any((models / "calibrate" / "exports").rglob("*.c"))
    report = json.loads((tmp_path / "reports" / "calibrate.json").read_text())
    assert all("not_exported" in e and e["verdict"]["passed"] is False for e in report["exports"].values())


def test_few_shot_beats_the_line_only_by_the_failed_fit_bar_not_by_any_margin():
    """0.9 of the line on the same seconds is below it but not clearly: the target says NO, as the verdict does
    (review rev11c L2: it said yes at < 1 beside a FAILED FIT)."""
    from omegaconf import OmegaConf

    from smasense.nets.calibrate_report import add_verdicts, target_lines, targets

    t = OmegaConf.create({"few_shot_seconds": 60, "few_shot_max_ratio": 1.5, "zero_shot_max_pct_of_stroke": 3.0,
                          "cost_max_ratio": 1.2})

    def result(few_mm):
        row = {**_curve_row(60.0, few_mm), "random_log_baselines_rmse_mm": {"linear": 1.0, "training_mean": 2.0}}
        return {"curve_seconds": [60.0], "export_seconds": 60.0, "compared_method": "gradient constants",
                "wires": {"a": {"role": "training", "held_out": False, "reference_rmse_mm": 0.5,
                                "zero_shot_rmse_mm": 0.9, "zero_shot_pct_of_stroke": 1.0, "curve": [row]}}}

    for few_mm, beats in ((0.9, False), (0.7, True)):
        r = result(few_mm)
        add_verdicts(r, OmegaConf.create({"min_improvement": 0.2}))
        r["targets"] = targets(r, t)
        assert r["targets"]["few_shot_beats_linear"] is beats
        text = "\n".join(target_lines({**r, "embedded_cost": {"available": False, "reason": "none"}}))
        assert ("at most 0.8 of it, the failed-fit bar): " + ("yes" if beats else "NO, not on every wire")) in text
