"""The ``preprocess`` stage: interim runs to filtered features, windows, splits and normalization.

Per wire, ``data/processed/<wire>/<split>.parquet`` holds the samples of all runs of that split
(``run_id, segment, t_s, v_V, i_mA, R_ohm, P_W, d_mm, low_current, window_end``; R, P and d filtered)
and ``data/processed/<wire>/spec.json`` what a model needs to reproduce the inputs: window, filter,
low-current policy, the normalization fitted on the training split, counts and data hashes.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from omegaconf import DictConfig, OmegaConf

from smasense.config import stage_params
from smasense.errors import ConfigError, SmasenseError
from smasense.features.electrical import LOW_CURRENT_POLICIES, resistance_power
from smasense.features.filter import half_gaussian_filter
from smasense.features.normalization import Normalization
from smasense.features.windows import WindowSpec, valid_window_ends
from smasense.logs.ingest import read_interim
from smasense.logs.schema import SPLITS
from smasense.util.io import atomic_write_bytes, file_sha256

log = logging.getLogger(__name__)

FEATURES = ("R_ohm", "P_W")   # what a network may take as inputs
TARGET = "d_mm"
SPEC_FILE = "spec.json"


@dataclass(frozen=True)
class FeatureSettings:
    """The feature pipeline's parameters: one definition for training, export and the closed loop."""

    window: WindowSpec
    filter_window_samples: int
    filter_sigma_samples: float
    low_current_threshold_mA: float
    low_current_policy: str
    sample_rate_Hz: float

    @classmethod
    def from_config(cls, c: DictConfig) -> "FeatureSettings":
        if c.low_current.policy not in LOW_CURRENT_POLICIES:
            raise ConfigError(f"features.low_current.policy must be one of {', '.join(LOW_CURRENT_POLICIES)}, "
                              f"got {c.low_current.policy!r}")
        for key in ("filter.window_samples", "window.n_samples", "window.lag_samples"):
            value = OmegaConf.select(c, key)
            if not isinstance(value, int) or value < 1:
                raise ConfigError(f"features.{key} must be a positive integer, got {value!r}")
        if not c.filter.sigma_samples > 0:
            raise ConfigError(f"features.filter.sigma_samples must be > 0, got {c.filter.sigma_samples}")
        return cls(WindowSpec(int(c.window.n_samples), int(c.window.lag_samples)), int(c.filter.window_samples),
                   float(c.filter.sigma_samples), float(c.low_current.threshold_mA), str(c.low_current.policy),
                   float(c.sample_rate_Hz))

    def to_dict(self) -> dict:
        return {
            "sample_rate_Hz": self.sample_rate_Hz,
            "window": {"n_samples": self.window.n_samples, "lag_samples": self.window.lag_samples},
            "filter": {"kind": "half_gaussian", "window_samples": self.filter_window_samples,
                       "sigma_samples": self.filter_sigma_samples, "signals": [*FEATURES, TARGET]},
            "low_current": {"threshold_mA": self.low_current_threshold_mA, "policy": self.low_current_policy},
        }


def features_from_signals(v_V: np.ndarray, i_mA: np.ndarray, segment: np.ndarray, s: FeatureSettings) -> dict:
    """R and P from raw v and i (low-current policy), then the causal filter: the inputs of the networks."""
    R, P, low = resistance_power(v_V, i_mA, s.low_current_threshold_mA, s.low_current_policy, segment)
    return {
        "R_ohm": half_gaussian_filter(R, s.filter_window_samples, s.filter_sigma_samples, segment),
        "P_W": half_gaussian_filter(P, s.filter_window_samples, s.filter_sigma_samples, segment),
        "low_current": low,
    }


def process_run(table: pa.Table, s: FeatureSettings) -> dict[str, np.ndarray]:
    """One interim run to per-sample features and its valid window ends."""
    segment = table.column("segment").to_numpy()
    v, i = table.column("v_V").to_numpy(), table.column("i_mA").to_numpy()
    cols = {"t_s": table.column("t_s").to_numpy(), "v_V": v, "i_mA": i, "segment": segment}
    cols.update(features_from_signals(v, i, segment, s))
    cols["d_mm"] = half_gaussian_filter(table.column("d_mm").to_numpy(), s.filter_window_samples,
                                        s.filter_sigma_samples, segment)
    usable = np.isfinite(cols["R_ohm"]) & np.isfinite(cols["P_W"]) & np.isfinite(cols["d_mm"])
    ends = valid_window_ends(segment, usable, s.window, warmup_samples=s.filter_window_samples)
    window_end = np.zeros(len(v), dtype=bool)
    window_end[ends] = True
    cols["window_end"] = window_end
    return cols


