"""Layers and architectures of Table 1: the recurrent cell's gradients, shapes, cost counts, ONNX parity."""

from __future__ import annotations

import functools

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from smasense.errors import ConfigError
from smasense.export.onnx_export import NormalizedNet, export_onnx, onnx_session
from smasense.features.normalization import Normalization
from smasense.nets.architectures import ArchSpec, SelfSensingNet, cost, count_parameters
from smasense.nets.layers import Elman
from smasense.paths import conf_dir

MODELS = sorted(p.stem for p in (conf_dir() / "model").glob("*.yaml"))


def arch(name):
    return ArchSpec.from_config(OmegaConf.load(conf_dir() / "model" / f"{name}.yaml"))


def test_table1_is_complete():
    assert MODELS == [f"nn{k:02d}" for k in range(1, 12)] + ["nn_ff"]


@pytest.mark.parametrize("activation", ["sigmoid", "relu"])
def test_elman_gradients_match_finite_differences(activation):
    torch.manual_seed(0)
    cell = Elman(2, 5, activation).double()
    x = torch.randn(3, 10, 2, dtype=torch.double, requires_grad=True)
    if activation == "relu":  # keep away from the kink, where finite differences are meaningless
        with torch.no_grad():
            cell.input.bias.fill_(2.0)
    params = tuple(cell.parameters())
    assert torch.autograd.gradcheck(lambda x, *p: torch.func.functional_call(
        cell, dict(zip([n for n, _ in cell.named_parameters()], p)), (x,)), (x, *params), eps=1e-6, atol=1e-5)


def test_elman_is_the_written_recurrence():
    torch.manual_seed(1)
    cell = Elman(2, 4, "sigmoid")
    x = torch.randn(1, 10, 2)
    W, b, U = cell.input.weight, cell.input.bias, cell.recurrent.weight
    h = torch.zeros(4)
    for t in range(10):
        h = torch.sigmoid(W @ x[0, t] + U @ h + b)
    torch.testing.assert_close(cell(x)[0, -1], h)


@pytest.mark.parametrize("name", MODELS)
def test_shapes_parameters_and_cost(name):
    spec = arch(name)
    net = SelfSensingNet(spec)
    y = net(torch.randn(7, 10, spec.n_inputs))
    assert y.shape == (7,) and torch.all(y >= 0)
    assert count_parameters(net) == cost(spec)["parameters"]


def test_simple_networks_see_only_the_current_sample_and_recurrent_ones_the_window():
    torch.manual_seed(0)
    x = torch.randn(4, 10, 2)
    y = x.clone()
    y[:, :-1] += 1.0  # change the history, not the present sample
    simple, recurrent = SelfSensingNet(arch("nn08")), SelfSensingNet(arch("nn10"))
    torch.testing.assert_close(simple(x), simple(y))
    assert not torch.allclose(recurrent(x), recurrent(y))


def test_nn10_cost_by_hand():
    # H1: 10 steps x 2 inputs x 16 + 9 steps x 16 x 16 recurrent; H2: 16 x 8; output 8
    assert cost(arch("nn10"))["macs"] == 10 * 2 * 16 + 9 * 16 * 16 + 16 * 8 + 8
    assert cost(arch("nn10"))["parameters"] == (2 * 16 + 16 * 16 + 16) + (16 * 8 + 8) + (8 + 1)


def test_bad_architecture_configs():
    with pytest.raises(ConfigError, match="h1.kind must be one of"):
        ArchSpec.from_config(OmegaConf.create({"name": "x", "inputs": ["R_ohm"], "h1": {"units": 4, "kind": "lstm"}}))
    with pytest.raises(ConfigError, match="recurrent H2 needs a recurrent H1"):
        ArchSpec.from_config(OmegaConf.create({"name": "x", "inputs": ["R_ohm"], "h1": {"units": 4, "kind": "simple"},
                                               "h2": {"units": 2, "kind": "recurrent"}}))


