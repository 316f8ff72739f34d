"""Why do the static R,P networks of Table 1 (NN06-NN09) not beat the linear baseline? Figures, not guesses.

    nice python scripts/diagnose_fit.py [--wire type1] [--parts floors,lbfgs,train] [--models nn06,nn09]

Needs processed data (data/processed/<wire>/). Parts:

- ``floors``: least squares on what each network sees (the whole window, as the baseline; or only the current
  sample, as a *simple* H1 network) and the best any static function of the current sample can do, estimated
  by the conditional mean over fine bins of the training data (architecture-free: no network of the current
  sample can do better on average, up to the bins' own error, which two resolutions bracket);
- ``lbfgs``: each static architecture trained to convergence by full-batch L-BFGS on a subsample of the
  training windows: what "well trained" is for it, against the bins' floor;
- ``train``: the pipeline's trainer (``train`` config, with any overrides) on one network, with its per-epoch
  history, its dead ReLU units at the end and how it stopped; ``--whiten`` trains on decorrelated (ZCA) inputs
  (R and P correlate at -0.83: is Adam slow because the inputs are ill-conditioned?).

Hypotheses tested this way (type1, profile full; NN06 unless said; val RMSE in mm, linear baseline 0.0692):
    --parts train --models nn06,nn09 train.optimizer.by_h1_kind=null          Adam as before: 0.0706, 0.0746
    ... train.optimizer.by_h1_kind=null train.lr=1e-2                          0.0691; NN09 0.0676, 9/16 H2 dead
    ... train.optimizer.by_h1_kind=null train.batch_size=256 train.lr=1e-3     0.0702
    ... train.optimizer.by_h1_kind=null --whiten                               0.0723
    --parts lbfgs                                                              NN06 0.0412, NN07 0.0384
    --parts train --models nn06 (the chosen config: L-BFGS)                    0.0426 in 5 CPU s
    --parts train --models nn10 train.optimizer.kind=lbfgs train.patience=4    0.0361 (Adam: 0.0274)
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from smasense.config import compose_config
from smasense.nets.architectures import SelfSensingNet
from smasense.nets.baselines import LinearBaseline
from smasense.nets.train import load_training_data, rmse, subset

STATIC = ("nn01", "nn02", "nn03", "nn04", "nn06", "nn07", "nn08", "nn09")


def windows_and_targets(ds, stride: int = 1) -> tuple[np.ndarray, np.ndarray]:
    sub = subset(ds, stride) if stride > 1 else ds
    x, y = sub[torch.arange(len(sub))]
    return x.numpy().astype(np.float64), y.numpy().astype(np.float64)


def binned_floor(x_train: np.ndarray, y_train: np.ndarray, x_val: np.ndarray, y_val: np.ndarray,
                 bins: int) -> tuple[float, float]:
    """RMSE of the conditional mean of y over ``bins`` quantile bins per input dimension (train, val); an empty
    validation bin falls back to the overall mean (counted, not hidden: it only raises the figure)."""
    edges = [np.quantile(x_train[:, j], np.linspace(0, 1, bins + 1)[1:-1]) for j in range(x_train.shape[1])]

    def cell(x):
        idx = np.zeros(len(x), dtype=np.int64)
        for j, e in enumerate(edges):
            idx = idx * bins + np.searchsorted(e, x[:, j])
        return idx

    c_train, c_val = cell(x_train), cell(x_val)
    n = bins ** x_train.shape[1]
    count = np.bincount(c_train, minlength=n)
    mean = np.bincount(c_train, weights=y_train, minlength=n) / np.maximum(count, 1)
    mean[count == 0] = y_train.mean()
    return rmse(mean[c_train], y_train), rmse(mean[c_val], y_val)


def knn_floor(x_train: np.ndarray, y_train: np.ndarray, x_val: np.ndarray, y_val: np.ndarray, k: int,
              stride: int = 10) -> tuple[float, float]:
    """RMSE of the mean target of the ``k`` nearest training samples in (R_t, P_t) (train: itself left out),
    on every ``stride``-th window (train, val): quantile bins in 2-D leave the validation's cells empty."""
    from scipy.spatial import cKDTree

    tree = cKDTree(x_train)
    _, nn_train = tree.query(x_train[::stride], k + 1)
    _, nn_val = tree.query(x_val[::stride], k)
    return (rmse(y_train[nn_train[:, 1:]].mean(1), y_train[::stride]),
            rmse(y_train[nn_val].mean(1), y_val[::stride]))


