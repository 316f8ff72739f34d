"""ONNX and C export: warnings-as-errors builds, parity, streaming, edge inputs, emulated Cortex-M7."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from smasense.config import compose_config
from smasense.export.c_build import HostModel, compile_shared
from smasense.export.c_codegen import generate_c
from smasense.export.onnx_export import NormalizedNet, export_onnx, onnx_session
from smasense.targets import M7_MAX_INSTRUCTIONS_PER_INFERENCE, M7_MAX_INSTRUCTIONS_PER_TICK
from smasense.export.stage import EDGE_INPUTS, c_stream, python_stream_reference
from smasense.features.normalization import Normalization
from smasense.features.preprocess import FeatureSettings, features_from_signals
from smasense.features.windows import gather
from smasense.logs.ingest import read_interim
from smasense.errors import SmasenseError
from smasense.nets.architectures import ArchSpec, SelfSensingNet
from smasense.nets.train import load_net
from smasense.paths import conf_dir
from smasense.profiling import cortex_m7

needs_arm = pytest.mark.skipif(not cortex_m7.toolchain_available(),
                               reason="no arm-none-eabi-gcc/newlib/unicorn: " + cortex_m7.missing_toolchain_message())


def card_for(spec: ArchSpec) -> dict:
    return {"wire": "type1", "name": spec.name, "architecture": {"inputs": list(spec.inputs)},
            "window": {"n_samples": 10, "lag_samples": 100}, "filter": {"window_samples": 64, "sigma_samples": 20.0},
            "low_current": {"threshold_mA": 2.0, "policy": "hold"}, "sample_rate_Hz": 1000.0,
            "normalization": {"names": ["R_ohm", "P_W"][:spec.n_inputs], "mean": [105.0, 0.25][:spec.n_inputs],
                              "std": [6.0, 0.18][:spec.n_inputs]}}


def random_model(name: str, seed: int = 0):
    spec = ArchSpec.from_config(OmegaConf.load(conf_dir() / "model" / f"{name}.yaml"))
    torch.manual_seed(seed)
    net = SelfSensingNet(spec).eval()
    return net, card_for(spec)


def write_c(folder, net, card) -> str:
    """Generate the model's C into ``folder``; returns its prefix."""
    prefix = f"sma_{card['name']}"
    for fname, text in generate_c(net, card, prefix).items():
        (folder / fname).write_text(text)
    return prefix


def build(tmp_path, net, card) -> HostModel:
    prefix = write_c(tmp_path, net, card)
    lib = compile_shared(tmp_path / f"{prefix}.c", tmp_path / f"{prefix}.so")  # -Wall -Wextra -Werror
    return HostModel(lib, prefix, 10, net.spec.n_inputs)


