"""Training speed of the Table 1 networks, each change against the former configuration, side by side.

    nice python benchmarks/bench_training.py [--model nn10] [--threads 1] [--max-epochs 400] [--skip-lightning]
    nice python benchmarks/bench_training.py --model nn06,nn09,nn10 --only before,chosen   # issue 11/12: fit quality

Needs processed data for wire type1 (`dvc repro preprocess`, or simulate/ingest/preprocess at profile full).
Every row trains the same network (same seed, same data) to its early-stopping point; the rows:

1. ``lightning``: the former trainer: a Lightning ``Trainer`` fed by a ``DataLoader``, with the former Elman
   forward (``drive[:, t]`` per step), batch 256, lr 1e-3, no schedule, patience 6 (the settings until now);
2. ``plain loop``: :func:`smasense.nets.train.fit` (in-memory batches, no framework), same settings and the
   former Elman forward;
3. ``+ unbind``: the same with the Elman forward the pipeline uses (``unbind``: one backward stack);
4. ``before``: the pipeline's train config before the fit-quality fix (acb71c4): Adam, batch 1024, lr 2e-3, plateau
   schedule, patience 12 epochs of 100 k windows, min_improvement 1e-3;
5. ``chosen``: the pipeline's own ``train`` config (conf/pipeline.yaml and the profile).

Printed per row: epochs and how training stopped, fit wall and CPU seconds (this process's CPU time: on a
shared machine the wall time also counts other people's work), training windows per wall and per CPU
second, and the validation RMSE reached, with ratios to row 1. Target (issue 15): the chosen configuration
reaches early stopping in <= 60 CPU seconds on one core with a validation RMSE within 5 % of row 1's.
"""

from __future__ import annotations

import argparse
import tempfile
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf

from smasense.config import compose_config
from smasense.features.dataset import WindowDataset, window_loader
from smasense.nets.layers import Elman
from smasense.nets.module import SelfSensingModule
from smasense.nets.train import (EARLY_STOPPING, EPOCH_CAP, fit, load_training_data, optimizer_kind, score_splits,
                                 subset)

# the pipeline's train settings before issue 15 (early stopping: 6 epochs without any lower validation loss)
FORMER_SETTINGS = {"optimizer": {"kind": "adam", "by_h1_kind": None}, "batch_size": 256, "lr": 1.0e-3,
                   "lr_schedule": {"kind": "constant"}, "patience": 6, "min_improvement": 0.0}
# the settings after issue 15, before the fit-quality fix: Adam minibatches that stopped NN06-NN09 above the linear
# baseline (scripts/diagnose_fit.py)
BEFORE_SETTINGS = {"optimizer": {"kind": "adam", "by_h1_kind": None}, "batch_size": 1024, "lr": 2.0e-3,
                   "lr_schedule": {"kind": "plateau", "factor": 0.5, "patience": 5}, "patience": 12,
                   "min_improvement": 1.0e-3, "windows_per_epoch": 100000}


class IndexedElman(Elman):
    """The former Elman forward: ``drive[:, t]`` per step (its backward zero-fills a whole gradient per step)."""

    def forward(self, x: torch.Tensor, sequence: bool = True) -> torch.Tensor:
        drive = self.input(x)
        h = self._act(drive[:, 0])
        out = [h]
        for t in range(1, x.shape[1]):
            h = self._act(drive[:, t] + self.recurrent(h))
            out.append(h)
        return torch.stack(out, dim=1) if sequence else h


def with_indexed_elman(module: SelfSensingModule) -> SelfSensingModule:
    for name in ("h1", "h2"):
        layer = getattr(module.net, name)
        if isinstance(layer, Elman):
            layer.__class__ = IndexedElman  # same parameters, the former forward
    return module


