"""Train one self-sensing network on one wire; save checkpoint, ONNX, predictions and a model card.

Everything lands in ``models/<wire>/<arch>/`` and in one MLflow run (a child of the sweep's parent
run inside a Hydra multirun): the resolved config as params, per-epoch losses, final RMSE in mm and in %
of the maximum displacement, host latency, the prediction-vs-laser figure and the ONNX model.

The training loop is plain torch on tensors already in memory: for networks of 25-641 parameters the
cost of a step is per-operation overhead, not arithmetic, so the loop keeps the operations per step few
(one gather per batch, no DataLoader, no framework callbacks, one host read per epoch), and the batch is
large with the learning rate scaled to it (``train.lr_schedule``: constant, or halved on plateaus);
``benchmarks/bench_training.py`` measures each of these against the former Lightning loop.

``train.optimizer`` chooses how the weights move between two validations: ``adam`` (the seed's, minibatches) or
``lbfgs`` (full batch on a strided subset of the training windows). ``scripts/diagnose_fit.py`` shows why the
choice matters: Adam's minibatch steps stopped the simple R,P networks (NN06-NN09) near the linear baseline while
the same architectures reach about 0.04 mm with L-BFGS, close to the best any function of the current sample does.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import logging
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from smasense.config import stage_params
from smasense.errors import ConfigError, SmasenseError
from smasense.features.dataset import WindowDataset, window_loader
from smasense.features.normalization import Normalization
from smasense.features.preprocess import load_spec
from smasense.util.io import atomic_write_bytes
from smasense.nets.architectures import ArchSpec, SelfSensingNet, cost
from smasense.nets.module import SelfSensingModule
from smasense.profiling.embedded_estimate import estimated_time_ms

log = logging.getLogger(__name__)
SPLITS = ("train", "val", "test")
EARLY_STOPPING, EPOCH_CAP = "early stopping", "epoch cap"


def subset(ds: WindowDataset, stride: int) -> WindowDataset:
    """Every ``stride``-th window: neighbouring windows are nearly identical, validation needs few."""
    return WindowDataset(ds.features.numpy(), ds.target.numpy(), ds.ends.numpy()[::stride], ds.spec)


def epoch_batches(n_windows: int, batch_size: int, windows_per_epoch: int,
                  generator: torch.Generator) -> tuple[torch.Tensor, ...]:
    """A fresh random draw (without replacement) of ``windows_per_epoch`` window indices, in whole batches."""
    draw = torch.randperm(n_windows, generator=generator)[:min(windows_per_epoch, n_windows)]
    return draw[:len(draw) // batch_size * batch_size].split(batch_size)


@torch.inference_mode()
def predict(net: torch.nn.Module, ds: WindowDataset, batch_size: int = 8192) -> np.ndarray:
    net.eval()
    return np.concatenate([net(x).numpy() for x, _ in window_loader(ds, batch_size, shuffle=False)])


def rmse(pred: np.ndarray, true: np.ndarray) -> float:
    return float(np.sqrt(np.mean((pred.astype(np.float64) - true.astype(np.float64)) ** 2)))


def load_net(model_dir: Path) -> tuple[SelfSensingNet, dict]:
    """The trained network and its model card from ``models/<wire>/<arch>/``."""
    card = json.loads((Path(model_dir) / "model_card.json").read_text())
    arch = ArchSpec(**{**card["architecture"], "inputs": tuple(card["architecture"]["inputs"])})
    net = SelfSensingNet(arch)
    net.load_state_dict(torch.load(Path(model_dir) / "model.pt", weights_only=True))
    return net.eval(), card


class TrainingDiverged(SmasenseError):
    """A fit whose validation loss was never finite."""


@dataclass(frozen=True)
class FitResult:
    best_epoch: int            # 1-based epoch whose weights were kept (lowest validation loss)
    epochs: int                # epochs run
    stopped_by: str            # EARLY_STOPPING or EPOCH_CAP
    seconds: float
    cpu_seconds: float         # this process's CPU time of the fit: the cost on a shared machine
    optimizer_steps: int
    samples_per_s: float       # training windows (forward and backward) per second of the fit (validation included)
    optimizer: str             # train.optimizer's kind for this network (adam or lbfgs)
    history: list[dict] = field(repr=False)   # per epoch: train_loss, val_loss, lr
    inits: tuple = ()          # fit_from_inits: every start's seed, best validation RMSE (on the validation windows
                               # early stopping reads: every val_stride-th), epochs, stop; or diverged
    chosen_init: int = 0       # the start kept (index into inits: its seed offset from train.seed)
    # fit_from_inits sums seconds, cpu_seconds and optimizer_steps over every start (what the model cost); the
    # epochs, best epoch, stop, history and samples_per_s are the kept start's


def check_training_config(t: DictConfig, n_train_windows: int) -> None:
    """The ``train`` settings :func:`fit` cannot work with, as config errors before any work."""
    batch_size, per_epoch = int(t.batch_size), int(t.windows_per_epoch)
    if batch_size < 1 or per_epoch < batch_size or n_train_windows < batch_size:
        raise ConfigError(f"train.batch_size ({batch_size}) must be >= 1 and at most train.windows_per_epoch "
                          f"({per_epoch}) and the number of training windows ({n_train_windows})")
    if int(t.max_epochs) < 1:  # no epoch: no validation loss, no weights to keep
        raise ConfigError(f"train.max_epochs must be >= 1, got {t.max_epochs}")
    if int(t.patience) < 0 or not 0.0 <= float(t.min_improvement) < 1.0:
        raise ConfigError(f"train.patience must be >= 0 (got {t.patience}) and train.min_improvement in [0, 1) "
                          f"(got {t.min_improvement})")


def lr_scheduler(optimizer: torch.optim.Optimizer, t: DictConfig):
    """``train.lr_schedule``: ``constant``, or ``plateau`` (multiply the rate by ``factor`` after ``patience``
    epochs without a lower validation loss, as the large batch's rate is too coarse near the minimum)."""
    s = t.get("lr_schedule") or {"kind": "constant"}
    if s["kind"] == "constant":
        return None
    if s["kind"] == "plateau":
        return torch.optim.lr_scheduler.ReduceLROnPlateau(optimizer, factor=float(s["factor"]),
                                                          patience=int(s["patience"]),
                                                          threshold=float(t.min_improvement))  # relative
    raise ConfigError(f"train.lr_schedule.kind must be constant or plateau, got {s['kind']!r}")


def train_epoch(module: SelfSensingModule, optimizer: torch.optim.Optimizer, ds: WindowDataset,
                batches: tuple[torch.Tensor, ...]) -> float:
    """One pass over ``batches``; the mean training loss (read from the tensor once, at the end)."""
    module.train()
    total = torch.zeros(())
    for idx in batches:
        x, y = ds[idx]
        loss = module.loss(x, y)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        total += loss.detach()
    return float(total) / len(batches)


class AdamEpochs:
    """``train.optimizer.kind: adam`` (the seed's): minibatches of a fresh random draw of training windows per
    epoch, the rate on ``train.lr_schedule``."""

    def __init__(self, module: SelfSensingModule, train_ds: WindowDataset, t: DictConfig):
        self.module, self.ds, self.t = module, train_ds, t
        self.optimizer = module.configure_optimizers()
        self.scheduler = lr_scheduler(self.optimizer, t)
        self.generator = torch.Generator().manual_seed(int(t.seed))
        self.batch_size = int(t.batch_size)

    def epoch(self) -> tuple[float, int, int]:
        """One epoch: ``(mean training loss, optimizer steps, training windows seen)``."""
        batches = epoch_batches(len(self.ds), self.batch_size, int(self.t.windows_per_epoch), self.generator)
        return train_epoch(self.module, self.optimizer, self.ds, batches), len(batches), len(batches) * self.batch_size

    def after_validation(self, val_loss: float) -> None:
        if self.scheduler is not None:
            self.scheduler.step(val_loss)

    @property
    def lr(self) -> float:
        return self.optimizer.param_groups[0]["lr"]


class LbfgsEpochs:
    """``train.optimizer.kind: lbfgs``: full-batch L-BFGS with a strong-Wolfe line search on every
    ``optimizer.stride``-th training window (neighbours are nearly identical), ``optimizer.iterations_per_epoch``
    iterations between two validations. Why (scripts/diagnose_fit.py): Adam's minibatch steps crawl on these
    small sigmoid networks and stop far above what the architecture reaches; no randomness at all."""

    def __init__(self, module: SelfSensingModule, train_ds: WindowDataset, t: DictConfig):
        o = t.optimizer
        self.module, self.iterations = module, int(o.iterations_per_epoch)
        if self.iterations < 1 or int(o.stride) < 1 or int(o.history_size) < 1:
            raise ConfigError(f"train.optimizer: iterations_per_epoch, stride and history_size must be >= 1, got "
                              f"{o.iterations_per_epoch}, {o.stride}, {o.history_size}")
        full = subset(train_ds, int(o.stride))
        self.x, self.y = full[torch.arange(len(full))]  # gathered once: every iteration reads all of them
        self.optimizer = torch.optim.LBFGS(module.parameters(), lr=1.0, max_iter=self.iterations,
                                           history_size=int(o.history_size), line_search_fn="strong_wolfe",
                                           tolerance_grad=0.0, tolerance_change=0.0)  # the stop: early stopping

    def epoch(self) -> tuple[float, int, int]:
        self.module.train()
        evaluations = []

        def closure():
            self.optimizer.zero_grad(set_to_none=True)
            loss = self.module.loss(self.x, self.y)
            loss.backward()
            evaluations.append(float(loss.detach()))
            return loss

        self.optimizer.step(closure)
        return evaluations[-1], self.iterations, len(evaluations) * len(self.y)

    def after_validation(self, val_loss: float) -> None:
        pass

    lr = 1.0  # the line search sets the step


OPTIMIZERS = {"adam": AdamEpochs, "lbfgs": LbfgsEpochs}


def optimizer_kind(t: DictConfig, h1_kind: str) -> str:
    """``train.optimizer.by_h1_kind[h1_kind]`` where set (e.g. full-batch L-BFGS for the simple-H1 networks, whose
    full batch of single samples is cheap), else ``train.optimizer.kind``."""
    o = t.get("optimizer") or {"kind": "adam"}
    kind = (o.get("by_h1_kind") or {}).get(h1_kind, o["kind"])
    if kind not in OPTIMIZERS:
        raise ConfigError(f"train.optimizer.kind must be one of {', '.join(OPTIMIZERS)}, got {kind!r}")
    return kind


def epoch_runner(module: SelfSensingModule, train_ds: WindowDataset, t: DictConfig):
    return OPTIMIZERS[optimizer_kind(t, module.net.spec.h1_kind)](module, train_ds, t)


@torch.inference_mode()
def mean_loss(module: SelfSensingModule, x: torch.Tensor, y: torch.Tensor, batch_size: int) -> float:
    module.eval()
    total = sum(float(torch.sum((module(xb) - yb) ** 2)) for xb, yb in zip(x.split(batch_size), y.split(batch_size)))
    return total / len(y)


def fit(module: SelfSensingModule, train_ds: WindowDataset, val_ds: WindowDataset, t: DictConfig,
        out_dir: Path) -> FitResult:
    """Adam on random draws of training windows, early stopping on the validation loss (``t.patience`` epochs
    without one ``t.min_improvement`` (relative) below the last improvement's); loads the best weights into
    ``module`` and saves them as ``out_dir/best.ckpt``."""
    check_training_config(t, len(train_ds))
    patience = int(t.patience)
    runner = epoch_runner(module, train_ds, t)
    val = subset(val_ds, int(t.val_stride))
    val_x, val_y = val[torch.arange(len(val))]  # gathered once: validation reads the same windows every epoch
    keep = 1.0 - float(t.min_improvement)  # an epoch improves if its loss is below keep x the last improvement's
    best_loss, best_epoch, best_state, history, steps, windows = math.inf, 0, None, [], 0, 0
    improved_loss, improved_epoch, stopped_by = math.inf, 0, EPOCH_CAP
    started, cpu_started = time.perf_counter(), time.process_time()
    for epoch in range(1, int(t.max_epochs) + 1):
        train_loss, epoch_steps, epoch_windows = runner.epoch()
        steps, windows = steps + epoch_steps, windows + epoch_windows
        val_loss = mean_loss(module, val_x, val_y, int(t.eval_batch_size))
        history.append({"train_loss": train_loss, "val_loss": val_loss, "lr": runner.lr})
        if val_loss < best_loss:  # the weights kept: the lowest validation loss, however small the gain
            best_loss, best_epoch, best_state = val_loss, epoch, copy.deepcopy(module.state_dict())
        if val_loss < keep * improved_loss:
            improved_loss, improved_epoch = val_loss, epoch
        elif epoch - improved_epoch >= patience:
            stopped_by = EARLY_STOPPING
            break
        runner.after_validation(val_loss)
    seconds, cpu_seconds = time.perf_counter() - started, time.process_time() - cpu_started
    if best_state is None:
        raise TrainingDiverged(f"training diverged: the validation loss was never finite ({history[0]['val_loss']}); "
                            f"lower train.lr ({float(t.lr)})")
    module.load_state_dict(best_state)
    out_dir.mkdir(parents=True, exist_ok=True)
    torch.save({"epoch": best_epoch, "state_dict": best_state}, out_dir / "best.ckpt")
    return FitResult(best_epoch, len(history), stopped_by, seconds, cpu_seconds, steps, windows / seconds,
                     optimizer_kind(t, module.net.spec.h1_kind), history)


def initializations(t: DictConfig, h1_kind: str) -> int:
    """How many initial weights a network is fitted from: ``train.optimizer.inits_by_kind`` for its optimizer
    (default 1). Full-batch L-BFGS has no randomness but its start, and lands in the basin the start leads to:
    NN08 on type 1 from 5 seeds reached 0.040-0.069 mm (val), the worst at the linear baseline; so it is fitted
    from several and the lowest validation loss kept (the test split chooses nothing)."""
    o = t.get("optimizer") or {}
    n = int((o.get("inits_by_kind") or {}).get(optimizer_kind(t, h1_kind), 1))
    if n < 1:
        raise ConfigError(f"train.optimizer.inits_by_kind: at least 1 initialization, got {n} for "
                          f"{optimizer_kind(t, h1_kind)}")
    return n


def fit_from_inits(new_module: Callable[[], SelfSensingModule], train_ds: WindowDataset, val_ds: WindowDataset,
                   t: DictConfig, out_dir: Path) -> tuple[SelfSensingModule, FitResult]:
    """:func:`fit` from ``initializations`` starts: start k draws its weights after ``torch.manual_seed(t.seed +
    k)`` (``new_module`` builds the module then); the fit with the lowest validation loss is kept (its weights in
    ``out_dir/best.ckpt``). One start is exactly :func:`fit` after ``torch.manual_seed(t.seed)``. The result's
    ``inits`` lists every start (seed, best validation RMSE, epochs, how it stopped); its seconds are all of
    them: what the model cost."""
    def build(k: int) -> SelfSensingModule:
        torch.manual_seed(int(t.seed) + k)
        return new_module()

    module = build(0)
    n = initializations(t, module.net.spec.h1_kind)
    fits: dict[int, tuple[float, SelfSensingModule, FitResult]] = {}  # start -> (kept weights' loss, module, fit)
    first_error = None
    for k in range(n):
        module = module if k == 0 else build(k)
        try:
            fitted = fit(module, train_ds, val_ds, t, out_dir)
        except TrainingDiverged as exc:  # one bad start is what several starts are for; all of them: the error
            first_error = first_error or exc
            continue
        # the kept weights' loss (a NaN epoch is never kept: fit keeps the lowest finite one)
        fits[k] = (fitted.history[fitted.best_epoch - 1]["val_loss"], module, fitted)
    if not fits:
        raise first_error
    chosen = min(fits, key=lambda k: (fits[k][0], k))
    _, module, fitted = fits[chosen]
    if n > 1:
        torch.save({"epoch": fitted.best_epoch, "state_dict": module.state_dict()}, out_dir / "best.ckpt")
    inits = tuple({"seed": int(t.seed) + k, "val_rmse_mm": math.sqrt(fits[k][0]), "epochs": fits[k][2].epochs,
                   "best_epoch": fits[k][2].best_epoch, "stopped_by": fits[k][2].stopped_by} if k in fits else
                  {"seed": int(t.seed) + k, "val_rmse_mm": None, "diverged": True} for k in range(n))
    done = [f for *_, f in fits.values()]
    return module, dataclasses.replace(
        fitted, seconds=sum(f.seconds for f in done), cpu_seconds=sum(f.cpu_seconds for f in done),
        optimizer_steps=sum(f.optimizer_steps for f in done), inits=inits, chosen_init=chosen)


def fit_metrics(fitted: FitResult) -> dict[str, float]:
    return {"train_seconds": fitted.seconds, "train_cpu_seconds": fitted.cpu_seconds, "epochs": float(fitted.epochs),
            "best_epoch": float(fitted.best_epoch),
            "stopped_by_early_stopping": float(fitted.stopped_by == EARLY_STOPPING),
            "optimizer_steps": float(fitted.optimizer_steps), "train_samples_per_s": fitted.samples_per_s,
            "inits": float(max(1, len(fitted.inits))), "init_seed_offset": float(fitted.chosen_init)}


def load_training_data(cfg: DictConfig) -> tuple[dict, ArchSpec, Normalization, dict[str, WindowDataset]]:
    """The processed wire's spec, the architecture, its inputs' normalization and every split present."""
    processed = Path(cfg.paths.processed) / str(cfg.wire.name)
    spec = load_spec(processed)
    arch = ArchSpec.from_config(cfg.model, window_samples=spec["window"]["n_samples"])
    norm = Normalization.from_dict(spec["normalization"]).select(list(arch.inputs))
    data = {s: WindowDataset.from_processed(processed, s, arch.inputs) for s in SPLITS
            if (processed / f"{s}.parquet").exists()}
    return spec, arch, norm, data


def start_mlflow_run(cfg: DictConfig, run_name: str, tags: dict, params: dict, datasets: dict | None = None):
    """An MLflow run with the config as params and ``datasets`` (``log_datasets``'s arguments) as its inputs;
    ``(client, run_id)``, or None with tracking disabled."""
    if not cfg.tracking.get("enabled", True):
        return None
    from mlflow import MlflowClient
    from mlflow.entities import Param

    from smasense.tracking.mlflow_utils import experiment_id, flatten, log_datasets, tracking_uri

    client = MlflowClient(tracking_uri(cfg.tracking.get("tracking_uri")))
    run = client.create_run(experiment_id(client, cfg.tracking.experiment), run_name=run_name, tags=tags)
    client.log_batch(run.info.run_id, params=[Param(k, v) for k, v in flatten(params).items()])  # chunks itself
    if datasets:
        log_datasets(client, run.info.run_id, **datasets)
    return client, run.info.run_id


def score_splits(net: torch.nn.Module, data: dict[str, WindowDataset], d_max_mm: float, batch_size: int):
    """RMSE (mm and % of the maximum displacement) and MAE per split, and the predictions behind them."""
    metrics, predictions = {}, {}
    for split, ds in data.items():
        pred = predict(net, ds, batch_size)
        true = ds.target.numpy()[ds.ends.numpy()]
        predictions[split] = (ds.ends.numpy(), true, pred)
        metrics[f"{split}_rmse_mm"] = rmse(pred, true)
        metrics[f"{split}_rmse_pct_of_max"] = 100.0 * metrics[f"{split}_rmse_mm"] / d_max_mm
        metrics[f"{split}_mae_mm"] = float(np.mean(np.abs(pred - true)))
    return metrics, predictions


def export_and_time(net: SelfSensingNet, norm: Normalization, arch: ArchSpec, out_dir: Path, calls: int):
    """The ONNX model (normalization inside) and the host latencies of one window; ``(onnx path, metrics)``."""
    from smasense.export.onnx_export import NormalizedNet, export_onnx
    from smasense.profiling.latency import onnxruntime_latency_us, torch_latency_us

    onnx_path = export_onnx(net, norm, arch.window_samples, out_dir / "model.onnx")
    one = np.asarray(norm.mean, dtype=np.float32)[None, None, :].repeat(arch.window_samples, axis=1)
    return onnx_path, {"torch_latency_us": torch_latency_us(NormalizedNet(net, norm).eval(), one, calls),
                       "onnxruntime_latency_us": onnxruntime_latency_us(onnx_path, one, calls),
                       "embedded_estimate_ms": estimated_time_ms(cost(arch))}


def model_card(cfg: DictConfig, spec: dict, arch: ArchSpec, norm: Normalization, metrics: dict, tags: dict) -> dict:
    return {
        "wire": str(cfg.wire.name), "name": arch.name,
        "architecture": {"name": arch.name, "inputs": list(arch.inputs), "h1_units": arch.h1_units,
                         "h1_kind": arch.h1_kind, "h2_units": arch.h2_units, "h2_kind": arch.h2_kind,
                         "window_samples": arch.window_samples},
        "window": spec["window"], "filter": spec["filter"], "low_current": spec["low_current"],
        "sample_rate_Hz": spec["sample_rate_Hz"], "normalization": norm.to_dict(),
        "target_max_mm": float(spec["target_max_mm"]), "data_sha256": spec["sha256"], "cost": cost(arch),
        "metrics": metrics, "training": OmegaConf.to_container(cfg.train, resolve=True),
        "paper": OmegaConf.to_container(cfg.model.paper, resolve=True) if cfg.model.get("paper") else None,
        "tags": {k: v for k, v in tags.items() if not k.startswith("mlflow.")},
    }


def log_to_mlflow(mlflow_run, fitted: FitResult, metrics: dict, files: list[Path], onnx_path: Path) -> None:
    """Per-epoch losses and the final metrics in two batches, then the artifacts; the run ends FINISHED."""
    from mlflow.entities import Metric

    client, run_id = mlflow_run
    now_ms = int(time.time() * 1000)
    per_epoch = [Metric(k, float(v), now_ms, epoch) for epoch, h in enumerate(fitted.history, 1) for k, v in h.items()]
    client.log_batch(run_id, metrics=per_epoch)
    client.log_batch(run_id, metrics=[Metric(k, float(v), now_ms, 0) for k, v in metrics.items()])
    for path in files:
        client.log_artifact(run_id, str(path))
    client.log_artifact(run_id, str(onnx_path), artifact_path="onnx")
    client.set_terminated(run_id)


def train_one(cfg: DictConfig) -> dict:
    """Train ``cfg.model`` on ``cfg.wire``; returns the metrics."""
    from smasense.nets.figures import prediction_vs_laser
    from smasense.tracking.hydra_callbacks import parent_run_id
    from smasense.tracking.mlflow_utils import run_tags

    t, wire = cfg.train, str(cfg.wire.name)
    torch.set_num_threads(int(t.num_threads))
    torch.use_deterministic_algorithms(True)
    spec, arch, norm, data = load_training_data(cfg)
    check_training_config(t, len(data["train"]))
    out_dir = Path(cfg.paths.models) / wire / arch.name
    params = stage_params(cfg)
    tags = {"stage": str(cfg.tracking.experiment), "wire": wire, "architecture": arch.name,
            "profile": str(cfg.profile.name), **run_tags(params)}
    if parent_run_id():
        tags["mlflow.parentRunId"] = parent_run_id()
    processed = Path(cfg.paths.processed) / wire
    mlflow_run = start_mlflow_run(cfg, f"{wire}-{arch.name}", tags, params, datasets=dict(
        files={"training": processed / "train.parquet", "validation": processed / "val.parquet"},
        sha256=spec["sha256"], name_prefix=wire))

    # the initial weights from train.seed (and the next seeds, where several starts are fitted); the epochs' draws
    # have their own generator
    module, fitted = fit_from_inits(lambda: SelfSensingModule(arch, lr=float(t.lr), betas=tuple(t.betas),
                                                              output_bias_mm=float(data["train"].target.mean())),
                                    data["train"], data["val"], t, out_dir)
    net = module.net.eval()
    metrics = fit_metrics(fitted)
    split_metrics, predictions = score_splits(net, data, float(spec["target_max_mm"]), int(t.eval_batch_size))
    metrics.update(split_metrics, val_rmse_mm_best=split_metrics["val_rmse_mm"])
    onnx_path, deploy_metrics = export_and_time(net, norm, arch, out_dir, int(t.latency_calls))
    metrics.update(deploy_metrics)

    torch.save(net.state_dict(), out_dir / "model.pt")
    for split, (ends, true, pred) in predictions.items():
        np.savez_compressed(out_dir / f"predictions_{split}.npz", window_end=ends, d_true_mm=true, d_pred_mm=pred)
    card = {**model_card(cfg, spec, arch, norm, metrics, tags), "stopped_by": fitted.stopped_by,
            "optimizer": fitted.optimizer, "inits": list(fitted.inits)}
    atomic_write_bytes(out_dir / "model_card.json", json.dumps(card, indent=2).encode())
    figure = prediction_vs_laser(predictions, spec, out_dir / "prediction_vs_laser.png", f"{wire} {arch.name}")
    if mlflow_run:
        log_to_mlflow(mlflow_run, fitted, metrics, [figure, out_dir / "model_card.json"], onnx_path)
        card["mlflow_run_id"] = mlflow_run[1]
        atomic_write_bytes(out_dir / "model_card.json", json.dumps(card, indent=2).encode())
    log.info("%s on %s: val RMSE %.4f mm (%.2f %% of max); %s after %d epochs (best %d), %.0f s, %.0f windows/s",
             arch.name, wire, metrics["val_rmse_mm"], metrics["val_rmse_pct_of_max"], fitted.stopped_by,
             fitted.epochs, fitted.best_epoch, fitted.seconds, fitted.samples_per_s)
    return metrics
