"""The ``simulate`` stage: characterization runs of every wire, written as raw rig logs.

For each wire in ``simulate.wires`` and each split (train, val, test): the seed's random-amplitude,
random-frequency current within the wire's characterization ranges, run through the simulated rig,
written to ``data/raw/<wire>/<wire>_<split>.csv`` with its run card, exactly as a real rig's logs.
"""

from __future__ import annotations

import json
import logging
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig

from smasense import __version__
from smasense.config import stage_params
from smasense.logs.schema import SPLITS
from smasense.logs.writer import write_run
from smasense.util.io import atomic_write_bytes
from smasense.util.timing import JitExcludingTimer
from smasense.util.parallel import map_jobs
from smasense.rig.calibration import isobaric_comparison, outer_loop, rd_hysteresis_widths
from smasense.rig.model import RigTrace, SimulatedRig
from smasense.rig.params import ConfigError, RigParams, WireParams, check_wire_on_rig, rig_from_config, wire_from_config

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RunSpec:
    wire: str
    split: str
    duration_s: float

    @property
    def run_id(self) -> str:
        return f"{self.wire}_{self.split}"

    def seed_sequence(self, base_seed: int) -> np.random.SeedSequence:
        """Independent, reproducible streams per (wire, split), stable under reordering of wires."""
        return np.random.SeedSequence(base_seed, spawn_key=(zlib.crc32(self.wire.encode()), SPLITS.index(self.split)))


def validate(cfg: DictConfig) -> tuple[RigParams, dict[str, WireParams], list[RunSpec]]:
    """Every check that can fail, before any work: rig, each selected wire, durations."""
    rig = rig_from_config(cfg.rig)
    known = sorted(cfg.wires.keys())
    selected = list(cfg.simulate.wires)
    if not selected:
        raise ConfigError("simulate.wires is empty: name at least one of " + ", ".join(known))
    wires: dict[str, WireParams] = {}
    for name in selected:
        if name not in cfg.wires:
            raise ConfigError(f"simulate.wires: unknown wire type '{name}'; known: {', '.join(known)} "
                              "(conf/wire/<name>.yaml, composed under `wires` in conf/simulate.yaml)")
        wire = wire_from_config(cfg.wires[name], ambient_C=rig.ambient_C)
        check_wire_on_rig(wire, rig)
        wires[name] = wire
    specs = []
    for name in selected:
        for split in SPLITS:
            key = f"{split}_s"
            duration = cfg.simulate.splits.get(key)
            if not isinstance(duration, (int, float)) or duration <= 0:
                raise ConfigError(f"simulate.splits.{key} must be a positive number of seconds, got {duration!r}")
            specs.append(RunSpec(name, split, float(duration)))
    return rig, wires, specs


def characterization_current(excitation: Callable, wire: WireParams, spec: RunSpec, rig: RigParams,
                             rng: np.random.Generator) -> np.ndarray:
    """The commanded current (mA) of one characterization run, within the wire's ranges."""
    return excitation(spec.duration_s, rig.sample_rate_Hz, rng, low=wire.char_current_min_mA,
                      high=wire.char_current_max_mA, frequency_min_Hz=wire.char_frequency_min_Hz,
                      frequency_max_Hz=wire.char_frequency_max_Hz)


def run_card(wire: WireParams, rig: RigParams, spec: RunSpec, excitation_cfg: DictConfig, seed: int) -> dict:
    """The run card of a simulated run (section 3 of DESIGN.md): what a real rig's card holds, plus the seed."""
    return {
        "wire": wire.name,
        "split": spec.split,
        "source": "simulated",
        "sample_rate_Hz": rig.sample_rate_Hz,
        "duration_s": spec.duration_s,
        "adc": {"bits": rig.adc_bits, "reference_V": rig.adc_reference_V},
        "calibration": rig.calibration(),
        "ambient_temperature_C": rig.ambient_C,
        "excitation": {
            "kind": str(excitation_cfg.get("_target_", "?")).rsplit(".", 1)[-1],
            "current_min_mA": wire.char_current_min_mA,
            "current_max_mA": wire.char_current_max_mA,
            "frequency_min_Hz": wire.char_frequency_min_Hz,
            "frequency_max_Hz": wire.char_frequency_max_Hz,
        },
        "simulator": {"package": f"smasense {__version__}", "seed": seed,
                      "spawn_key": list(spec.seed_sequence(seed).spawn_key)},
    }


def simulate_run(wire: WireParams, rig: RigParams, excitation: Callable, spec: RunSpec,
                 base_seed: int) -> tuple[RigTrace, np.ndarray]:
    """Simulate one run; returns its trace and the commanded current."""
    excitation_seq, noise_seq = spec.seed_sequence(base_seed).spawn(2)
    current = characterization_current(excitation, wire, spec, rig, np.random.default_rng(excitation_seq))
    return SimulatedRig(wire, rig, seed=noise_seq).run(current), current


