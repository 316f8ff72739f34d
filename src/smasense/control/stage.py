"""The ``closedloop`` stage: controllers x feedback source x scenarios on the simulated rig.

Sensor-based (laser) against self-sensing-based (the exported C streaming NN10) control, scored against
the true displacement; tables like the seed's Table 2 in ``reports/closed_loop.{json,md}``, tracking
plots like its Figure 11, and MLflow.
"""

from __future__ import annotations

import dataclasses
import json
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import yaml
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from smasense.config import stage_params
from smasense.control.controllers import NNDirectOnline, PIFeedforward, SlidingModeNNInverse, train_inverse_model
from smasense.control.metrics import static_error_after_holds, step_metrics, tracking_metrics
from smasense.control.preisach import PreisachMRAC, identify_inverse
from smasense.control.monitor import (PlausibilityMonitor, calibrate, detector_counts, detector_rates,
                                      detector_summary)
from smasense.control import inverse_scores, tracking_gap
from smasense.control.runner import run_closed_loop
from smasense.errors import ConfigError, SmasenseError
from smasense.export.c_build import HostModel, compile_shared
from smasense.features.preprocess import load_spec
from smasense.nets.baselines import judge_split
from smasense.util.timing import JitExcludingTimer
from smasense.util.io import atomic_write_bytes
from smasense.util.parallel import map_jobs
from smasense.rig import physics as ph
from smasense.rig.model import SimulatedRig
from smasense.rig.params import rig_from_config, wire_from_config
from smasense.rig.simulate import RunSpec, run_card
from smasense.targets import PAPER_TABLE2


def build_controller(name: str, c: DictConfig, wire, dt: float, characterization: tuple[np.ndarray, np.ndarray],
                     stroke_mm: float, fitted: dict | None = None, i_min_mA: float = 0.0):
    """The controller ``name`` with gains scaled to the wire: currents by its range, displacements by its
    stroke relative to type 1's (the gains of the papers are for their own rigs).

    ``fitted`` (one dict per wire) keeps the models fitted to the characterization data (feedforward, chosen
    by ``load_wire``; NN inverse, Preisach inverse, fitted here once): they depend on the wire only, not on the
    scenario or the feedback source.
    ``i_min_mA`` is the lower bound of every controller's saturation: the sensing current while the loop runs on
    self-sensing (``sensing_current_mA``), 0 with the laser.
    """
    fitted = {} if fitted is None else fitted

    def once(key, fit):
        if key not in fitted:
            fitted[key] = fit()
        return fitted[key]

    i_max = wire.current_max_mA
    if not 0.0 <= i_min_mA < i_max:
        raise ConfigError(f"the sensing current {i_min_mA} mA must lie in [0, {i_max}) mA (closedloop.sensing)")
    current_scale = i_max / c.reference.current_max_mA
    stroke_scale = stroke_mm / c.reference.stroke_mm
    g = current_scale / stroke_scale  # mA per mm
    i_char, d_char = characterization
    if name == "pi_feedforward":
        if "feedforward" not in fitted:
            raise SmasenseError("pi_feedforward: no feedforward fitted for the wire (load_wire chooses it)")
        return PIFeedforward(c.kp * g, c.ki * g, c.ka, fitted["feedforward"], i_min_mA, i_max, dt)
    if name == "sliding_mode_nn":
        inverse = once(("nn_inverse", tuple(c.hidden)), lambda: train_inverse_model(
            i_char, d_char, hidden=tuple(c.hidden), max_steps=int(c.inverse_steps), dt_s=dt))
        return SlidingModeNNInverse(inverse, c.lam_per_s, c.k_d * g, c.rho_mA * current_scale, c.a_per_mm / stroke_scale,
                                    c.k_f * g, c.T_s, i_min_mA, i_max, dt)
    if name == "preisach_mrac":
        inverse = once(("preisach", int(c.n_intervals)), lambda: identify_inverse(i_char, d_char, int(c.n_intervals)))
        return PreisachMRAC(inverse, c.a_per_s, c.b_per_s, c.am_per_s,
                            c.bm_per_s, c.gamma / stroke_scale, i_min_mA, i_max, dt)
    if name == "nn_direct_online":
        return NNDirectOnline(i_min_mA, i_max, dt, eta=c.eta, eta_final=c.eta_final, eta_decay_s=c.eta_decay_s,
                              error_scale_per_mm=c.error_scale_per_mm / stroke_scale, window_step_s=c.window_step_s,
                              update_every=c.update_every, seed=c.seed)
    raise ConfigError(f"unknown controller '{name}' (conf/controller/)")


