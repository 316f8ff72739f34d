"""Figures of trained networks: prediction against the laser (seed Fig. 8), R-D planes (Fig. 6), cost."""

from __future__ import annotations

from pathlib import Path

from smasense.plotting import save_figure  # noqa: I001  (selects the headless backend)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def prediction_vs_laser(predictions: dict, spec: dict, path: Path, title: str, seconds: float = 150.0) -> Path:
    """Estimated against measured displacement on the training and validation data, with the error."""
    rate = spec["sample_rate_Hz"]
    splits = [s for s in ("train", "val") if s in predictions]
    fig, axes = plt.subplots(2, len(splits), figsize=(6.5 * len(splits), 6), sharex="col", squeeze=False)
    for col, split in enumerate(splits):
        ends, true, pred = predictions[split]
        keep = ends < ends[0] + seconds * rate
        t = ends[keep] / rate
        rmse = np.sqrt(np.mean((pred - true) ** 2))
        axes[0, col].plot(t, true[keep], lw=1.0, color="k", label="laser")
        axes[0, col].plot(t, pred[keep], lw=0.8, color="C1", label="self-sensing")
        axes[0, col].set_title(f"{split}: RMSE {rmse:.4f} mm over the whole split")
        axes[0, col].set_ylabel("displacement [mm]")
        axes[0, col].legend(loc="upper right")
        axes[1, col].plot(t, (pred - true)[keep] * 1e3, lw=0.6, color="C3")
        axes[1, col].set_ylabel("error [µm]")
        axes[1, col].set_xlabel("time [s]")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
    fig.suptitle(f"{title}: self-sensing estimate vs laser")
    return save_figure(fig, path)


def rd_plane(processed_val: dict, models: dict[str, np.ndarray], path: Path, title: str) -> Path:
    """Measured R-D characteristic against the D that each model estimates (seed Fig. 6)."""
    fig, axes = plt.subplots(1, len(models), figsize=(5.5 * len(models), 4.2), squeeze=False)
    R, D = processed_val["R_ohm"], processed_val["d_mm"]
    for ax, (name, pred) in zip(axes[0], models.items()):
        ax.scatter(D, R, s=0.3, color="k", alpha=0.3, label="measured", rasterized=True)
        ax.scatter(pred, R, s=0.3, color="C1", alpha=0.3, label=f"{name} estimate", rasterized=True)
        ax.set_xlabel("displacement [mm]")
        ax.set_ylabel("R [Ω]")
        ax.set_title(name)
        ax.legend(loc="upper right", markerscale=15)
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return save_figure(fig, path)


def accuracy_vs_cost(rows: list[dict], path: Path) -> Path:
    """Validation RMSE against multiply-accumulates and host latency, one point per architecture."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, key, label in ((axes[0], "macs", "multiply-accumulates per inference"),
                           (axes[1], "onnxruntime_latency_us", "onnxruntime latency per window [µs]")):
        for r in rows:
            ax.scatter(r[key], r["val_rmse_mm"], color="C0" if "P_W" in r["inputs"] else "C3")
            ax.annotate(r["name"], (r[key], r["val_rmse_mm"]), fontsize=8, xytext=(3, 3), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("validation RMSE [mm]")
        ax.grid(alpha=0.3, which="both")
    axes[0].scatter([], [], color="C0", label="R, P")
    axes[0].scatter([], [], color="C3", label="R only")
    axes[0].legend()
    fig.suptitle("Accuracy versus cost (Table 1 sweep)")
    return save_figure(fig, path)