@pytest.mark.parametrize("name", ["nn05", "nn11", "nn_ff"])
def test_onnx_export_matches_torch_with_normalization_inside(tmp_path, name):
    spec = arch(name)
    torch.manual_seed(0)
    net = SelfSensingNet(spec).eval()
    norm = Normalization(("R_ohm", "P_W")[:spec.n_inputs], (105.0, 0.25)[:spec.n_inputs], (6.0, 0.18)[:spec.n_inputs])
    path = export_onnx(net, norm, 10, tmp_path / "m.onnx")
    rng = np.random.default_rng(0)
    x = np.stack([rng.normal(105, 6, (33, 10)), rng.uniform(0, 0.7, (33, 10))], axis=-1)[..., :spec.n_inputs]
    x = x.astype(np.float32)
    ort_out = onnx_session(path).run(None, {"window": x})[0]
    with torch.no_grad():
        torch_out = NormalizedNet(net, norm)(torch.from_numpy(x)).numpy()
    assert ort_out.shape == (33,)
    np.testing.assert_allclose(ort_out, torch_out, atol=1e-5)


def test_elman_last_state_alone_is_the_sequence_s_last():
    torch.manual_seed(2)
    cell = Elman(2, 4, "sigmoid")
    x = torch.randn(3, 10, 2)
    torch.testing.assert_close(cell(x, sequence=False), cell(x)[:, -1])


# --- the training loop (nets/train.fit) -------------------------------------------------------------------------