def sensing_current_mA(closedloop: DictConfig, feedback: str) -> float:
    """The sensing-current policy: while the loop runs on self-sensing no controller may command less than
    ``closedloop.sensing.min_current_mA`` (R = v/i needs current; the estimate is held stale below the C front
    end's threshold). With the laser the full range is the controller's."""
    return float(closedloop.sensing.min_current_mA) if feedback == "self_sensing" else 0.0


def scenario_rig(wire, rig, scenario: DictConfig, seed: int):
    """The rig and wire of a scenario: ambient, sensor noise and bias-spring preload offsets."""
    r = rig
    if scenario.get("ambient_C") is not None:
        r = dataclasses.replace(r, ambient_C=float(scenario.ambient_C))
    if scenario.get("noise_factor") is not None:  # 0 switches the noise off (control/tracking_gap.py)
        f = float(scenario.noise_factor)
        r = dataclasses.replace(r, adc_noise_rms_counts=r.adc_noise_rms_counts * f,
                                voltage_noise_rms_V=r.voltage_noise_rms_V * f,
                                current_noise_rms_mA=r.current_noise_rms_mA * f, laser_noise_rms_mm=r.laser_noise_rms_mm * f)
    w = wire
    if scenario.get("preload_factor"):
        w = dataclasses.replace(w, initial_stress_Pa=w.initial_stress_Pa * float(scenario.preload_factor))
    return SimulatedRig(w, r, seed=seed), w, r


def scenario_target(scenario: DictConfig, stroke_mm: float, rate: float, seed: int, duration_scale: float = 1.0) -> np.ndarray:
    """The target trajectory (mm) of a scenario: its generator, with levels given as fractions of the stroke.
    A scenario's own ``seed`` (e.g. the tuning scenario's) wins over ``seed``."""
    seed = int(scenario.get("seed", seed))
    kw = {}
    for k, v in OmegaConf.to_container(scenario.get("levels_fraction_of_stroke") or {}).items():
        kw[k] = [x * stroke_mm for x in v] if isinstance(v, list) else v * stroke_mm
    generator = instantiate(scenario.target)
    target = generator(float(scenario.duration_s) * duration_scale, rate, np.random.default_rng(seed), **kw)
    stretch = float(scenario.get("time_stretch", 1.0))  # the same target played slower (control/tracking_gap.py)
    if stretch != 1.0:
        target = np.interp(np.arange(int(round(len(target) * stretch))) / stretch, np.arange(len(target)), target)
    return target


@dataclass
class WireContext:
    """What every run on one wire shares: the wire, its characterization data, the compiled C estimator, the
    monitor's calibration and the models fitted to the characterization data."""

    wire: object
    characterization: tuple[np.ndarray, np.ndarray]
    host: HostModel | None
    stroke_mm: float
    fitted: dict
    monitor_calibration: dict
    library: Path | None = None  # the estimator's host build, for processes that load their own copy
    feedforward_kind: str = "cubic"  # which feedforward fitted["feedforward"] is (inverse_scores.choose_feedforward)


def split_signals(processed_wire: Path, split: str) -> dict[str, np.ndarray]:
    table = pq.read_table(processed_wire / f"{split}.parquet", columns=["segment", "v_V", "i_mA", "d_mm"])
    return {name: table.column(name).to_numpy(zero_copy_only=False) for name in table.column_names}


