"""The crosswire stage on smoke data: per-wire NN10, transfer matrix, few-shot calibration, each beside the
training-mean constant and the linear least-squares baseline."""

from __future__ import annotations

import json
import re

import numpy as np
import pyarrow.parquet as pq
import pytest
from omegaconf import OmegaConf

from smasense.config import compose_config
from smasense.errors import SmasenseError
from smasense.nets.baselines import FailedFitError
from smasense.nets.crosswire import few_shot_slice, run_stage, slice_start

STAGE = ["profile=smoke", "crosswire.wires=[type1,type2]", "crosswire.few_shot_seconds=20"]


def test_few_shot_slice_is_the_first_seconds_with_its_own_normalization(smoke_data):
    root, _ = smoke_data
    ds, norm, start_s = few_shot_slice(root / "data" / "processed" / "type2", 20.0, ("R_ohm", "P_W"), "first")
    assert start_s == 0 and ds.ends.max() < 20_000 and len(ds) > 10_000
    assert ds.ends.min() >= 900  # every window lies inside the 20 s
    np.testing.assert_allclose(ds.features.numpy().mean(axis=0), 0.0, atol=1e-3)  # normalized on the slice


def test_most_motion_slice_is_where_the_displacement_spreads_widest():
    d = np.zeros(10_000)
    d[6_000:7_000] = np.sin(np.linspace(0, 20, 1000))  # the only motion
    assert 5_000 <= slice_start(d, 2_000, "most_motion", step=100) <= 6_000
    assert slice_start(d, 2_000, "first", step=100) == 0