def floors(data: dict) -> None:
    (xt, yt), (xv, yv) = windows_and_targets(data["train"]), windows_and_targets(data["val"])
    print("\n## What each kind of network sees: least squares and the static floor (val RMSE, mm; train beside)")
    print(f"{'predictor':<58} {'train':>8} {'val':>8}")
    rows = {"linear LSQ, whole window R,P (the baseline, 21 coef.)": (xt.reshape(len(xt), -1), xv.reshape(len(xv), -1)),
            "linear LSQ, whole window R only (11 coef.)": (xt[:, :, 0], xv[:, :, 0]),
            "linear LSQ, current sample R,P (3 coef.)": (xt[:, -1], xv[:, -1]),
            "linear LSQ, current sample R (2 coef.)": (xt[:, -1, :1], xv[:, -1, :1])}
    for name, (a, b) in rows.items():
        fit = LinearBaseline.fit(a, yt)
        print(f"{name:<58} {rmse(fit.predict(a), yt):>8.4f} {rmse(fit.predict(b), yv):>8.4f}")
    for bins in (1000, 4000):
        tr, va = binned_floor(xt[:, -1, :1], yt, xv[:, -1, :1], yv, bins)
        print(f"{f'best static f(R_t): conditional mean, {bins} bins':<58} {tr:>8.4f} {va:>8.4f}")
    for k in (16, 64):
        tr, va = knn_floor(xt[:, -1], yt, xv[:, -1], yv, k)
        print(f"{f'best static f(R_t, P_t): mean of {k} nearest training samples':<58} {tr:>8.4f} {va:>8.4f}")
    print("(a simple-H1 network sees only the current sample: it cannot go below the static floor; the baseline "
          "sees 1 s of history)")


def lbfgs_floor(cfg_overrides: list[str], models: list[str], stride: int, iterations: int) -> None:
    print(f"\n## Static architectures trained to convergence: full-batch L-BFGS, every {stride}th training window, "
          f"{iterations} iterations (strong Wolfe), float64")
    print(f"{'model':<6} {'params':>6} {'train RMSE':>10} {'val RMSE':>9} {'dead ReLU H2':>12} {'CPU s':>6}")
    for name in models:
        cfg = compose_config("train", [f"model={name}", "wire=type1", "tracking.enabled=false", *cfg_overrides])
        _, arch, _, data = load_training_data(cfg)
        (xt, yt), (xv, yv) = windows_and_targets(data["train"], stride), windows_and_targets(data["val"], 10)
        xt, yt, xv = torch.from_numpy(xt), torch.from_numpy(yt), torch.from_numpy(xv)
        torch.manual_seed(0)
        net = SelfSensingNet(arch, float(yt.mean())).double()
        opt = torch.optim.LBFGS(net.parameters(), lr=1.0, max_iter=iterations, history_size=50,
                                tolerance_grad=1e-12, tolerance_change=1e-15, line_search_fn="strong_wolfe")

        def closure():
            opt.zero_grad()
            loss = torch.mean((net(xt) - yt) ** 2)
            loss.backward()
            return loss

        started = time.process_time()
        opt.step(closure)
        with torch.no_grad():
            dead = dead_relu_share(net, xv)
            print(f"{name:<6} {sum(p.numel() for p in net.parameters()):>6} "
                  f"{rmse(net(xt).numpy(), yt.numpy()):>10.4f} {rmse(net(xv).numpy(), yv):>9.4f} "
                  f"{dead:>12} {time.process_time() - started:>6.0f}", flush=True)