def estimator_source(cfg: DictConfig, wire_name: str) -> str:
    """The wire's estimator source: ``aggregate`` retrains the NN10 of ``aggregate.wire`` only, so every other
    wire's self-sensing runs on the sweep's (crosswire's) export whatever ``closedloop.estimator_source`` says."""
    c = cfg.closedloop
    if c.estimator_source not in ("sweep", "aggregate"):
        raise ConfigError(f"unknown closedloop.estimator_source '{c.estimator_source}'; choices: sweep, aggregate")
    return "aggregate" if c.estimator_source == "aggregate" and wire_name == c.aggregate_wire else "sweep"


def estimator_models_dir(cfg: DictConfig, wire_name: str) -> Path:
    """Where the wire's closed-loop estimator comes from: ``sweep``, the Table 1 sweep's export (``paths.models``);
    ``aggregate``, the NN10 that the aggregate stage retrained on closed-loop data (``aggregate_models_dir``)."""
    if estimator_source(cfg, wire_name) == "sweep":
        return Path(cfg.paths.models)
    return under_root(cfg, cfg.closedloop.aggregate_models_dir)


def monitor_calibration(cfg: DictConfig, wire_name: str, rig0, spec: dict) -> dict:
    """The monitor's ranges and second estimate, from the estimator's own training data (the characterization
    splits for the sweep's NN10; with them the closed-loop logs for the aggregate's), margins from validation."""
    c, m = cfg.closedloop, cfg.closedloop.monitor
    data = Path(cfg.paths.processed) / wire_name
    if estimator_source(cfg, wire_name) != "sweep":
        data = estimator_models_dir(cfg, wire_name) / "processed" / wire_name
    if not (data / "train.parquet").exists():
        raise SmasenseError(f"{data}: no training data of the estimator (run the aggregate stage first, "
                            "or closedloop.estimator_source=sweep)")
    threshold_mA = float(spec["low_current"]["threshold_mA"])
    # the second estimate's thermal filter: the wire's own time constant (heat capacity / convective conductance)
    wire = wire_from_config(cfg.wires[wire_name], ambient_C=rig0.ambient_C)
    calibration = calibrate(split_signals(data, "train"), split_signals(data, "val"), rig0.dt_s,
                            float(m.filter_tau_s), threshold_mA, float(m.calibration_quantile),
                            float(m.slow_filter_tau_s), thermal_tau_s=wire.thermal_time_constant_s,
                            hysteresis_intervals=int(m.hysteresis_intervals),
                            tolerance_quantile=float(m.tolerance_quantile))
    return {**calibration, "sensing_threshold_mA": threshold_mA, "data": str(data)}


def calibration_summary(calibration: dict) -> dict:
    """The monitor's calibration for the report: the hysterons' thresholds and weights as their count."""
    h = calibration.get("hysteresis")
    return {**calibration, "hysteresis": None if not h else
            {"thermal_tau_s": h["thermal_tau_s"], "hysterons": len(h["weights_mm"])}}


def load_wire(cfg: DictConfig, wire_name: str, rig0, build_dir: Path | None) -> WireContext:
    """The wire's context; ``build_dir`` None: no estimator (laser-only runs, e.g. data collection and tuning)."""
    c = cfg.closedloop
    processed = Path(cfg.paths.processed) / wire_name
    wire = wire_from_config(cfg.wires[wire_name], ambient_C=rig0.ambient_C)
    train = split_signals(processed, "train")
    i_char, d_char = train["i_mA"], train["d_mm"]
    library = estimator_library(cfg, wire_name, build_dir) if build_dir is not None else None
    host = load_estimator(cfg, library) if library is not None else None
    spec = load_spec(processed)
    # the monitor watches a self-sensing loop: without an estimator there is none to calibrate
    calibration = monitor_calibration(cfg, wire_name, rig0, spec) if build_dir is not None else {}
    feedforward, kind = inverse_scores.choose_feedforward(
        str(cfg.controllers.pi_feedforward.feedforward), train,
        split_signals(processed, judge_split(cfg.baselines)), cfg.baselines)
    return WireContext(wire, (i_char, d_char), host, float(np.nanpercentile(d_char, 99.9)),
                       {"feedforward": feedforward}, calibration, library, kind)