def test_spread_slice_is_even_pieces_with_no_window_across_their_joins(smoke_data):
    """*spread*: SPREAD_PIECES equal pieces from the log's start to its end, and only windows wholly inside one
    piece (a window across a join would mix two moments of the log)."""
    from smasense.features.preprocess import load_spec
    from smasense.nets.crosswire import SPREAD_PIECES, slice_pieces

    root, _ = smoke_data
    processed = root / "data" / "processed" / "type2"
    table = pq.read_table(processed / "train.parquet")
    pieces = slice_pieces(table, 20_000, "spread", 1000, ("R_ohm", "P_W"))
    assert len(pieces) == SPREAD_PIECES and pieces[0][0] == 0
    assert pieces[-1][0] + pieces[-1][1] > table.num_rows - 1000  # reaches the log's end
    ds, norm, start_s = few_shot_slice(processed, 20.0, ("R_ohm", "P_W"), "spread")
    spec = load_spec(processed)
    span = (spec["window"]["n_samples"] - 1) * spec["window"]["lag_samples"]
    length = 20_000 // SPREAD_PIECES
    ends = ds.ends.numpy()
    assert start_s == 0 and np.all(ends % length >= span) and len(np.unique(ends // length)) == SPREAD_PIECES
    np.testing.assert_allclose(ds.features.numpy().mean(axis=0), 0.0, atol=1e-3)  # normalized on the pieces


def test_coverage_slice_is_where_the_log_s_states_are_visited():
    """*coverage* takes the stretch that sweeps through the states the log spends its time in; *most_motion* the
    wider-spread one that only jumps between the two ends of the stroke."""
    rng = np.random.default_rng(0)
    d = np.zeros(12_000)
    d[1_000:3_000] = np.linspace(0.0, 1.0, 2_000)          # one slow sweep through every state
    d[3_000:9_000] = rng.uniform(0.2, 0.8, 6_000)          # where the log spends its time
    d[10_000:12_000] = np.tile(np.r_[np.zeros(100), np.ones(100)], 10)  # full strokes only
    r = 1.0 - d + 0.01 * rng.standard_normal(len(d))
    assert slice_start(d, 2_000, "most_motion", step=1000) == 10_000
    assert slice_start(d, 2_000, "coverage", step=1000, inputs=r[:, None]) in (1_000, 2_000)


def test_covering_pieces_add_the_most_unseen_states_without_overlap():
    """*covering*: greedily, each piece the one adding the most of the log's not yet visited states: the
    sweeps through the low and the high half, not a second copy of either; pieces never overlap."""
    from smasense.nets.crosswire import covering_pieces

    d = np.full(20_000, 0.5)
    d[2_000:4_000] = np.linspace(0.0, 0.5, 2_000)   # the low half, once
    d[4_000:6_000] = np.linspace(0.0, 0.5, 2_000)   # the low half again
    d[12_000:14_000] = np.linspace(0.5, 1.0, 2_000)  # the high half
    pieces = covering_pieces(d[:, None], 2_000, 2, 1_000)
    assert [s for s, _ in pieces] in ([2_000, 12_000], [4_000, 12_000]) and all(k == 2_000 for _, k in pieces)
    starts = [s for s, _ in covering_pieces(d[:, None], 2_000, 5, 1_000)]
    assert all(b - a >= 2_000 for a, b in zip(starts, starts[1:]))


def test_a_fresh_network_starts_alive_at_the_training_mean():
    """A fresh NN10 whose random output weights put its ReLU output below 0 on every window (no gradient: it
    never learns) starts, after start_alive, at the training mean and positive on the windows."""
    import torch

    from smasense.features.dataset import WindowDataset
    from smasense.features.windows import WindowSpec
    from smasense.nets.architectures import ArchSpec, SelfSensingNet
    from smasense.nets.crosswire import start_alive

    rng = np.random.default_rng(0)
    x = rng.standard_normal((5_000, 2)).astype(np.float32)
    y = np.abs(0.2 + 0.1 * x[:, 0]).astype(np.float32)
    ds = WindowDataset(x, y, np.arange(900, 5_000), WindowSpec(10, 100))
    torch.manual_seed(0)
    net = SelfSensingNet(ArchSpec(name="nn10", inputs=("R_ohm", "P_W"), h1_units=16, h1_kind="recurrent",
                                  h2_units=8, h2_kind="simple", window_samples=10), output_bias_mm=0.2)
    with torch.no_grad():
        net.out.weight.fill_(-1.0)  # the output's random offset, at its worst
        xb, _ = ds[torch.arange(len(ds))]
        assert float(net(xb).max()) == 0.0  # dead
        start_alive(net, ds)
        out = net(xb)
    assert float((out > 0).float().mean()) > 0.3
    assert float(out.mean()) == pytest.approx(float(y[900:].mean()), abs=0.05)


def test_a_scratch_few_shot_fit_starts_alive_and_a_fine_tuned_one_from_the_source(smoke_models, monkeypatch,
                                                                                  tmp_path):
    """few_shot_fit hands training a from-scratch network whose output (before its ReLU) starts at the slice's
    mean (start_alive), a fine-tuned one with the source's weights untouched."""
    import torch

    from smasense.nets import crosswire
    from smasense.nets.train import load_net

    root, common = smoke_models
    source_dir = root / "models" / "type1" / "nn10"
    cfg = OmegaConf.create(crosswire.few_shot_config(compose_config("crosswire", [*common, *STAGE]).crosswire,
                                                     [*common, *STAGE]))
    started = {}

    def no_training(module, train_ds, val_ds, t, out_dir):  # what training would start from
        x, y = train_ds[torch.arange(len(train_ds))]
        with torch.no_grad():
            started[len(started)] = (float(module.net.out(module.net.hidden(x)).mean()), float(y.mean()),
                                     {k: v.clone() for k, v in module.net.state_dict().items()})
        return None

    monkeypatch.setattr(crosswire, "fit", no_training)
    for init in (False, True):
        crosswire.few_shot_fit(cfg, source_dir, root / "data" / "processed" / "type2", tmp_path / str(init), init)
    (scratch_out, scratch_mean, _), (_, _, fine_tuned_weights) = started[0], started[1]
    assert scratch_out == pytest.approx(scratch_mean, abs=1e-4)
    source = load_net(source_dir)[0].state_dict()
    assert all(torch.equal(fine_tuned_weights[k], source[k]) for k in source)


def test_few_shot_fits_stop_by_the_per_wire_trainings_rules_with_their_own_batches():
    """The few-shot fits run on the per-wire training's stopping rules (its lr schedule, epoch cap and patience
    at profile full) and only their own batch and rate: nothing there can drift apart from them."""
    from smasense.nets.crosswire import few_shot_config

    cfg = compose_config("crosswire", ["profile=full"])
    train = compose_config("train", ["profile=full", "wire=type1"]).train
    fs = few_shot_config(cfg.crosswire, ["profile=full"])["train"]
    for key in ("lr_schedule", "max_epochs", "patience"):
        assert fs[key] == OmegaConf.to_container(train, resolve=True)[key], key
    assert (fs["batch_size"], fs["windows_per_epoch"]) == (256, 20000)


def _window_targets_mm(root, wire, split):
    t = pq.read_table(root / "data" / "processed" / wire / f"{split}.parquet", columns=["d_mm", "window_end"])
    return t.column("d_mm").to_numpy()[t.column("window_end").to_numpy(zero_copy_only=False)]


def _constant_baseline_test_rmse(root, wire, train_mm=None):
    """Independently of the stage: RMSE on the test windows of the mean displacement of the training windows
    (``train_mm``: those targets, e.g. a few-shot slice's; default: the whole training split's)."""
    train_mm = _window_targets_mm(root, wire, "train") if train_mm is None else train_mm
    return float(np.sqrt(np.mean((_window_targets_mm(root, wire, "test") - train_mm.mean()) ** 2)))


@pytest.fixture(scope="module")
def crosswire_result(smoke_models):
    root, common = smoke_models
    # smoke-trained networks are too short-trained to beat the baselines: report, do not stop, here
    result = run_stage(compose_config("crosswire", [*common, *STAGE, "baselines.required=[]"]))
    return root, common, result


def test_crosswire_stage(crosswire_result):
    root, _, result = crosswire_result
    assert set(result["transfer_rmse_mm"]) == {"type1", "type2"}
    assert all(np.isfinite(v) for row in result["transfer_rmse_mm"].values() for v in row.values())
    assert (root / "models" / "type2" / "nn10" / "model_card.json").exists()  # trained for the new wire
    fs = result["few_shot"]["targets"]["type2"]
    assert fs["scratch"]["train_windows"] == fs["fine_tuned"]["train_windows"]
    on_disk = json.loads((root / "reports" / "crosswire.json").read_text())
    assert on_disk["transfer_rmse_mm"]["type1"]["type1"] == result["transfer_rmse_mm"]["type1"]["type1"]
    # the diagonal equals the model's own test RMSE from its card
    card = json.loads((root / "models" / "type2" / "nn10" / "model_card.json").read_text())
    assert abs(result["transfer_rmse_mm"]["type2"]["type2"] - card["metrics"]["test_rmse_mm"]) < 1e-6
    md = (root / "reports" / "crosswire.md").read_text()
    assert "| type2 |" in md and "Few-shot calibration: 20 s" in md


def test_every_model_is_scored_beside_real_baselines(crosswire_result):
    root, _, result = crosswire_result
    for wire in ("type1", "type2"):
        m = result["per_wire"][wire]
        base = m["baselines_rmse_mm"]
        assert base["constant"]["test"] == pytest.approx(_constant_baseline_test_rmse(root, wire), rel=1e-6)
        assert base["linear"]["train"] < base["constant"]["train"]  # least squares on its own training data
        v = m["verdict"]
        assert v["vs_linear"] == pytest.approx(m["val_rmse_mm"] / base["linear"]["val"])
        assert v["passed"] == (m["val_rmse_mm"] <= 0.8 * min(base["constant"]["val"], base["linear"]["val"]))
        assert (not v["passed"]) == any(msg.startswith(f"nn10 on {wire}:") for msg in result["failed_fits"])
    fs = result["few_shot"]["targets"]["type2"]
    assert {"constant", "linear"} == set(fs["baselines_rmse_mm"])
    # the few-shot baselines learn from the same few seconds as the few-shot models, not the whole training split
    cfg = compose_config("crosswire", STAGE)
    inputs = tuple(json.loads((root / "models" / "type1" / "nn10" / "model_card.json").read_text())
                   ["architecture"]["inputs"])  # the source model's, as the few-shot fits
    slice_ds, _, _ = few_shot_slice(root / "data" / "processed" / "type2", 20.0, inputs,
                                    str(cfg.crosswire.few_shot_slice))
    slice_mm = slice_ds.target.numpy()[slice_ds.ends.numpy()]
    assert len(slice_mm) == fs["scratch"]["train_windows"]
    assert fs["baselines_rmse_mm"]["constant"]["test"] == pytest.approx(
        _constant_baseline_test_rmse(root, "type2", slice_mm), rel=1e-6)
    full_base = result["per_wire"]["type2"]["baselines_rmse_mm"]
    assert fs["baselines_rmse_mm"]["linear"]["test"] != pytest.approx(full_base["linear"]["test"], rel=1e-3)
    for kind in ("fine_tuned", "scratch"):
        assert fs[kind]["test_rmse_vs_full_data"] == pytest.approx(
            fs[kind]["test_rmse_mm"] / result["per_wire"]["type2"]["test_rmse_mm"])
    findings = result["transfer_findings"]
    assert set(findings) == {"type1", "type2"} and "type1" not in findings["type1"]
    for i, row in findings.items():
        for j, lost_to in row.items():
            const = result["per_wire"][j]["baselines_rmse_mm"]["constant"]["test"]
            assert ("constant" in lost_to) == (result["transfer_rmse_mm"][i][j] >= const)
            linear = result["per_wire"][j]["baselines_rmse_mm"]["linear"]["test"]
            assert ("linear" in lost_to) == (result["transfer_rmse_mm"][i][j] >= linear)
    md = (root / "reports" / "crosswire.md").read_text()
    assert "linear val / test [mm]" in md and "baseline of the column's wire" in md
    assert md.count("**FAILED FIT**") == sum(not r["verdict"]["passed"] for r in result["per_wire"].values()) + \
        sum(not fs[k]["verdict"]["passed"] for k in ("fine_tuned", "scratch"))
    if result["failed_fits"]:
        assert "WARNING: failed fits" in md


def test_a_transfer_that_loses_to_either_baseline_is_a_finding():
    """Worse than the target wire's linear fit but better than its constant: a "> linear" finding; worse than
    both: both; better than both: none."""
    from smasense.nets.crosswire import transfer_findings

    base = {"baselines_rmse_mm": {"constant": {"test": 0.9}, "linear": {"test": 0.4}}}
    result = {"transfer_rmse_mm": {"a": {"a": 0.1, "b": 0.5}, "b": {"a": 1.0, "b": 0.1}, "c": {"a": 0.3}},
              "per_wire": {"a": base, "b": base}}
    assert transfer_findings(result) == {"a": {"b": ["linear"]}, "b": {"a": ["constant", "linear"]}, "c": {"a": []}}


def test_a_dead_model_stops_the_stage(crosswire_result):
    """NN10 of type 2 dead (its saved weights output 0 everywhere; its card honest about it): a failed fit, and
    an error (NN10 is exported and used by the closed loop), with the reports written first. A dead few-shot
    model (its saved checkpoint) is a failed fit in the report."""
    import shutil

    from dead_nets import make_dead

    root, common, _ = crosswire_result
    model_dir = root / "models" / "type2" / "nn10"
    backup = root / "backup_type2_nn10"
    shutil.copytree(model_dir, backup)
    try:
        make_dead(model_dir, root / "data" / "processed" / "type2")
        with pytest.raises(FailedFitError, match=r"nn10 on type2: val RMSE .* a failed fit"):
            run_stage(compose_config("crosswire", [*common, *STAGE, "crosswire.reuse_trained=[type1,type2]",
                                                   "baselines.required=[nn10]", "baselines.min_improvement=0.0"]))
        md = (root / "reports" / "crosswire.md").read_text()
        assert "WARNING: failed fits" in md and "nn10 on type2" in md
    finally:
        shutil.rmtree(model_dir)
        shutil.move(backup, model_dir)


def test_few_shot_verdicts_judge_the_saved_checkpoints(crosswire_result, tmp_path):
    """The few-shot models are judged on their saved checkpoints: a constant checkpoint (5 mm everywhere, beyond
    the wire's stroke) fails its verdict, the training run's figure honest about it; a figure the checkpoint does
    not give is an error."""
    import shutil

    from dead_nets import make_dead_few_shot, window_targets
    from smasense.nets.crosswire import FEW_SHOT_KINDS, add_few_shot_baselines
    from smasense.nets.train import load_net

    root, common, result = crosswire_result
    cfg = compose_config("crosswire", [*common, *STAGE])
    processed = root / "data" / "processed" / "type2"
    dirs = {k: tmp_path / k for k in FEW_SHOT_KINDS}
    for k in FEW_SHOT_KINDS:
        shutil.copytree(root / "models" / "type2" / f"nn10_few_shot_{k}", dirs[k])
    source_card = load_net(root / "models" / "type1" / "nn10")[1]
    saved = result["few_shot"]["targets"]["type2"]

    def runs(**val_rmse_mm):
        return {k: {"val_rmse_mm": val_rmse_mm.get(k, saved[k]["val_rmse_mm"]), "test_rmse_mm": 1.0}
                for k in FEW_SHOT_KINDS}

    make_dead_few_shot(dirs["scratch"] / "best.ckpt", output_mm=5.0)
    dead = runs(scratch=float(np.sqrt(np.mean((window_targets(processed, "val") - 5.0) ** 2))))
    add_few_shot_baselines(dead, processed, 20.0, "most_motion", source_card, {"test_rmse_mm": 1.0}, cfg.baselines,
                           dirs)
    assert not dead["scratch"]["verdict"]["passed"] and dead["scratch"]["verdict"]["vs_constant"] > 1.0
    with pytest.raises(SmasenseError, match=r"nn10_few_shot_fine_tuned|fine_tuned: its saved weights give"):
        add_few_shot_baselines(runs(fine_tuned=1.0e-6), processed, 20.0, "most_motion", source_card,
                               {"test_rmse_mm": 1.0}, cfg.baselines, dirs)


def test_the_verdict_judges_the_saved_weights_not_the_card(crosswire_result):
    """A card claiming a validation RMSE its weights do not give stops the stage (before any few-shot work)."""
    root, common, _ = crosswire_result
    card_path = root / "models" / "type2" / "nn10" / "model_card.json"
    original = card_path.read_text()
    card = json.loads(original)
    card["metrics"]["val_rmse_mm"] = 1.0e-6
    card_path.write_text(json.dumps(card))
    try:
        with pytest.raises(SmasenseError, match=r"nn10: its saved weights give a val RMSE of .* its card says "
                                                r"0.000001 mm"):
            run_stage(compose_config("crosswire", [*common, *STAGE, "crosswire.reuse_trained=[type1,type2]",
                                                   "baselines.required=[]"]))
    finally:
        card_path.write_text(original)


@pytest.mark.parametrize("override, message", [
    ("crosswire.few_shot_source=type3", "crosswire.few_shot_source 'type3' is not one of crosswire.wires (type1, type2)"),
    ("baselines.judge_split=train", "baselines.judge_split must be one of val, test, got 'train'"),
])
def test_bad_names_stop_the_stage_before_any_work(smoke_data, tmp_path, override, message):
    _, common = smoke_data
    with pytest.raises(SmasenseError, match=re.escape(message)):
        run_stage(compose_config("crosswire", [*common, *STAGE, f"paths.models={tmp_path / 'models'}", override]))
    assert not (tmp_path / "models").exists()  # nothing trained


def test_a_transfer_whose_output_is_dead_on_the_other_wire_is_marked(crosswire_result):
    """judged.zero_output_share tells a network whose ReLU output is 0 on every window (an output bias far below
    zero) from a live one; the transfer matrix marks a transfer dead on the column wire."""
    import copy

    import torch

    from smasense.features.normalization import Normalization
    from smasense.nets import judged
    from smasense.nets.crosswire import markdown
    from smasense.nets.train import load_net

    root, _, result = crosswire_result
    net, card = load_net(root / "models" / "type1" / "nn10")
    norm, inputs = Normalization.from_dict(card["normalization"]), tuple(card["architecture"]["inputs"])
    processed = root / "data" / "processed" / "type2"
    shares = result["transfer_zero_output_share"]
    assert set(shares) == {"type1", "type2"} and set(shares["type1"]) == {"type2"}
    assert shares["type1"]["type2"] == judged.zero_output_share(net, processed, "test", inputs, norm)
    with torch.no_grad():
        net.out.bias.fill_(-1e3)
    assert judged.zero_output_share(net, processed, "test", inputs, norm) == 1.0
    def marked(r):
        return markdown(r).count("% of windows)")

    dead = copy.deepcopy(result)
    for share in (1.0, 0.5):
        dead["transfer_zero_output_share"]["type1"]["type2"] = share
        expected = sum(v >= 0.99 for row in dead["transfer_zero_output_share"].values() for v in row.values())
        assert marked(dead) == expected
    assert marked(dict(dead, transfer_zero_output_share={"type1": {"type2": 1.0}, "type2": {"type1": 0.0}})) == 1