def lightning_fit(module: SelfSensingModule, train_ds: WindowDataset, val_ds: WindowDataset, t: DictConfig,
                  out_dir: Path) -> dict:
    """The former trainer (Lightning, DataLoader, checkpoint and early-stopping callbacks), for row 1."""
    import lightning as L
    from torch.utils.data import BatchSampler, DataLoader, RandomSampler

    class Former(L.LightningModule):
        def __init__(self):
            super().__init__()
            self.inner = module

        def training_step(self, batch, batch_idx):
            loss = self.inner.loss(*batch)
            self.log("train_loss", loss, on_step=False, on_epoch=True, batch_size=len(batch[1]))
            return loss

        def validation_step(self, batch, batch_idx):
            self.log("val_loss", self.inner.loss(*batch), on_step=False, on_epoch=True, batch_size=len(batch[1]))

        def configure_optimizers(self):
            return torch.optim.Adam(self.parameters(), lr=float(t.lr), betas=tuple(t.betas))

    n = min(int(t.windows_per_epoch), len(train_ds))
    sampler = RandomSampler(train_ds, num_samples=n, generator=torch.Generator().manual_seed(int(t.seed)))
    train_loader = DataLoader(train_ds, sampler=BatchSampler(sampler, int(t.batch_size), drop_last=True),
                              batch_size=None)
    val_loader = window_loader(subset(val_ds, int(t.val_stride)), int(t.eval_batch_size), shuffle=False)
    checkpoint = L.pytorch.callbacks.ModelCheckpoint(dirpath=out_dir, filename="best", monitor="val_loss",
                                                     save_top_k=1, enable_version_counter=False)
    stopper = L.pytorch.callbacks.EarlyStopping(monitor="val_loss", patience=int(t.patience), min_delta=0.0)
    trainer = L.Trainer(max_epochs=int(t.max_epochs), accelerator="cpu", devices=1, logger=False,
                        callbacks=[checkpoint, stopper], deterministic=True, enable_progress_bar=False,
                        enable_model_summary=False, num_sanity_val_steps=0, default_root_dir=str(out_dir))
    started, cpu_started = time.perf_counter(), time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        trainer.fit(Former(), train_loader, val_loader)
    seconds, cpu_seconds = time.perf_counter() - started, time.process_time() - cpu_started
    best = torch.load(checkpoint.best_model_path, weights_only=True)
    module.load_state_dict({k.removeprefix("inner."): v for k, v in best["state_dict"].items()})
    epochs = int(trainer.current_epoch)
    return {"epochs": epochs, "best_epoch": int(best["epoch"]) + 1, "seconds": seconds, "cpu_seconds": cpu_seconds,
            "windows": epochs * (n // int(t.batch_size)) * int(t.batch_size),
            "stopped_by": EARLY_STOPPING if stopper.stopped_epoch else EPOCH_CAP}


def plain_fit(module, train_ds, val_ds, t, out_dir) -> dict:
    r = fit(module, train_ds, val_ds, t, out_dir)
    return {"epochs": r.epochs, "best_epoch": r.best_epoch, "seconds": r.seconds, "cpu_seconds": r.cpu_seconds,
            "windows": r.samples_per_s * r.seconds, "stopped_by": r.stopped_by}


def run_row(cfg: DictConfig, settings: dict, trainer, indexed: bool) -> dict:
    t = OmegaConf.merge(cfg.train, settings)
    torch.manual_seed(int(t.seed))
    spec, arch, _, data = load_training_data(cfg)
    module = SelfSensingModule(arch, lr=float(t.lr), betas=tuple(t.betas),
                               output_bias_mm=float(data["train"].target.mean()))
    if indexed:
        with_indexed_elman(module)
    with tempfile.TemporaryDirectory() as tmp:
        row = trainer(module, data["train"], data["val"], t, Path(tmp))
    scores, _ = score_splits(module.net.eval(), {"val": data["val"]}, float(spec["target_max_mm"]),
                             int(t.eval_batch_size))
    return {**row, "val_rmse_mm": scores["val_rmse_mm"], "batch_size": int(t.batch_size), "lr": float(t.lr),
            "schedule": OmegaConf.to_container(t.lr_schedule) if t.get("lr_schedule") else {"kind": "constant"},
            "optimizer": optimizer_kind(t, arch.h1_kind), "model": arch.name}


def print_rows(rows: list[tuple[str, dict]]) -> None:
    """One line per row; ratios to the model's first row (CPU speed-up, RMSE ratio)."""
    first = {}
    for name, r in rows:
        f = first.setdefault(r["model"], r)
        s = r["schedule"]
        schedule = s["kind"] if s["kind"] == "constant" else f"{s['kind']} x{s['factor']}/{s['patience']}"
        how = f"{r['batch_size']:>5} {r['lr']:>7.1e} {schedule:<16}" if r["optimizer"] == "adam" else \
            f"{'full':>5} {'-':>7} {'L-BFGS':<16}"
        print(f"{r['model']:<6} {name:<11} {how} {r['epochs']:>6} {r['best_epoch']:>4} {r['stopped_by']:<14} "
              f"{r['seconds']:>7.1f} {r['cpu_seconds']:>7.1f} {r['windows'] / r['seconds']:>11,.0f} "
              f"{r['windows'] / r['cpu_seconds']:>10,.0f} {r['val_rmse_mm']:>11.5f} "
              f"{f['cpu_seconds'] / r['cpu_seconds']:>12.1f} {r['val_rmse_mm'] / f['val_rmse_mm']:>10.3f}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default="nn10", help="one or more, comma-separated: every row for each")
    ap.add_argument("--threads", type=int, default=1, help="torch threads (the sweep: 1 per job)")
    ap.add_argument("--max-epochs", type=int, default=400, help="high enough that every row stops early")
    ap.add_argument("--skip-lightning", action="store_true", help="leave out row 1 (ratios then to row 2)")
    ap.add_argument("--only", default=None, help="comma-separated row names, e.g. before,chosen")
    ap.add_argument("--parallel", action="store_true", help="run the rows at once, one process each (CPU seconds "
                    "stay comparable; the wall time is shorter on a machine with cores to spare)")
    ap.add_argument("overrides", nargs="*", help="config overrides for every row, e.g. train.seed=1")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.use_deterministic_algorithms(True)
    jobs, names = [], []
    for model in args.model.split(","):
        cfg = compose_config("train", [f"model={model}", "wire=type1", f"train.max_epochs={args.max_epochs}",
                                       "tracking.enabled=false", *args.overrides])
        chosen = OmegaConf.to_container(cfg.train, resolve=True)
        rows = [("lightning", FORMER_SETTINGS, lightning_fit, True), ("plain loop", FORMER_SETTINGS, plain_fit, True),
                ("+ unbind", FORMER_SETTINGS, plain_fit, False), ("before", BEFORE_SETTINGS, plain_fit, False),
                ("chosen", chosen, plain_fit, False)]
        if args.skip_lightning:
            rows = rows[1:]
        if args.only:
            rows = [r for r in rows if r[0] in args.only.split(",")]
        jobs += [(cfg, s, tr, ix) for _, s, tr, ix in rows]
        names += [n for n, *_ in rows]
    print(f"{args.model} on type1, {args.threads} thread(s), epoch cap {args.max_epochs}; early stopping: the rows' "
          f"patience in epochs (adam: of windows_per_epoch windows; L-BFGS: of iterations_per_epoch iterations)",
          flush=True)
    print(f"{'model':<6} {'row':<11} {'batch':>5} {'lr':>7} {'schedule':<16} {'epochs':>6} {'best':>4} "
          f"{'stopped by':<14} {'wall s':>7} {'CPU s':>7} {'win/s wall':>11} {'win/s CPU':>10} {'val RMSE mm':>11} "
          f"{'CPU speed-up':>12} {'RMSE ratio':>10}", flush=True)
    if args.parallel:  # every row at once, one process and one thread each: the same load for all rows
        with ProcessPoolExecutor(min(len(jobs), 2), initializer=torch.set_num_threads,
                                 initargs=(args.threads,)) as pool:
            results = list(pool.map(run_row, *zip(*jobs)))
    else:
        results = [run_row(*job) for job in jobs]
    print_rows(list(zip(names, results)))


if __name__ == "__main__":
    main()