def estimator_library(cfg: DictConfig, wire_name: str, build_dir: Path) -> Path:
    """The wire's exported C estimator (``closedloop.estimator``) built as a shared library in ``build_dir``."""
    c = cfg.closedloop
    source = estimator_models_dir(cfg, wire_name) / "exports" / wire_name / c.estimator / "c" / f"sma_{c.estimator}.c"
    if not source.exists():
        raise SmasenseError(f"{source.parent.parent}: no exported C estimator (run the "
                            f"{'aggregate' if estimator_source(cfg, wire_name) == 'aggregate' else 'export'} stage first, "
                            f"or closedloop.estimator_source=sweep|aggregate)")
    return compile_shared(source, build_dir / f"{wire_name}.so")


def load_estimator(cfg: DictConfig, library: Path) -> HostModel:
    """The estimator's streaming API from its host build (each process loads its own)."""
    return HostModel(library, f"sma_{cfg.closedloop.estimator}", 10, 2)


def estimator_host(cfg: DictConfig, wire_name: str, build_dir: Path) -> HostModel:
    """The wire's exported C estimator, built in ``build_dir`` and loaded."""
    return load_estimator(cfg, estimator_library(cfg, wire_name, build_dir))


def build_monitor(m: DictConfig, ctx: WireContext, wire, dt_s: float, sensing_mA: float) -> PlausibilityMonitor:
    """The monitor of a self-sensing run: its calibrated ranges and second estimate, and its fallback."""
    cal = ctx.monitor_calibration
    return PlausibilityMonitor(tuple(cal["R_range_ohm"]), tuple(cal["P_range_W"]), float(m.max_rate_mm_per_s),
                               sensing_mA, float(m.holdoff_s), dt_s, min_current_mA=cal["sensing_threshold_mA"],
                               d_range_mm=tuple(cal["d_range_mm"]), max_stale_s=float(m.max_stale_s),
                               filter_tau_s=float(m.filter_tau_s), slow_filter_tau_s=float(m.slow_filter_tau_s),
                               linear=tuple(cal["linear"]), linear_tolerance_mm=cal["linear_tolerance_mm"],
                               hysteresis=cal.get("hysteresis"), debounce_s=float(m.debounce_s),
                               fallback_feedforward=tuple(float(x) for x in ctx.fitted["feedforward"]),
                               fallback_max_mA=wire.current_max_mA, fallback=str(m.fallback))


def controller_config(cfg: DictConfig, name: str, gain_set: str, tuned: dict | None) -> DictConfig:
    """The controller's config with the seed's gains (conf/controller/) or the tuned ones laid over them."""
    if name not in cfg.controllers:
        raise ConfigError(f"unknown controller '{name}'; choices: {', '.join(cfg.controllers)}")
    base = cfg.controllers[name]
    if gain_set == "seed":
        return base
    if gain_set == "tuned":
        if not tuned or name not in tuned:
            raise ConfigError(f"no tuned gains for '{name}' in {cfg.closedloop.tuned_gains_file} (run the tune stage)")
        return OmegaConf.merge(base, tuned[name]["gains"])
    raise ConfigError(f"unknown gain set '{gain_set}'; choices: seed, tuned")


def under_root(cfg: DictConfig, path: str) -> Path:
    """A pipeline parameter's path: relative ones are under ``paths.root``."""
    p = Path(path)
    return p if p.is_absolute() else Path(cfg.paths.root) / p


def load_tuned_gains(cfg: DictConfig) -> dict | None:
    if "tuned" not in cfg.closedloop.gain_sets:
        return None
    path = under_root(cfg, cfg.closedloop.tuned_gains_file)
    if not path.exists():
        raise SmasenseError(f"{path}: no tuned gains (run the tune stage, or closedloop.gain_sets=[seed])")
    return yaml.safe_load(path.read_text())


