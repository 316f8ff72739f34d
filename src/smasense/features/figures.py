"""Figures of the preprocess stage: raw against filtered signals, R-D and P-D planes of the training data."""

from __future__ import annotations

from pathlib import Path

from smasense.plotting import save_figure  # noqa: I001  (selects the headless backend)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pyarrow.parquet as pq  # noqa: E402

from smasense.features.electrical import resistance_power  # noqa: E402
from smasense.logs.ingest import read_interim  # noqa: E402


def raw_vs_filtered(interim_run: Path, processed_split: Path, settings, path: Path, seconds: float = 8.0) -> Path:
    """A stretch of the first training run with the most motion: raw R, P, D and the filtered ones."""
    raw, card = read_interim(interim_run)
    proc = pq.read_table(processed_split, columns=["run_id", "R_ohm", "P_W", "d_mm"])
    run_ids = proc.column("run_id").combine_chunks()
    run_index = run_ids.dictionary.to_pylist().index(card.get("run_id", interim_run.stem))
    run_mask = run_ids.indices.to_numpy() == run_index
    seg = raw.column("segment").to_numpy()
    R_raw, P_raw, _ = resistance_power(raw.column("v_V").to_numpy(), raw.column("i_mA").to_numpy(),
                                       settings.low_current_threshold_mA, settings.low_current_policy, seg)
    d_raw = raw.column("d_mm").to_numpy()
    n = int(seconds * settings.sample_rate_Hz)
    speed = np.abs(np.gradient(proc.column("d_mm").to_numpy()[run_mask]))
    moving = np.cumsum(speed)
    start = int(np.argmax(moving[n:] - moving[:-n])) if len(speed) > n else 0
    sl = slice(start, start + n)
    t = raw.column("t_s").to_numpy()[sl]
    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    for ax, raw_sig, name, label, scale in ((axes[0], R_raw, "R_ohm", "R [Ω]", 1.0),
                                             (axes[1], P_raw, "P_W", "P [mW]", 1e3),
                                             (axes[2], d_raw, "d_mm", "D [mm]", 1.0)):
        ax.plot(t, raw_sig[sl] * scale, lw=0.5, color="0.6", label="raw")
        ax.plot(t, proc.column(name).to_numpy()[run_mask][sl] * scale, lw=1.2, label="half-Gaussian filtered")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"raw vs causal half-Gaussian filter (window {settings.filter_window_samples} samples, "
                 f"sigma {settings.filter_sigma_samples:g})")
    return save_figure(fig, path)


def planes(processed_split: Path, path: Path, title: str, max_points: int = 60_000) -> Path:
    """R-D and P-D planes of the processed training data (the network's view of the problem)."""
    table = pq.read_table(processed_split, columns=["R_ohm", "P_W", "d_mm", "window_end"])
    keep = table.column("window_end").to_numpy(zero_copy_only=False)
    step = max(1, int(keep.sum() // max_points))
    R, P, D = (table.column(c).to_numpy()[keep][::step] for c in ("R_ohm", "P_W", "d_mm"))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    axes[0].scatter(D, R, s=0.3, alpha=0.4, rasterized=True)
    axes[0].set_ylabel("R (filtered) [Ω]")
    axes[1].scatter(D, P * 1e3, s=0.3, alpha=0.4, rasterized=True)
    axes[1].set_ylabel("P (filtered) [mW]")
    for ax in axes:
        ax.set_xlabel("D (filtered laser) [mm]")
        ax.grid(alpha=0.3)
    fig.suptitle(f"{title}: processed training data at the window ends")
    return save_figure(fig, path)


def preprocess_figures(interim_wire: Path, processed_wire: Path, settings, figure_dir: Path, wire: str) -> list[Path]:
    train_runs = [p for p in sorted(interim_wire.glob("*.parquet")) if read_interim(p)[1]["split"] == "train"]
    split = processed_wire / "train.parquet"
    return [raw_vs_filtered(train_runs[0], split, settings, figure_dir / f"{wire}_raw_vs_filtered.png"),
            planes(split, figure_dir / f"{wire}_planes.png", wire)]
