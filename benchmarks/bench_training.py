"""Training speed: NN10 on type 1 to its early-stopping point, and training throughput against a
per-sample Dataset/DataLoader baseline, side by side.

    python benchmarks/bench_training.py [--threads 2] [--max-epochs 200] [train.key=value ...]

Needs processed data (`dvc repro preprocess` or `make run`). Target (issue: sweep): NN10 reaches early
stopping in at most 5 minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import torch

from smasense.config import compose_config
from smasense.features.dataset import WindowDataset
from smasense.nets.architectures import ArchSpec
from smasense.nets.module import SelfSensingModule
from smasense.nets.train import epoch_loader, train_one


class PerSampleWindows(torch.utils.data.Dataset):
    """Baseline: one window per __getitem__, collated by the default DataLoader."""

    def __init__(self, ds: WindowDataset):
        self.ds = ds

    def __len__(self):
        return len(self.ds)

    def __getitem__(self, k):
        return self.ds[int(k)]


def steps_per_second(module, loader, steps: int) -> float:
    opt = module.configure_optimizers()
    it = iter(loader)
    next(it)
    t0 = time.perf_counter()
    for _ in range(steps):
        x, y = next(it)
        opt.zero_grad()
        loss = torch.mean((module(x) - y) ** 2)
        loss.backward()
        opt.step()
    return steps / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--max-epochs", type=int, default=200)
    ap.add_argument("--steps", type=int, default=150, help="training steps per throughput measurement")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cfg = compose_config("train", ["model=nn10", "wire=type1", f"train.num_threads={args.threads}",
                                       f"train.max_epochs={args.max_epochs}", "train.progress_bar=false",
                                       "tracking.enabled=false", f"paths.models={tmp}", *args.overrides])
        t0 = time.perf_counter()
        metrics = train_one(cfg)
        wall = time.perf_counter() - t0
    stopped = metrics["epochs"] < args.max_epochs
    print(f"NN10 type1, {args.threads} threads: {metrics['epochs']:.0f} epochs "
          f"({'early stopping' if stopped else 'max_epochs reached'}; best epoch {metrics['best_epoch']:.0f}), "
          f"fit {metrics['train_seconds']:.0f} s, whole train_one {wall:.0f} s; "
          f"val RMSE {metrics['val_rmse_mm']:.4f} mm ({metrics['val_rmse_pct_of_max']:.2f} % of max)")

    ds = WindowDataset.from_processed(f"{cfg.paths.processed}/type1", "train")
    module = SelfSensingModule(ArchSpec.from_config(cfg.model))
    bs = int(cfg.train.batch_size)
    fast = steps_per_second(module, epoch_loader(ds, bs, 10**9, 0), args.steps)
    slow = steps_per_second(module, torch.utils.data.DataLoader(PerSampleWindows(ds), batch_size=bs, shuffle=True),
                            args.steps)
    print(f"training throughput (batch {bs}): window_loader {fast * bs:10,.0f} samples/s, per-sample "
          f"Dataset/DataLoader {slow * bs:10,.0f} samples/s, ratio {fast / slow:.1f}")


if __name__ == "__main__":
    main()