@dataclass(frozen=True)
class Job:
    wire: str
    scenario: str
    controller: str
    feedback: str
    gains: str


def jobs_of(c: DictConfig) -> list[Job]:
    """Every run of the stage: all controllers and scenarios on the main wire, the paper's on the others."""
    jobs = []
    for wire_name in c.wires:
        main = wire_name == c.main_wire
        for scen_name in (c.scenarios if main else c.all_wire_scenarios):
            for ctl in (c.controllers if main else c.all_wire_controllers):
                for gains in c.gain_sets:
                    if gains == "seed" and len(c.gain_sets) > 1 and c.seed_gain_scenarios is not None \
                            and scen_name not in c.seed_gain_scenarios:
                        continue  # beside tuned gains, the seeds' gains on a few scenarios (the stage's time)
                    jobs.extend(Job(wire_name, scen_name, ctl, fb, gains) for fb in c.feedback)
    return jobs


def check_names(cfg: DictConfig, jobs: list[Job]) -> None:
    """Unknown names stop the stage before any work, with the valid choices."""
    for group, names in (("scenarios", {j.scenario for j in jobs}), ("controllers", {j.controller for j in jobs}),
                         ("wires", {j.wire for j in jobs})):
        unknown = sorted(names - set(cfg[group]))
        if unknown:
            raise ConfigError(f"unknown {group[:-1]} {', '.join(unknown)}; choices: {', '.join(cfg[group])}")


def simulate_job(cfg: DictConfig, ctx: WireContext, rig0, job: Job, tuned: dict | None, **run_kw) -> tuple[dict, dict]:
    """One closed-loop run; returns the runner's traces and the run's setting (rig, target, monitor)."""
    c = cfg.closedloop
    scenario = cfg.scenarios[job.scenario]
    rig, w, r = scenario_rig(ctx.wire, rig0, scenario, seed=int(c.seed))
    card = run_card(w, r, RunSpec(job.wire, "test", 1.0), {"_target_": "closedloop"}, int(c.seed))
    target = scenario_target(scenario, ctx.stroke_mm, r.sample_rate_Hz, int(c.seed), float(c.duration_scale))
    sensing = sensing_current_mA(c, job.feedback)
    controller = build_controller(job.controller, controller_config(cfg, job.controller, job.gains, tuned), w, r.dt_s,
                                  ctx.characterization, ctx.stroke_mm, ctx.fitted, i_min_mA=sensing)
    monitor = build_monitor(c.monitor, ctx, w, r.dt_s, sensing) if job.feedback == "self_sensing" else None
    disturbance = scenario.get("disturbance")
    feedforward = ctx.fitted["feedforward"]
    timer = JitExcludingTimer().start()  # a loop's first run compiles it: that time is reported apart
    out = run_closed_loop(rig, controller, target, job.feedback, ctx.host, monitor, card, warmup_s=float(c.warmup_s),
                          warmup_current_mA=max(sensing, float(np.polyval(feedforward, float(target[0])))),
                          disturbance=(int(disturbance.at_s * c.duration_scale * r.sample_rate_Hz), ph.P_FPRE,
                                       rig.params[ph.P_FPRE] * float(disturbance.preload_factor))
                          if disturbance else None, **run_kw)
    timer.stop()
    out["wall_s"], out["jit_compile_s"] = timer.run_s, timer.jit_s
    return out, {"wire": w, "rig": r, "card": card, "scenario": scenario, "target": target}