def simulate_and_write(cfg: DictConfig, spec: RunSpec, raw_dir: Path, figure_dir: Path) -> dict:
    """One run simulated and written as a raw log, with its statistics (and, for a training run, the outer
    loop's widths and the figures): a parallel job, independent of every other run (its own seeded streams)."""
    from smasense.rig import figures

    rig = rig_from_config(cfg.rig)
    wire = wire_from_config(cfg.wires[spec.wire], ambient_C=rig.ambient_C)
    seed = int(cfg.simulate.seed)
    excitation = instantiate(cfg.excitation)
    timer = JitExcludingTimer().start()   # a worker's first run loads (or compiles) the kernel: not simulation
    trace, _ = simulate_run(wire, rig, excitation, spec, seed)
    timer.stop()
    done = {"sim_seconds": timer.run_s, "jit_s": timer.jit_s, "samples": len(trace), "outer_loop": None,
            "figures": []}
    card = run_card(wire, rig, spec, cfg.excitation, seed)
    write_run(raw_dir / spec.wire, spec.run_id, trace.v_adc, trace.i_adc, trace.laser_adc, card)
    done["stats"] = {
        "samples": len(trace),
        "displacement_max_mm": float(trace.d_true_mm.max()),
        "temperature_max_C": float(trace.T_C.max()),
        "resistance_min_ohm": float(trace.R_true_ohm.min()),
        "resistance_max_ohm": float(trace.R_true_ohm.max()),
        "adc_saturated_samples": int(np.sum((trace.v_adc == rig.adc_full_scale_counts)
                                            | (trace.i_adc == rig.adc_full_scale_counts)
                                            | (trace.laser_adc == rig.adc_full_scale_counts))),
    }
    if spec.split == "train":  # the R-D loop's width is a metric, with or without the figures
        loop = outer_loop(wire, rig)
        done["outer_loop"] = rd_hysteresis_widths(loop)
        if cfg.simulate.figures:
            png = {kind: figure_dir / f"{spec.wire}_{kind}.png" for kind in ("loops", "timeseries", "fig1_loops")}
            done["figures"] = [figures.loops(trace, card, png["loops"], wire.name),
                               figures.time_series(trace, card, png["timeseries"], wire.name),
                               figures.characteristic_loops(loop, wire, rig, png["fig1_loops"])]
    return done


def run_stage(cfg: DictConfig) -> dict:
    """Simulate, write raw logs, figures and ``reports/simulate.json``; log everything to MLflow."""
    from smasense.rig import figures
    from smasense.tracking.mlflow_utils import stage_run

    rig, _, specs = validate(cfg)
    instantiate(cfg.excitation)  # a bad excitation config fails here, before any work
    raw_dir = Path(cfg.paths.raw)
    reports_dir = Path(cfg.paths.reports)
    figure_dir = reports_dir / "figures" / "simulate"
    summary: dict = {"profile": cfg.profile.name, "wires": {}}
    with stage_run(cfg.tracking, run_name=f"simulate-{cfg.profile.name}", params=stage_params(cfg),
                   tags={"stage": "simulate", "profile": cfg.profile.name,
                         "wire": ",".join(cfg.simulate.wires)}) as mlf:
        # the runs are independent (each its own seeded streams): side by side on the cores, the same files;
        # their statistics are gathered and logged here, in the order of the runs
        done = map_jobs(simulate_and_write, [(cfg, spec, raw_dir, figure_dir) for spec in specs],
                        int(cfg.simulate.n_jobs), progress="simulate")
        sim_seconds = sum(d["sim_seconds"] for d in done)
        total_samples = sum(d["samples"] for d in done)
        for spec, d in zip(specs, done):
            summary["wires"].setdefault(spec.wire, {})[spec.split] = d["stats"]
            if mlf:
                mlf.log_metrics({f"{spec.run_id}.{k}": float(v) for k, v in d["stats"].items()})
            if d["outer_loop"] is not None:
                summary["wires"][spec.wire]["outer_loop"] = d["outer_loop"]
            for path in d["figures"]:
                if mlf:
                    mlf.log_artifact(str(path), artifact_path="figures")
        summary["throughput_samples_per_s"] = total_samples / max(sim_seconds, 1e-9)   # without the JIT, ...
        summary["realtime_factor"] = summary["throughput_samples_per_s"] / rig.sample_rate_Hz
        summary["jit_compile_s"] = sum(d["jit_s"] for d in done)   # ... which is reported apart
        specimen = wire_from_config(cfg.specimen, ambient_C=rig.ambient_C)
        curves, errors = isobaric_comparison(specimen, rig, list(cfg.simulate.isobaric_stresses_MPa),
                                             Path(cfg.paths.reference) / "flexinol_isobaric")
        summary["isobaric_max_error_K"] = errors["max_error_K"]  # a metric: measured with or without figures
        summary["isobaric_max_recoverable_strain_error"] = errors["max_recoverable_strain_error"]
        if cfg.simulate.figures:
            path = figures.isobaric(curves, errors, figure_dir / "isobaric.png")
            if mlf:
                mlf.log_artifact(str(path), artifact_path="figures")
        if mlf:
            mlf.log_metrics({k: float(v) for k, v in summary.items() if isinstance(v, (int, float))})
    atomic_write_bytes(reports_dir / "simulate.json", json.dumps(summary, indent=2).encode())
    log.info("simulated %d runs, %.0f samples/s (%.0fx real time)", len(specs),
             summary["throughput_samples_per_s"], summary["realtime_factor"])
    return summary