def _concat_split(runs: list[tuple[str, dict]]) -> pa.Table:
    """All runs of one split in one table, with segment ids unique across runs."""
    parts, offset = [], 0
    for run_id, cols in runs:
        seg = cols["segment"].astype(np.int64) + offset
        offset = int(seg.max()) + 1 if len(seg) else offset
        parts.append(pa.table({
            "run_id": pa.DictionaryArray.from_arrays(np.zeros(len(seg), np.int32), [run_id]),
            "segment": seg.astype(np.int32),
            **{k: cols[k] for k in ("t_s", "v_V", "i_mA", "R_ohm", "P_W", "d_mm", "low_current", "window_end")}}))
    return pa.concat_tables(parts, promote_options="permissive").unify_dictionaries().combine_chunks()


def process_wire(interim_dir: Path, out_dir: Path, s: FeatureSettings) -> dict:
    """Process every run of one wire; write the split tables and ``spec.json``; return the spec."""
    runs: dict[str, list[tuple[str, dict]]] = {split: [] for split in SPLITS}
    hashes = {}
    files = sorted(interim_dir.glob("*.parquet"))
    for path in files:
        table, card = read_interim(path)
        runs[card["split"]].append((card.get("run_id", path.stem), process_run(table, s)))
        hashes[path.name] = file_sha256(path)
    if not runs["train"]:
        raise SmasenseError(f"{interim_dir}: no training run (run card split: train) to fit the normalization on")
    train = runs["train"]
    norm = Normalization.fit(FEATURES, [np.concatenate([c[name] for _, c in train]) for name in FEATURES])
    counts = {}
    for split, split_runs in runs.items():
        if not split_runs:
            continue
        table = _concat_split(split_runs)
        path = out_dir / f"{split}.parquet"
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink, compression="zstd")
        atomic_write_bytes(path, sink.getvalue().to_pybytes())
        hashes[path.name] = file_sha256(path)
        low = table.column("low_current").to_numpy(zero_copy_only=False)
        counts[split] = {"runs": [r for r, _ in split_runs], "samples": table.num_rows,
                         "windows": int(np.sum(table.column("window_end").to_numpy(zero_copy_only=False))),
                         "low_current_samples": int(low.sum())}
    d_max = max(float(np.nanmax(c["d_mm"])) for _, c in train)
    spec = {"wire": interim_dir.name, **s.to_dict(), "features": list(FEATURES), "target": TARGET,
            "normalization": norm.to_dict(), "target_max_mm": d_max, "counts": counts, "sha256": hashes}
    atomic_write_bytes(out_dir / SPEC_FILE, json.dumps(spec, indent=2, sort_keys=True).encode())
    return spec


def load_spec(processed_wire_dir: Path) -> dict:
    path = Path(processed_wire_dir) / SPEC_FILE
    if not path.exists():
        raise SmasenseError(f"{path}: no processed data (run the preprocess stage first)")
    return json.loads(path.read_text())


def wire_job(interim_wire: Path, processed_wire: Path, settings: FeatureSettings, figure_dir: Path) -> tuple:
    """A parallel job: one wire processed and its figures drawn (no MLflow: the main process logs); (spec,
    figure paths). Wires are independent: each reads its own interim runs and writes its own processed folder."""
    from smasense.features import figures

    spec = process_wire(interim_wire, processed_wire, settings)
    return spec, figures.preprocess_figures(interim_wire, processed_wire, settings, figure_dir, interim_wire.name)


def run_stage(cfg: DictConfig) -> dict:
    from smasense.tracking.mlflow_utils import stage_run
    from smasense.util.parallel import map_jobs

    settings = FeatureSettings.from_config(cfg.features)
    interim, processed = Path(cfg.paths.interim), Path(cfg.paths.processed)
    if not interim.is_dir():
        raise SmasenseError(f"{interim}: no interim data (run the ingest stage first)")
    wires = list(cfg.preprocess.wires) if cfg.preprocess.wires else \
        sorted(p.name for p in interim.iterdir() if p.is_dir() and p.name != "quarantine")
    report = {}
    figure_dir = Path(cfg.paths.reports) / "figures" / "preprocess"
    with stage_run(cfg.tracking, run_name="preprocess", params=stage_params(cfg),
                   tags={"stage": "preprocess", "wire": ",".join(wires)}) as mlf:
        done = map_jobs(wire_job, [(interim / w, processed / w, settings, figure_dir) for w in wires],
                        int(cfg.preprocess.n_jobs), progress="preprocess")
        for wire, (spec, paths) in zip(wires, done):
            report[wire] = {"counts": spec["counts"], "normalization": spec["normalization"],
                            "target_max_mm": spec["target_max_mm"]}
            if mlf:
                for split, c in spec["counts"].items():
                    mlf.log_metrics({f"{wire}.{split}.windows": c["windows"], f"{wire}.{split}.samples": c["samples"],
                                     f"{wire}.{split}.low_current_samples": c["low_current_samples"]})
                mlf.log_dict(spec, f"{wire}/spec.json")
                for p in paths:
                    mlf.log_artifact(str(p), artifact_path=f"figures/{wire}")
    atomic_write_bytes(Path(cfg.paths.reports) / "preprocess.json", json.dumps(report, indent=2).encode())
    return report