def score_run(job: Job, out: dict, setting: dict, warmup_s: float) -> dict:
    """The row of one run: tracking against the true displacement, the estimate's error, safety, the monitor."""
    w, r = setting["wire"], setting["rig"]
    m = tracking_metrics(out["target_mm"], out["true_mm"])
    est = tracking_metrics(out["true_mm"], out["estimate_mm"])
    row = {"wire": job.wire, "scenario": job.scenario, "controller": job.controller, "feedback": job.feedback,
           "gains": job.gains, **m, "estimate_rmse_mm": est["rmse_mm"],
           "static_error_mm": static_error_after_holds(out["target_mm"], out["true_mm"], r.sample_rate_Hz),
           "max_current_mA": float(out["current_mA"].max()), "min_current_mA": float(out["current_mA"].min()),
           "max_temperature_C": float(out["T_C"].max()), "temperature_limit_C": w.max_temperature_C,
           "monitor_flags": int(out["monitor_flags"]), "fallback_ticks": int(out["fallback"].sum()),
           "realtime_factor": (len(out["target_mm"]) + warmup_s * r.sample_rate_Hz) / r.sample_rate_Hz / out["wall_s"],
           "jit_compile_s": out["jit_compile_s"]}
    if job.feedback == "self_sensing":
        counts = detector_counts(out["estimate_mm"], out["true_mm"], out["fallback"])
        row.update({"monitor_counts": counts, **detector_rates(counts), "monitor_checks": out["monitor_checks"]})
    if setting["scenario"].get("step_metrics"):
        row.update(step_metrics(out["target_mm"], out["true_mm"], r.sample_rate_Hz))
    return row


def fit_controller_models(cfg: DictConfig, ctx: WireContext, rig0, controllers) -> None:
    """Fit the named controllers' models of the characterization data (feedforward, NN inverse, Preisach
    inverse) into ``ctx.fitted`` once, here, so parallel jobs share them instead of each fitting its own."""
    for name in controllers:
        build_controller(name, controller_config(cfg, name, "seed", None), ctx.wire, rig0.dt_s,
                         ctx.characterization, ctx.stroke_mm, ctx.fitted)


def run_jobs(cfg: DictConfig, ctx: WireContext, rig0, jobs: list[Job], tuned: dict | None,
             figures_dir: Path | None) -> list[tuple[dict, Path | None]]:
    """Simulate and score one wire's ``jobs`` here, one after another: ``(row, figure or None)`` per job. The
    estimator comes from ``ctx.library`` (a loaded library does not cross processes: each loads its own)."""
    from smasense.control import figures

    c = cfg.closedloop
    if ctx.library is not None:
        ctx = dataclasses.replace(ctx, host=load_estimator(cfg, ctx.library))
    results = []
    for job in jobs:
        out, setting = simulate_job(cfg, ctx, rig0, job, tuned)
        row = score_run(job, out, setting, float(c.warmup_s))
        figure = None
        if figures_dir is not None and job.scenario in c.plot_scenarios:
            figure = figures.tracking(out, setting["rig"].sample_rate_Hz, figures_dir /
                                      f"{job.wire}_{job.scenario}_{job.controller}_{job.feedback}_{job.gains}.png",
                                      f"{job.wire} {job.scenario}: {job.controller} ({job.gains} gains), "
                                      f"{job.feedback} feedback", row)
        results.append((row, figure))
    return results