def windows(n_inputs: int, n: int = 500, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    w = np.stack([rng.normal(105, 6, (n, 10)), rng.uniform(0.0, 0.7, (n, 10))], axis=-1)
    return w[..., :n_inputs].astype(np.float32)


@pytest.mark.parametrize("name", ["nn01", "nn05", "nn08", "nn10", "nn11", "nn_ff"])
def test_c_network_matches_onnxruntime(tmp_path, name):
    net, card = random_model(name)
    host = build(tmp_path, net, card)
    norm = Normalization.from_dict(card["normalization"])
    onnx_path = export_onnx(net, norm, 10, tmp_path / "m.onnx")
    x = windows(net.spec.n_inputs)
    ort_out = onnx_session(onnx_path).run(None, {"window": x})[0]
    np.testing.assert_allclose(host.net(x), ort_out, atol=1e-4)


R_ERROR_OHM = 0.14  # an error in the C's R = v/i that the streaming parity check must see


def test_streaming_matches_the_python_pipeline_on_a_raw_log(tmp_path, smoke_models):
    """A trained NN10 (an untrained one barely responds to R): the C stream equals the Python pipeline within
    the export tolerance, and that tolerance is far below what a 0.14 ohm error in R would change."""
    root, _ = smoke_models
    net, card = load_net(root / "models" / "type1" / "nn10")
    host = build(tmp_path, net, card)
    table, _ = read_interim(root / "data" / "interim" / "type1" / "type1_test.parquet")
    v, i, seg = (table.column(c).to_numpy() for c in ("v_V", "i_mA", "segment"))
    settings = FeatureSettings.from_config(compose_config("preprocess").features)
    wrapped = NormalizedNet(net, Normalization.from_dict(card["normalization"])).eval()
    tolerance_mm = compose_config("export").export.tolerance_mm.c_stream_vs_python
    ends, ref = python_stream_reference(v, i, seg, settings, wrapped, ["R_ohm", "P_W"])
    feats = features_from_signals(v, i, seg, settings)
    shifted = np.stack([feats["R_ohm"] + R_ERROR_OHM, feats["P_W"]], axis=1)
    with torch.inference_mode():
        ref_shifted = wrapped(torch.from_numpy(gather(shifted, ends, settings.window).astype(np.float32))).numpy()
    assert np.max(np.abs(ref_shifted - ref)) > 2 * tolerance_mm  # the check below can see such an error
    out, ready = c_stream(host, v, i, seg)
    assert len(ends) > 1000 and ready[ends].all() and not ready[:ends[0] - 1].any()
    np.testing.assert_allclose(out[ends], ref, atol=tolerance_mm)


def test_streaming_respects_the_low_current_hold_and_gaps(tmp_path):
    net, card = random_model("nn10")
    host = build(tmp_path, net, card)
    n = 3000
    v = np.full(n, 5.0)
    i = np.full(n, 50.0)
    i[2000:2100] = 0.0  # R held at 100 ohm while the current is off
    v[2000:2100] = 0.0
    settings = FeatureSettings.from_config(compose_config("preprocess").features)
    wrapped = NormalizedNet(net, Normalization.from_dict(card["normalization"])).eval()
    seg = np.zeros(n, dtype=np.int32)
    ends, ref = python_stream_reference(v, i, seg, settings, wrapped, ["R_ohm", "P_W"])
    out, _ = c_stream(host, v, i, seg)
    np.testing.assert_allclose(out[ends], ref, atol=1e-3)


@pytest.mark.parametrize("case", list(EDGE_INPUTS))
def test_edge_inputs_never_give_nan_or_inf(tmp_path, case):
    net, card = random_model("nn10")
    host = build(tmp_path, net, card)
    host.stream(np.full(1500, 5.0), np.full(1500, 50.0))
    v, i = EDGE_INPUTS[case]
    out, ready = host.stream(np.full(1500, v), np.full(1500, i))
    assert np.all(np.isfinite(out)) and ready.all()
    assert np.isfinite(host.net(np.full((1, 10, 2), np.nan, np.float32))).all()
    assert np.isfinite(host.net(np.full((1, 10, 2), 1e30, np.float32))).all()


def test_a_weight_that_is_not_finite_is_an_error_not_a_zero_in_the_c():
    import torch

    net, card = random_model("nn10")
    with torch.no_grad():
        next(net.parameters()).view(-1)[3] = float("nan")   # a diverged training
    with pytest.raises(SmasenseError, match="constants are not finite"):
        generate_c(net, card, "sma_nn10")


def test_generated_c_has_no_dynamic_memory_or_libraries(tmp_path):
    net, card = random_model("nn11")
    files = generate_c(net, card, "sma_nn11")
    source = files["sma_nn11.c"]
    for banned in ("malloc", "free(", "#include <", "static float", "static int "):
        assert banned not in source, banned  # no heap, no libc/libm, no mutable globals
    assert "static const float h1_Wt" in source


@needs_arm
def test_cortex_m7_instruction_counts_beat_emx_and_meet_targets(tmp_path):
    net, card = random_model("nn10")
    prefix = write_c(tmp_path, net, card)
    norm = Normalization.from_dict(card["normalization"])
    onnx_path = export_onnx(net, norm, 10, tmp_path / "m.onnx")
    w = windows(2, 1)[0]
    v = np.full(1200, 5.0)
    i = np.full(1200, 50.0)
    ours = cortex_m7.profile_generated(tmp_path, prefix, w, v, i, tmp_path)
    emx = cortex_m7.profile_emx(onnx_path, w[None], tmp_path)
    with torch.inference_mode():
        expected = NormalizedNet(net, norm)(torch.from_numpy(w[None])).item()
    assert ours["net_output_mm"] == pytest.approx(expected, abs=1e-4)  # the M7 computes the same number
    assert emx["net_output_mm"] == pytest.approx(expected, abs=1e-4)
    assert ours["instructions_per_inference"] <= M7_MAX_INSTRUCTIONS_PER_INFERENCE < emx["instructions_per_inference"]
    # a steady-state tick runs the front end and one inference: more than the inference alone (a count of 0
    # is the emulator's cached translation skipping the counting hook)
    assert ours["instructions_per_inference"] < ours["instructions_per_tick"] <= M7_MAX_INSTRUCTIONS_PER_TICK
    for profile in (ours, emx):  # an estimated bracket, above the dual-issue floor and ordered
        cycles = profile["cycles_per_inference"]
        assert profile["instructions_per_inference"] / 2 <= cycles["low"] <= cycles["high"]


@needs_arm
def test_the_rational_sigmoid_costs_fewer_instructions_and_cycles_than_the_exp_one(tmp_path):
    net, card = random_model("nn10")
    w = windows(2, 1)[0]
    profiles = {}
    for form in ("expf", "rational"):
        folder = tmp_path / form
        folder.mkdir()
        for fname, text in generate_c(net, card, "sma_nn10", sigmoid=form).items():
            (folder / fname).write_text(text)
        profiles[form] = cortex_m7.profile_generated(folder, "sma_nn10", w, np.full(1200, 5.0), np.full(1200, 50.0),
                                                     folder)
    old, new = profiles["expf"], profiles["rational"]
    assert new["net_output_mm"] == pytest.approx(old["net_output_mm"], abs=1e-5)
    assert new["instructions_per_inference"] < 0.85 * old["instructions_per_inference"]
    assert new["cycles_per_inference"]["high"] < old["cycles_per_inference"]["low"]


@needs_arm
def test_streaming_tick_cost_does_not_depend_on_the_data(tmp_path):
    net, card = random_model("nn10")
    prefix = write_c(tmp_path, net, card)
    w = windows(2, 1)[0]
    counts = []
    for v_last, i_last in ((5.0, 50.0), (0.0, 0.0), (float("nan"), 50.0), (1e30, -1e30)):
        v, i = np.full(1200, 5.0), np.full(1200, 50.0)
        v[-1], i[-1] = v_last, i_last
        counts.append(cortex_m7.profile_generated(tmp_path, prefix, w, v, i, tmp_path)["instructions_per_tick"])
    assert max(counts) - min(counts) <= 40, counts  # a few branches differ, no loop does


def test_export_stage_on_trained_models(smoke_models):
    from smasense.export.stage import run_stage

    root, common = smoke_models
    # the calibrate stage's shared model has a model card too: it is no wire's model (it was exported as wire
    # "calibrate" when the export stage ran after calibrate)
    stray = root / "models" / "calibrate" / "not_a_wire_model"
    stray.mkdir(parents=True, exist_ok=True)
    (stray / "model_card.json").write_text(json.dumps({"model": "nn10"}))
    result = run_stage(compose_config("export", [*common, "export.mcu.enabled=false"]))
    names = sorted(r["model"] for r in result["export"]["models"])
    assert names == ["nn01", "nn10"]
    for r in result["export"]["models"]:
        assert all(r["checks"].values()), r
        assert (root / "models" / "exports" / "type1" / r["model"] / "model.onnx").exists()
        assert (root / "models" / "exports" / "type1" / r["model"] / "c" / f"sma_{r['model']}.h").exists()
    mcu = json.loads((root / "reports" / "mcu_profile.json").read_text())
    assert mcu["available"] is False and "disabled" in mcu["reason"]


def test_only_a_model_that_passed_its_checks_becomes_a_registered_champion(smoke_models):
    import mlflow

    from smasense.export.stage import CHAMPION_ALIAS, run_stage

    _, common = smoke_models
    tracked = [o for o in common if not o.startswith("tracking.enabled")] + [
        "tracking.enabled=true", "export.models=[nn10]", "export.mcu.enabled=false"]
    client = mlflow.MlflowClient()  # the test's own store (conftest)
    name = "smasense-type1-nn10"
    with pytest.raises(SmasenseError, match="export checks failed"):  # no tolerance can be met
        run_stage(compose_config("export", [*tracked, "export.tolerance_mm.c_net_vs_onnxruntime=-1.0"]))
    assert client.search_model_versions(f"name='{name}'") == []
    result = run_stage(compose_config("export", tracked))
    registered = result["export"]["models"][0]["registered_model"]
    assert registered == {"name": name, "version": 1, "alias": CHAMPION_ALIAS}
    assert int(client.get_model_version_by_alias(name, CHAMPION_ALIAS).version) == 1


def test_a_wire_without_a_test_run_is_a_clear_error(tmp_path, smoke_models):
    from smasense.export.stage import export_model

    root, common = smoke_models
    interim = tmp_path / "interim"
    interim.mkdir()
    for run in (root / "data" / "interim" / "type1").glob("*.parquet"):
        if read_interim(run)[1]["split"] != "test":
            (interim / run.name).write_bytes(run.read_bytes())
    cfg = compose_config("export", common)
    with pytest.raises(SmasenseError, match=f"{interim}: no test run"):
        export_model(root / "models" / "type1" / "nn01", tmp_path / "out", root / "data" / "processed" / "type1",
                     interim, cfg)


def test_the_export_judges_the_trained_onnx_against_the_saved_weights(tmp_path, smoke_models):
    """The stage reuses the graph the training exported: one that no longer matches the weights fails parity,
    and a model directory without one is a clear error."""
    import shutil

    from smasense.export.stage import export_model

    root, common = smoke_models
    cfg = compose_config("export", common)
    model_dir = tmp_path / "nn10"
    shutil.copytree(root / "models" / "type1" / "nn10", model_dir)
    weights = torch.load(model_dir / "model.pt")
    torch.save({k: v + 0.05 for k, v in weights.items()}, model_dir / "model.pt")  # retrained, graph stale
    data = (root / "data" / "processed" / "type1", root / "data" / "interim" / "type1")
    with pytest.raises(SmasenseError, match="'onnx_parity': False"):
        export_model(model_dir, tmp_path / "out", *data, cfg)
    (model_dir / "model.onnx").unlink()
    with pytest.raises(SmasenseError, match="no model.onnx beside the weights"):
        export_model(model_dir, tmp_path / "out2", *data, cfg)
