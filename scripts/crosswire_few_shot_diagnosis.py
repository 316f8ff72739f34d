"""Why does a crosswire few-shot NN10 (60 s of a new wire) lose to a linear fit on the same 60 s? (issue 11)

Per target wire, the stage's own fit (:func:`smasense.nets.crosswire.few_shot_fit`) under variants of its
settings, fine-tuned beside scratch, each printed with the figures that tell the explanations apart:

- coverage: the share of the training log's samples in the (R, P, d) cells the slice visits (``coverage``), the
  share of validation windows whose R or P lies outside the slice's range (``val out [%]``), and
  the model's and the linear fit's validation RMSE inside and outside that range: sigmoids saturate where a line
  extrapolates;
- overfitting: the training RMSE on the slice at the kept epoch beside the validation RMSE;
- the stop: epochs run, the kept epoch, what stopped it (the epoch cap or early stopping);
- val / linear: the stage's verdict (a pass is <= 0.8); test RMSE is printed, never used to choose.

    PYTHONPATH=src python scripts/crosswire_few_shot_diagnosis.py [WIRES] [VARIANTS] [KEY=VALUE ...]
    PYTHONPATH=src python scripts/crosswire_few_shot_diagnosis.py type2,type3 all \\
        paths.processed=/work/main/data/processed paths.models=/work/main/models

VARIANTS: ``all`` or a comma list of the names in :data:`VARIANTS` (``stage``: the stage's settings as
configured; ``a+b``: both variants' settings). KEY=VALUE are crosswire-stage overrides applied to every
variant (profile=full by default).
Models are written under a temporary folder, never into paths.models.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import torch
from omegaconf import OmegaConf

from smasense.config import compose_config
from smasense.features.dataset import WindowDataset
from smasense.features.normalization import Normalization
from smasense.nets import baselines as bl
from smasense.nets import crosswire
from smasense.nets.crosswire import COVERAGE_BINS, SPREAD_PIECES, grid_cells, few_shot_config, few_shot_fit
from smasense.nets.train import load_net, predict

# name -> overrides of crosswire (dotted keys under it) on top of the stage's config
VARIANTS: dict[str, dict] = {
    "stage": {},
    "before": {"few_shot_slice": "most_motion", "few_shot_train.lr_schedule": {"kind": "constant"},  # the former
               "few_shot_train.patience": 5, "few_shot_train.max_epochs": 40},                      # settings
    "most_motion": {"few_shot_slice": "most_motion"},
    "first": {"few_shot_slice": "first"},
    "coverage": {"few_shot_slice": "coverage"},
    "coverage_8_bins": {"few_shot_slice": "coverage", "coverage_bins": 8},    # the grid's sensitivity
    "coverage_12_bins": {"few_shot_slice": "coverage", "coverage_bins": 12},
    "spread": {"few_shot_slice": "spread"},
    "covering": {"few_shot_slice": "covering"},
    "spread_3": {"few_shot_slice": "spread", "spread_pieces": 3},     # the pieces' sensitivity
    "spread_12": {"few_shot_slice": "spread", "spread_pieces": 12},
    "lr3e-4": {"few_shot_train.lr": 3.0e-4},
    "lr1e-4": {"few_shot_train.lr": 1.0e-4},
    "batch1024": {"few_shot_train.batch_size": 1024, "few_shot_train.lr": 2.0e-3},
    "plateau": {"few_shot_train.lr_schedule": {"kind": "plateau", "factor": 0.5, "patience": 3},
                "few_shot_train.patience": 10, "few_shot_train.max_epochs": 200},
    "per_wire_rules": {"few_shot_train.lr_schedule": {"kind": "plateau", "factor": 0.5, "patience": 5},  # train at
                       "few_shot_train.patience": 12, "few_shot_train.max_epochs": 400},          # full until 3baf817
    "epochs40": {"few_shot_train.max_epochs": 40, "few_shot_train.patience": 5},
    "epochs200": {"few_shot_train.max_epochs": 200, "few_shot_train.patience": 10},
    "source_normalization": {"source_normalization": True},  # fine-tuned: the source's units, no refit
}


def with_variant(c, overrides: dict):
    c = OmegaConf.create(OmegaConf.to_container(c, resolve=True))
    for k, v in overrides.items():
        OmegaConf.update(c, k, v, force_add=True)
    return c


def range_mask(slice_ds: WindowDataset, ds: WindowDataset) -> np.ndarray:
    """Per window of ``ds``: does its last sample's R or P lie outside the slice's range (normalized units)?"""
    x_slice = slice_ds.features.numpy()[slice_ds.ends.numpy()]
    x = ds.features.numpy()[ds.ends.numpy()]
    return np.any((x < x_slice.min(axis=0)) | (x > x_slice.max(axis=0)), axis=1)


def rms(e: np.ndarray) -> float:
    return float(np.sqrt(np.mean(e ** 2))) if len(e) else float("nan")


def diagnose(cfg, wire: str, variant: str, kind: str, out: Path, source_normalization: bool) -> str:
    c = cfg.crosswire
    train_cfg = OmegaConf.create(few_shot_config(c, common(cfg)))
    processed = Path(cfg.paths.processed) / wire
    source = Path(cfg.paths.models) / str(c.few_shot_source) / str(c.model)
    norm = Normalization.from_dict(load_net(source)[1]["normalization"]) if source_normalization else None
    t0 = time.perf_counter()
    net, norm, fitted, slice_ds, start_s = few_shot_fit(train_cfg, source, processed, out / wire / variant / kind,
                                                        init=kind == "fine_tuned", normalization=norm)
    fit_s = time.perf_counter() - t0
    inputs = tuple(net.spec.inputs)
    linear = bl.window_baselines(slice_ds)["linear"]
    cells = []
    for split in ("val", "test"):
        ds = WindowDataset.from_processed(processed, split, inputs, normalization=norm)
        y = bl.ds_targets(ds)
        e_net = predict(net, ds) - y
        e_lin = np.concatenate([linear.predict(x) - y for x, y in bl._window_chunks(ds)])
        outside = range_mask(slice_ds, ds)
        cells.append((rms(e_net), rms(e_lin), outside, e_net, e_lin))
    (val, val_lin, out_v, e_net, e_lin), (test, _, _, _, _) = cells
    best = fitted.history[fitted.best_epoch - 1]
    return (f"| {wire} | {variant} | {kind} | {start_s:g} | {100 * slice_coverage(processed, slice_ds, norm):.1f} "
            f"| {val / val_lin:.2f} | {val:.4f} | {val_lin:.4f} | {test:.4f} | "
            f"{100 * out_v.mean():.1f} | {rms(e_net[~out_v]):.4f} / {rms(e_lin[~out_v]):.4f} | "
            f"{rms(e_net[out_v]):.4f} / {rms(e_lin[out_v]):.4f} | {np.sqrt(best['train_loss']):.4f} | "
            f"{fitted.epochs} | {fitted.best_epoch} | {fitted.stopped_by} | {fit_s:.1f} |")


def slice_coverage(processed: Path, slice_ds: WindowDataset, norm: Normalization) -> float:
    """The share of the training log's samples in the (inputs, displacement) cells the slice's samples visit
    (:func:`~smasense.nets.crosswire.coverage_scores`' grid, the stage's bins whatever the variant's)."""
    t = pq.read_table(processed / "train.parquet", columns=[*norm.names, "d_mm"])
    log_x = np.nan_to_num(np.column_stack([t.column(c).to_numpy() for c in (*norm.names, "d_mm")]))
    inputs = slice_ds.features.numpy() * np.asarray(norm.std) + np.asarray(norm.mean)  # back to physical units
    slice_x = np.column_stack([inputs, slice_ds.target.numpy()])
    lo, span = log_x.min(axis=0), np.ptp(log_x, axis=0)
    cells = grid_cells(log_x, lo, span, COVERAGE_BINS)
    visited = np.isin(cells, grid_cells(slice_x, lo, span, COVERAGE_BINS))
    return float(visited.mean())


def common(cfg) -> list[str]:
    return [f"model={cfg.crosswire.model}", f"profile={cfg.profile.name}", "train.progress_bar=false",
            f"paths.processed={cfg.paths.processed}", f"paths.models={cfg.paths.models}", "tracking.enabled=false"]


def main(argv: list[str]) -> None:
    torch.set_num_threads(1)
    wires = argv[0].split(",") if argv and "=" not in argv[0] else ["type2", "type3"]
    names = argv[1] if len(argv) > 1 and "=" not in argv[1] else "stage"
    names = list(VARIANTS) if names == "all" else names.split(",")
    overrides = [a for a in argv if "=" in a]
    cfg = compose_config("crosswire", ["profile=full", "tracking.enabled=false", *overrides])
    OmegaConf.set_struct(cfg, False)  # a variant may replace a whole section (e.g. the lr schedule)
    print("| wire | variant | kind | from [s] | coverage [%] | val / linear | val RMSE [mm] | linear val [mm] "
          "| test RMSE [mm] | val out [%] "
          "| val in range: model / linear [mm] | val out of range: model / linear [mm] | train RMSE at kept [mm] "
          "| epochs | kept | stopped by | fit s |")
    print("|---|---|---|" + "---:|" * 11 + "---|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        for wire in wires:
            for name in names:
                overrides = {k: v for part in name.split("+") for k, v in VARIANTS[part].items()}  # a+b: both
                crosswire.COVERAGE_BINS = overrides.pop("coverage_bins", COVERAGE_BINS)
                crosswire.SPREAD_PIECES = overrides.pop("spread_pieces", SPREAD_PIECES)
                source_normalization = overrides.pop("source_normalization", False)
                v = OmegaConf.merge(cfg, {"crosswire": with_variant(cfg.crosswire, overrides)})
                for kind in ("fine_tuned",) if source_normalization else ("fine_tuned", "scratch"):
                    print(diagnose(v, wire, name, kind, Path(tmp), source_normalization), flush=True)
                crosswire.COVERAGE_BINS, crosswire.SPREAD_PIECES = COVERAGE_BINS, SPREAD_PIECES


if __name__ == "__main__":
    main(sys.argv[1:])