def job_chunks(jobs: list[Job], n_jobs: int, chunks_per_job: int = 4) -> list[list[Job]]:
    """``jobs`` in contiguous chunks of one wire each (their order kept), about ``chunks_per_job`` per worker so
    the workers stay busy to the end and the progress bar moves."""
    size = max(1, -(-len(jobs) // (max(1, n_jobs) * chunks_per_job)))
    chunks: list[list[Job]] = []
    for job in jobs:
        if not chunks or len(chunks[-1]) >= size or chunks[-1][0].wire != job.wire:
            chunks.append([])
        chunks[-1].append(job)
    return chunks


def run_key(wire: str, scenario: str, controller: str, feedback: str, gains: str) -> str:
    """``wire.scenario.controller.feedback`` (seed gains) or ``....tuned``: the run's name in MLflow and DVC."""
    return ".".join([wire, scenario, controller, feedback] + ([] if gains == "seed" else [gains]))


def summarize(rows: list[dict]) -> dict:
    """The per-run RMSE keyed as in MLflow (`dvc metrics show` flattens dicts, not lists) and the monitor pooled."""
    return {"runs": rows, "rmse_mm": {run_key(r["wire"], r["scenario"], r["controller"], r["feedback"], r["gains"]):
                                      r["rmse_mm"] for r in rows},
            "monitor": detector_summary([r["monitor_counts"] for r in rows if "monitor_counts" in r]),
            "paper_table2": PAPER_TABLE2}


def run_stage(cfg: DictConfig) -> dict:
    from smasense.control import figures
    from smasense.tracking.mlflow_utils import log_processed_datasets, stage_run

    c = cfg.closedloop
    rig0 = rig_from_config(cfg.rig)
    reports = Path(cfg.paths.reports)
    jobs = jobs_of(c)
    check_names(cfg, jobs)
    judge_split(cfg.baselines)  # before any work
    tuned = load_tuned_gains(cfg)
    rows, plots, contexts = [], [], {}
    with tempfile.TemporaryDirectory() as tmp, stage_run(cfg.tracking, run_name="closedloop",
                                                         params=stage_params(cfg),
                                                         tags={"stage": "closedloop", "wire": ",".join(c.wires),
                                                               "architecture": str(c.estimator)}) as mlf:
        for wire_name in dict.fromkeys(job.wire for job in jobs):  # every context built (and fitted) here, once
            contexts[wire_name] = load_wire(cfg, wire_name, rig0, Path(tmp))
            fit_controller_models(cfg, contexts[wire_name], rig0, {j.controller for j in jobs if j.wire == wire_name})
            # the inverse models have no run of their own: what they were fitted on, on the stage's run
            log_processed_datasets(mlf, Path(cfg.paths.processed) / wire_name, f"{wire_name}-inverse-models")
        chunks = job_chunks(jobs, int(c.n_jobs))
        done = map_jobs(run_jobs, [(cfg, dataclasses.replace(contexts[chunk[0].wire], host=None), rig0, chunk, tuned,
                                    reports / "figures" / "closedloop") for chunk in chunks], int(c.n_jobs),
                        progress="closed loop")
        for job, (row, figure) in zip(jobs, (r for chunk in done for r in chunk)):
            rows.append(row)
            if figure is not None:
                plots.append(figure)
            if mlf:
                key = run_key(job.wire, job.scenario, job.controller, job.feedback, job.gains)
                mlf.log_metrics({f"{key}.{k}": v for k, v in row.items() if isinstance(v, float) and np.isfinite(v)})
        result = summarize(rows)
        if c.get("tracking_gap") and c.main_wire in contexts:
            result["tracking_gap"] = tracking_gap.explain(cfg, contexts[c.main_wire], rig0, tuned)
        result["monitor_calibration"] = {w: calibration_summary(ctx.monitor_calibration) for w, ctx in contexts.items()}
        result["estimator_source"] = {w: estimator_source(cfg, w) for w in contexts}
        result["inverse_models"] = {w: inverse_scores.score_fitted(  # beside trivial baselines, held-out data
            ctx.fitted, split_signals(Path(cfg.paths.processed) / w, "train"),
            split_signals(Path(cfg.paths.processed) / w, str(cfg.baselines.judge_split)), cfg.baselines,
            ctx.feedforward_kind) for w, ctx in contexts.items()}
        atomic_write_bytes(reports / "closed_loop.json", json.dumps(result, indent=2).encode())
        atomic_write_bytes(reports / "closed_loop.md", (figures.markdown(result, c.main_wire) + "\n" + inverse_scores.markdown(
            result["inverse_models"], inverse_scores.failed_fits(result["inverse_models"]))
            + ("\n" + tracking_gap.markdown(result["tracking_gap"]) if "tracking_gap" in result else "")).encode())
        if mlf:
            mlf.log_artifact(str(reports / "closed_loop.md"))
            for p in plots:
                mlf.log_artifact(str(p), artifact_path="figures")
    inverse_scores.check(result["inverse_models"], cfg.baselines, reports / "closed_loop.md")
    return result