def dead_relu_share(net: SelfSensingNet, x: torch.Tensor) -> str:
    """H2 ReLU units that are zero on every validation window (they no longer learn), as 'k/n'."""
    if net.h2 is None or net.spec.h1_kind != "simple":
        return "-"
    h2 = net.h2(net.h1(x[:, -1]))
    return f"{int((h2.amax(0) <= 0).sum())}/{h2.shape[1]}"


def zca_whitened(data: dict) -> dict:
    """Every split with its inputs decorrelated by the training split's ZCA matrix."""
    from smasense.features.dataset import WindowDataset

    ev, u = np.linalg.eigh(np.cov(data["train"].features.numpy().astype(np.float64).T))
    m = (u / np.sqrt(ev)) @ u.T
    return {k: WindowDataset((ds.features.numpy() @ m.T).astype(np.float32), ds.target.numpy(), ds.ends.numpy(),
                             ds.spec) for k, ds in data.items()}


def pipeline_training(cfg_overrides: list[str], models: list[str], whiten: bool = False) -> None:
    from pathlib import Path
    import tempfile

    from smasense.nets.module import SelfSensingModule
    from smasense.nets.train import fit_from_inits, score_splits

    for name in models:
        cfg = compose_config("train", [f"model={name}", "wire=type1", "tracking.enabled=false", *cfg_overrides])
        t = cfg.train
        spec, arch, _, data = load_training_data(cfg)
        if whiten:
            data = zca_whitened(data)
        with tempfile.TemporaryDirectory() as tmp:  # as train_one: every start the pipeline fits, the best kept
            module, r = fit_from_inits(lambda: SelfSensingModule(arch, lr=float(t.lr), betas=tuple(t.betas),
                                                                 output_bias_mm=float(data["train"].target.mean())),
                                       data["train"], data["val"], t, Path(tmp))
        scores, _ = score_splits(module.net.eval(), {"val": data["val"]}, float(spec["target_max_mm"]), 8192)
        xv, _ = windows_and_targets(data["val"], 10)
        with torch.no_grad():
            dead = dead_relu_share(module.net, torch.from_numpy(xv).float())
        print(f"\n## {name} with the pipeline's trainer ({' '.join(cfg_overrides) or 'conf as is'}): "
              f"val RMSE {scores['val_rmse_mm']:.4f} mm, {r.epochs} epochs (best {r.best_epoch}), {r.stopped_by}, "
              f"{r.cpu_seconds:.0f} CPU s, dead H2 ReLU units {dead}")
        print("epoch  train RMSE  val RMSE   lr")
        for e, h in enumerate(r.history, 1):
            if e <= 5 or e % 5 == 0 or e == len(r.history):
                print(f"{e:>5} {np.sqrt(h['train_loss']):>11.4f} {np.sqrt(h['val_loss']):>9.4f} {h['lr']:.1e}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--parts", default="floors,lbfgs")
    ap.add_argument("--models", default=",".join(STATIC))
    ap.add_argument("--stride", type=int, default=6, help="L-BFGS: every n-th training window")
    ap.add_argument("--iterations", type=int, default=1500)
    ap.add_argument("--whiten", action="store_true", help="train: on ZCA-decorrelated inputs")
    ap.add_argument("overrides", nargs="*", help="config overrides, e.g. train.lr=1e-3")
    args = ap.parse_args()
    torch.set_num_threads(1)
    parts, models = args.parts.split(","), args.models.split(",")
    if "floors" in parts:
        cfg = compose_config("train", ["model=nn06", "wire=type1", "tracking.enabled=false", *args.overrides])
        floors(load_training_data(cfg)[3])
    if "lbfgs" in parts:
        lbfgs_floor(args.overrides, [m for m in models if m in STATIC], args.stride, args.iterations)
    if "train" in parts:
        pipeline_training(args.overrides, models, args.whiten)


if __name__ == "__main__":
    main()