@pytest.fixture(autouse=True)
def one_thread():
    """As each sweep job trains (train.num_threads: 1); more threads only spin on the shared cores."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def synthetic_windows(n: int = 2000, seed: int = 0):
    """A learnable toy wire: displacement a smooth function of the present and past R and P."""
    from smasense.features.dataset import WindowDataset
    from smasense.features.windows import WindowSpec

    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.normal(0, 0.05, (n, 2)), axis=0).astype(np.float32)
    x = (x - x.mean(0)) / x.std(0)
    d_mm = (2.0 + np.tanh(x[:, 0]) + 0.5 * np.roll(x[:, 1], 20)).astype(np.float32)
    spec = WindowSpec(10, 5)
    return WindowDataset(x, d_mm, np.arange(spec.span_samples + 20, n), spec)


@functools.cache
def smoke_train_config():
    from smasense.config import compose_config

    return compose_config("train", ["profile=smoke", "tracking.enabled=false"]).train


def train_config(**over):
    small = {"windows_per_epoch": 512, "batch_size": 64, "max_epochs": 4, "patience": 2, "val_stride": 3,
             "optimizer": {"kind": "adam", "by_h1_kind": None}}  # Adam for every network unless a test says
    return OmegaConf.merge(smoke_train_config(), {**small, **over})


def fitted(t, tmp_path, name="nn10"):
    from smasense.nets.module import SelfSensingModule
    from smasense.nets.train import fit

    torch.manual_seed(int(t.seed))
    ds = synthetic_windows()
    module = SelfSensingModule(arch(name), lr=float(t.lr), betas=tuple(t.betas), output_bias_mm=2.0)
    return module, fit(module, ds, synthetic_windows(seed=1), t, tmp_path)


LBFGS = {"kind": "lbfgs", "stride": 2, "iterations_per_epoch": 5, "history_size": 10}


def test_the_optimizer_follows_the_h1_kind():
    from smasense.nets.train import optimizer_kind

    t = OmegaConf.create({"optimizer": {"kind": "adam", "by_h1_kind": {"simple": "lbfgs"}}})
    assert [optimizer_kind(t, k) for k in ("simple", "recurrent", "flat")] == ["lbfgs", "adam", "adam"]


@pytest.mark.parametrize("optimizer", ["adam", "lbfgs"])
def test_training_is_deterministic(tmp_path, optimizer):
    """Same seed and config: bit-identical weights; another seed: other weights (so the check can fail)."""
    t = train_config(optimizer={"kind": "adam"} if optimizer == "adam" else LBFGS)
    first, r1 = fitted(t, tmp_path / "a")
    again, r2 = fitted(t, tmp_path / "b")
    other, _ = fitted(OmegaConf.merge(t, {"seed": int(t.seed) + 1}), tmp_path / "c")
    for k, v in first.state_dict().items():
        assert torch.equal(v, again.state_dict()[k]), k
    assert r1.history == r2.history
    assert any(not torch.equal(v, other.state_dict()[k]) for k, v in first.state_dict().items())


def test_several_starts_keep_the_lowest_validation_loss_and_one_start_is_fit(tmp_path):
    """fit_from_inits: with 3 starts (seeds seed, seed+1, seed+2) each start is the fit from that seed alone, the
    one kept has the lowest validation loss of the three (its weights in best.ckpt), the seconds add up; with one
    start it is fit after torch.manual_seed(seed), bit for bit."""
    from smasense.nets.module import SelfSensingModule
    from smasense.nets.train import fit_from_inits

    t = train_config(optimizer={**LBFGS, "inits_by_kind": {"lbfgs": 3}}, max_epochs=6, patience=2)

    def new_module():
        return SelfSensingModule(arch("nn06"), lr=float(t.lr), betas=tuple(t.betas), output_bias_mm=2.0)

    module, result = fit_from_inits(new_module, synthetic_windows(), synthetic_windows(seed=1), t, tmp_path / "best")
    alone = [fitted(OmegaConf.merge(t, {"seed": int(t.seed) + k}), tmp_path / f"s{k}", "nn06") for k in range(3)]
    losses = [min(h["val_loss"] for h in r.history) for _, r in alone]
    assert len(set(losses)) == 3  # the starts differ: the choice is a real one
    assert [i["seed"] for i in result.inits] == [int(t.seed) + k for k in range(3)]
    assert [i["val_rmse_mm"] ** 2 for i in result.inits] == pytest.approx(losses, rel=1e-12)
    assert result.chosen_init == int(np.argmin(losses))
    best_module = alone[result.chosen_init][0]
    for k, v in best_module.state_dict().items():
        assert torch.equal(v, module.state_dict()[k]), k
        assert torch.equal(v, torch.load(tmp_path / "best" / "best.ckpt", weights_only=True)["state_dict"][k])
    assert result.optimizer_steps == sum(r.optimizer_steps for _, r in alone)  # the cost of all starts
    assert result.seconds > max(r.seconds for _, r in alone)

    one = OmegaConf.merge(t, {"optimizer": {"inits_by_kind": {"lbfgs": 1}}})
    single, r1 = fit_from_inits(new_module, synthetic_windows(), synthetic_windows(seed=1), one, tmp_path / "one")
    plain, r0 = fitted(one, tmp_path / "plain", "nn06")
    assert r1.history == r0.history and len(r1.inits) == 1
    assert all(torch.equal(v, plain.state_dict()[k]) for k, v in single.state_dict().items())


def test_several_starts_sum_their_cost_report_the_kept_one_and_survive_a_diverged_start(monkeypatch, tmp_path):
    """The costs add over the starts, the metrics name the start kept (not always the first), and a start whose
    loss is never finite is recorded as diverged while the others are still fitted; all diverged: the error."""
    import dataclasses

    from smasense.nets import train as train_mod

    t = train_config(optimizer={**LBFGS, "inits_by_kind": {"lbfgs": 4}})
    val_losses = {0: 0.09, 1: None, 2: 0.04, 3: 0.05}  # start 1 diverges, start 2 is the best
    calls = []

    def fake_fit(module, train_ds, val_ds, t, out_dir):
        k = len(calls)
        calls.append(k)
        if val_losses[k] is None:
            raise train_mod.TrainingDiverged("training diverged: never finite")
        history = [{"train_loss": 1.0, "val_loss": float("nan"), "lr": 1.0},
                   {"train_loss": 1.0, "val_loss": val_losses[k], "lr": 1.0}]
        return train_mod.FitResult(2, 2, train_mod.EARLY_STOPPING, 10.0 + k, 1.0 + k, 100 + k, 5.0, "lbfgs", history)

    monkeypatch.setattr(train_mod, "fit", fake_fit)
    from smasense.nets.module import SelfSensingModule

    new = lambda: SelfSensingModule(arch("nn06"), output_bias_mm=2.0)  # noqa: E731
    out = tmp_path / "m"
    out.mkdir()
    _, result = train_mod.fit_from_inits(new, None, None, t, out)
    assert calls == [0, 1, 2, 3] and result.chosen_init == 2
    assert result.seconds == 10 + 12 + 13 and result.cpu_seconds == 1 + 3 + 4
    assert result.optimizer_steps == 100 + 102 + 103
    assert result.inits[1] == {"seed": int(t.seed) + 1, "val_rmse_mm": None, "diverged": True}
    assert result.inits[2]["val_rmse_mm"] == pytest.approx(0.2)  # sqrt of its kept (finite) loss, not the NaN
    metrics = train_mod.fit_metrics(result)
    assert metrics["init_seed_offset"] == 2 and metrics["inits"] == 4
    val_losses.update({0: None, 2: None, 3: None})
    calls.clear()
    with pytest.raises(train_mod.TrainingDiverged):
        train_mod.fit_from_inits(new, None, None, t, out)


def test_table1_rows_carry_the_starts_of_a_model_card(tmp_path):
    import json

    from smasense.nets.table1 import _stop_cell, collect_rows

    card = {"name": "nn08", "architecture": {"inputs": ["R_ohm", "P_W"], "h1_units": 16, "h1_kind": "simple",
                                             "h2_units": 8, "h2_kind": "simple"},
            "cost": {"parameters": 193, "macs": 168}, "stopped_by": "early stopping",
            "inits": [{"val_rmse_mm": 0.05}, {"val_rmse_mm": 0.04}, {"val_rmse_mm": None, "diverged": True}],
            "metrics": {"torch_latency_us": 1.0, "onnxruntime_latency_us": 1.0, "embedded_estimate_ms": 0.01,
                        "train_rmse_mm": 0.05, "val_rmse_mm": 0.04, "val_rmse_pct_of_max": 1.3, "epochs": 30.0,
                        "train_seconds": 2.0, "init_seed_offset": 1.0}}
    (tmp_path / "type1" / "nn08").mkdir(parents=True)
    (tmp_path / "type1" / "nn08" / "model_card.json").write_text(json.dumps(card))
    row, = collect_rows(tmp_path, "type1")
    assert _stop_cell(row) == "30 (early stopping); start 2 of 3, val 0.0400-0.0500, 1 diverged"


def test_the_sweep_fits_lbfgs_networks_from_several_starts_and_adam_ones_from_one():
    from smasense.config import compose_config
    from smasense.nets.train import initializations

    t = compose_config("train", ["profile=full", "tracking.enabled=false"]).train
    assert initializations(t, "simple") >= 3 and initializations(t, "recurrent") == 1
    assert initializations(t, "flat") == 1
    with pytest.raises(ConfigError, match="at least 1 initialization"):
        initializations(OmegaConf.merge(t, {"optimizer": {"inits_by_kind": {"lbfgs": 0}}}), "simple")


def test_fit_says_how_it_stopped_and_keeps_the_best_epoch(tmp_path):
    from smasense.nets.train import EARLY_STOPPING, EPOCH_CAP

    _, capped = fitted(train_config(max_epochs=3, patience=10), tmp_path / "a", "nn06")
    assert capped.stopped_by == EPOCH_CAP and capped.epochs == 3
    module, stuck = fitted(train_config(lr=0.0, max_epochs=50, patience=2), tmp_path / "b", "nn06")  # no progress
    assert stuck.stopped_by == EARLY_STOPPING and stuck.best_epoch == 1 and stuck.epochs == 1 + 2
    ckpt = torch.load(tmp_path / "b" / "best.ckpt", weights_only=True)
    assert ckpt["epoch"] == 1
    for k, v in module.state_dict().items():
        torch.testing.assert_close(v, ckpt["state_dict"][k])
    _, slow = fitted(train_config(lr=1e-2, max_epochs=30, patience=2, min_improvement=0.0), tmp_path / "c", "nn06")
    _, demanding = fitted(train_config(lr=1e-2, max_epochs=30, patience=2, min_improvement=0.5), tmp_path / "d",
                          "nn06")
    losses = [h["val_loss"] for h in demanding.history]
    assert demanding.stopped_by == EARLY_STOPPING and demanding.epochs < slow.epochs
    assert demanding.best_epoch == 1 + losses.index(min(losses))  # small gains still pick the weights kept


def test_the_plateau_schedule_halves_the_rate_after_each_bad_epoch_and_steps_follow_the_batch(tmp_path):
    t = train_config(lr=0.05, max_epochs=8, patience=8, min_improvement=0.0,
                     lr_schedule={"kind": "plateau", "factor": 0.5, "patience": 0})
    _, r = fitted(t, tmp_path)
    assert r.optimizer_steps == r.epochs * (512 // 64)
    loss, lr = [h["val_loss"] for h in r.history], [h["lr"] for h in r.history]
    bad = [i for i in range(1, len(loss) - 1) if loss[i] >= min(loss[:i])]
    assert bad, "no epoch without improvement: the check below would check nothing"
    for i in range(len(loss) - 1):
        assert lr[i + 1] == pytest.approx(lr[i] * (0.5 if i in bad else 1.0))
    _, constant = fitted(train_config(lr=0.05, max_epochs=8, patience=8, lr_schedule={"kind": "constant"}), tmp_path)
    assert {h["lr"] for h in constant.history} == {0.05}


def test_bad_batch_settings_are_config_errors(tmp_path):
    with pytest.raises(ConfigError, match="train.batch_size"):
        fitted(train_config(batch_size=1024), tmp_path)  # more than windows_per_epoch
    with pytest.raises(ConfigError, match="lr_schedule.kind"):
        fitted(train_config(lr_schedule={"kind": "cosine"}), tmp_path)
    with pytest.raises(ConfigError, match="train.optimizer.kind"):
        fitted(train_config(optimizer={"kind": "sgd"}), tmp_path)
    with pytest.raises(ConfigError, match="iterations_per_epoch"):
        fitted(train_config(optimizer={**LBFGS, "iterations_per_epoch": 0}), tmp_path)
    with pytest.raises(ConfigError, match="train.max_epochs must be >= 1"):
        fitted(train_config(max_epochs=0), tmp_path)  # no epoch: was an IndexError on the empty history


def test_the_stages_train_with_the_settings_the_benchmark_chose(smoke_models):
    """The sweep's models (trained as pipelines/train.py composes its config) carry the pipeline's batch size,
    rate and schedule, the ones benchmarks/bench_training.py measures as its "chosen" row, and their optimizer
    steps show the batch size was the one used."""
    import json

    from smasense.config import compose_config

    root, _ = smoke_models
    chosen = OmegaConf.to_container(compose_config("train", ["profile=smoke"]).train, resolve=True)  # as trained
    for name, h1_kind in (("nn01", "simple"), ("nn10", "recurrent")):
        card = json.loads((root / "models" / "type1" / name / "model_card.json").read_text())
        for key in ("optimizer", "batch_size", "lr", "lr_schedule", "seed"):
            assert card["training"][key] == chosen[key], key
        kind = chosen["optimizer"]["by_h1_kind"].get(h1_kind, chosen["optimizer"]["kind"])
        assert card["optimizer"] == kind
        m = card["metrics"]
        per_epoch = chosen["optimizer"]["iterations_per_epoch"] if kind == "lbfgs" else \
            card["training"]["windows_per_epoch"] // chosen["batch_size"]
        assert m["optimizer_steps"] == sum(i["epochs"] for i in card["inits"]) * per_epoch  # every start's
        assert m["epochs"] == card["inits"][int(m["init_seed_offset"])]["epochs"]  # the start kept
        assert len(card["inits"]) == (2 if kind == "lbfgs" else 1)  # profile smoke's lbfgs_inits
        assert card["stopped_by"] in ("early stopping", "epoch cap")


def test_table1_says_which_start_was_kept_and_the_spread_of_all():
    from smasense.nets.table1 import _stop_cell

    row = {"epochs": 58.0, "stopped_by": "early stopping", "chosen_init": 2,
           "inits": [{"val_rmse_mm": v} for v in (0.0685, 0.0465, 0.0395)]}
    assert _stop_cell(row) == "58 (early stopping); start 3 of 3, val 0.0395-0.0685"
    assert _stop_cell({**row, "inits": row["inits"][:1], "chosen_init": 0}) == "58 (early stopping)"
