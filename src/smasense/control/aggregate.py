"""The ``aggregate`` stage: closed-loop data aggregation for the self-sensing model.

The estimator was trained on characterization currents; under a controller the wire sees other currents
(holds, steps, chatter near the sensing floor). Each round:

1. collect: every controller in ``aggregate.controllers`` runs with laser feedback on the simulated rig over
   collection targets (their own random stream, ``aggregate.seed``, never a closed-loop scenario's), with the
   self-sensing saturation floor (the currents a self-sensing loop would command);
2. write each run as a raw rig log (ADC counts) with its run card (``source: closed_loop``, the controller),
   split ``train`` only, into ``aggregate.raw_dir/<wire>/``;
3. ingest (the normal ingest) the wire's characterization logs plus every closed-loop log collected so far,
   preprocess, retrain NN10, export it to C;
4. evaluate: every controller with self-sensing feedback over the closed loop's scenarios.

Round 0 evaluates the pipeline's own NN10 (``paths.models/exports``). ``reports/aggregate.json`` holds the
estimate error per controller per round; the last round's model stays under ``aggregate.models_dir``.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import shutil
import tempfile
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf, open_dict

from smasense.config import compose_config, stage_params
from smasense.errors import ConfigError
from smasense.features.preprocess import load_spec
from smasense.logs.writer import write_run
from smasense.util.io import atomic_write_bytes
from smasense.util.parallel import map_jobs
from smasense.rig.model import SimulatedRig
from smasense.rig.params import rig_from_config
from smasense.rig.simulate import RunSpec, run_card

log = logging.getLogger(__name__)


def check_disjoint(cfg: DictConfig) -> None:
    """Collection targets come from a stream no evaluation or tuning target uses."""
    a = cfg.aggregate
    used = {int(cfg.closedloop.seed), *(int(s.seed) for s in cfg.scenarios.values() if s.get("seed") is not None)}
    if int(a.seed) in used:
        raise ConfigError(f"aggregate.seed {a.seed} is a seed of the closed-loop or tuning targets; the collection "
                          "targets must be disjoint from them")
    for name in a.controllers:
        if name not in cfg.controllers:
            raise ConfigError(f"unknown controller '{name}'; choices: {', '.join(cfg.controllers)}")


def collection_target(a: DictConfig, stroke_mm: float, rate_Hz: float, round_index: int, controller_index: int,
                      run_index: int) -> np.ndarray:
    """A collection target: the training-only generator of ``aggregate.target``, from its own random stream."""
    from smasense.control.stage import scenario_target

    seq = np.random.SeedSequence([int(a.seed), round_index, controller_index, run_index])
    scenario = OmegaConf.create({"target": a.target, "levels_fraction_of_stroke": a.levels_fraction_of_stroke,
                                 "duration_s": float(a.run_s), "seed": int(seq.generate_state(1)[0])})
    return scenario_target(scenario, stroke_mm, rate_Hz, 0)


def collect_round(cfg: DictConfig, ctx, rig0, round_index: int, raw_dir: Path) -> list[str]:
    """Step 1-2: the closed-loop runs of one round, written as raw logs; returns their run ids. The runs are
    independent (each its own target and noise stream): side by side on ``aggregate.n_jobs`` cores."""
    a = cfg.aggregate
    runs = [(cfg, ctx, rig0, round_index, ci, name, j, raw_dir)
            for ci, name in enumerate(a.controllers) for j in range(int(a.runs_per_controller))]
    return map_jobs(collect_run, runs, int(a.n_jobs), progress=f"aggregate round {round_index}: closed-loop runs")


def collect_run(cfg: DictConfig, ctx, rig0, round_index: int, ci: int, name: str, j: int, raw_dir: Path) -> str:
    """One laser-feedback run of controller ``name`` (index ``ci``) over its collection target, as a raw log."""
    from smasense.control.runner import run_closed_loop
    from smasense.control.stage import build_controller, controller_config, sensing_current_mA

    a, c = cfg.aggregate, cfg.closedloop
    floor = sensing_current_mA(c, "self_sensing")
    target = collection_target(a, ctx.stroke_mm, rig0.sample_rate_Hz, round_index, ci, j)
    controller = build_controller(name, controller_config(cfg, name, "seed", None), ctx.wire, rig0.dt_s,
                                  ctx.characterization, ctx.stroke_mm, ctx.fitted, i_min_mA=floor)
    noise_seed = np.random.SeedSequence([int(a.seed), round_index, ci, j, 1])
    spec = RunSpec(a.wire, "train", float(a.run_s) + float(c.warmup_s))
    card = run_card(ctx.wire, rig0, spec, {"_target_": "closed_loop"}, int(a.seed))
    card["source"] = "closed_loop"
    card["closed_loop"] = {"controller": name, "feedback": "laser", "round": round_index,
                           "sensing_min_current_mA": floor}
    out = run_closed_loop(SimulatedRig(ctx.wire, rig0, seed=noise_seed), controller, target, "laser",
                          None, None, card, warmup_s=float(c.warmup_s),
                          warmup_current_mA=max(floor, float(np.polyval(ctx.fitted["feedforward"], target[0]))),
                          record_adc=True)
    run_id = f"{a.wire}_closed_loop_r{round_index}_{name}_{j}"
    write_run(raw_dir / a.wire, run_id, out["v_adc"], out["i_adc"], out["laser_adc"], card)
    return run_id


def inner_config(cfg: DictConfig, name: str, overrides: list[str], groups: tuple[str, ...] = ()) -> DictConfig:
    """The config of stage ``name`` (its config ``groups`` chosen, e.g. ``model=nn10``) with this stage's pipeline
    parameters (whatever their source: DVC's params.yaml or command-line overrides) and ``overrides`` laid over
    it (paths, the wire, ...)."""
    inner = compose_config(name, list(groups))
    with open_dict(inner):
        for key in cfg:
            if key in inner and key not in ("paths", "tracking", "hydra", "pipeline_sections"):
                inner[key] = cfg[key]
    return OmegaConf.merge(inner, OmegaConf.from_dotlist(overrides))


def retrain(cfg: DictConfig, raw_dirs: list[Path], work: Path, models_dir: Path) -> dict:
    """Step 3: the normal ingest, preprocess, NN10 training and C export on the combined logs."""
    from smasense.export.stage import run_stage as export
    from smasense.features.preprocess import run_stage as preprocess
    from smasense.logs.ingest import run_stage as ingest
    from smasense.nets.train import train_one

    a = cfg.aggregate
    raw = work / "raw" / a.wire
    if raw.exists():
        shutil.rmtree(raw)
    raw.mkdir(parents=True)
    for folder in raw_dirs:  # the characterization logs and the closed-loop logs, side by side
        for f in folder.iterdir():
            (raw / f.name).symlink_to(f.resolve())
    common = [f"paths.root={cfg.paths.root}", f"paths.reference={cfg.paths.reference}", f"paths.raw={work / 'raw'}", f"paths.interim={work / 'interim'}",
              f"paths.processed={work / 'processed'}", f"paths.models={models_dir}", f"paths.reports={work / 'reports'}",
              "tracking.enabled=false"]
    ingest_report = ingest(inner_config(cfg, "ingest", [*common, f"ingest.wires=[{a.wire}]"]))
    spec = preprocess(inner_config(cfg, "preprocess", [*common, f"preprocess.wires=[{a.wire}]"]))
    train_one(inner_config(cfg, "train", [*common, "train.progress_bar=false"], (f"model={a.model}", f"wire={a.wire}")))
    fit = judge_retrained(cfg, models_dir / a.wire / a.model, work / "processed" / a.wire)
    export(inner_config(cfg, "export", [*common, f"export.wires=[{a.wire}]", f"export.models=[{a.model}]",
                                        "export.register=[]", "export.mcu.enabled=false"]))
    return {"ingest_files": ingest_report["totals"]["files"], "spec": spec, "fit": fit}


def judge_retrained(cfg: DictConfig, model_dir: Path, processed_wire: Path) -> dict:
    """The retrained model's RMSE beside the trivial baselines (training-mean constant, linear least squares)
    fitted on the same combined training split; a failed fit of a model the pipeline uses downstream
    (``baselines.required``) stops the stage before it is exported or evaluated."""
    from smasense.nets import baselines as bl
    from smasense.nets.judged import wire_baselines
    from smasense.nets.train import load_net

    net, card = load_net(model_dir)  # judged on its saved weights, re-evaluated (not the card's figure)
    m, b = card["metrics"], cfg.baselines
    fit = {"model": card["name"], **{f"{s}_rmse_mm": m.get(f"{s}_rmse_mm") for s in ("train", "val", "test")},
           **wire_baselines(processed_wire, model_dir, net, card, b)}
    if not fit["verdict"]["passed"]:
        split = fit["judged_on"]
        message = bl.failed_fit_message(f"aggregate: retrained {card['name']} on {card['wire']}", fit["judged_rmse_mm"],
                                        {k: v[split] for k, v in fit["baselines_rmse_mm"].items()},
                                        float(b.min_improvement), split)
        if card["name"] in b.required:
            raise bl.FailedFitError(f"{model_dir}: {message}")
        log.warning(message)
    return fit


def evaluate(cfg: DictConfig, models_dir: Path, processed_dir: Path, rig0, build: Path, ctx=None) -> dict:
    """Step 4: every controller on self-sensing over the closed loop's scenarios: the estimate error. The runs
    are independent: side by side on ``aggregate.n_jobs`` cores, each job with its own build of the estimator.
    ``ctx``: the wire's context without an estimator, when the caller has it (the training data are the same)."""
    from smasense.control.stage import fit_controller_models, load_wire, monitor_calibration

    a, c = cfg.aggregate, cfg.closedloop
    view = cfg.copy()
    with open_dict(view):
        view.paths.models, view.paths.processed = str(models_dir), str(processed_dir)
        view.closedloop.estimator_source = "sweep"  # the round's own export and training data, under paths
    if ctx is None:
        ctx = load_wire(view, a.wire, rig0, None)
    # load_wire without an estimator leaves the monitor out: calibrate it on the round's own training data
    ctx = dataclasses.replace(ctx, monitor_calibration=monitor_calibration(
        view, a.wire, rig0, load_spec(processed_dir / a.wire)))
    fit_controller_models(cfg, ctx, rig0, a.controllers)
    jobs = [(name, scen) for name in a.controllers for scen in c.scenarios]
    n_jobs = max(1, min(int(a.n_jobs), len(jobs)))
    chunks = [jobs[k::n_jobs] for k in range(n_jobs)]
    scored = map_jobs(evaluate_runs, [(view, ctx, rig0, chunk, build / f"job{k}") for k, chunk in enumerate(chunks)],
                      n_jobs, progress="aggregate: evaluation")
    rows = {(r["controller"], r["scenario"]): r for chunk in scored for r in chunk}
    per_controller = {}
    for name in a.controllers:
        own = [rows[name, scen] for scen in c.scenarios]
        per_controller[name] = {
            "estimate_rmse_mm": {r["scenario"]: r["estimate_rmse_mm"] for r in own},
            "estimate_rmse_mm_max": max(r["estimate_rmse_mm"] for r in own),
            "tracking_rmse_mm": {r["scenario"]: r["rmse_mm"] for r in own}}
    return per_controller


def evaluate_runs(view: DictConfig, ctx, rig0, jobs: list[tuple[str, str]], build: Path) -> list[dict]:
    """Self-sensing runs ``(controller, scenario)`` with the exported C estimator of ``view.paths.models``."""
    from smasense.control.stage import Job, estimator_host, score_run, simulate_job

    a, c = view.aggregate, view.closedloop
    build.mkdir(parents=True, exist_ok=True)
    ctx = dataclasses.replace(ctx, host=estimator_host(view, a.wire, build))
    rows = []
    for name, scen in jobs:
        job = Job(a.wire, scen, name, "self_sensing", "seed")
        out, setting = simulate_job(view, ctx, rig0, job, None)
        rows.append(score_run(job, out, setting, float(c.warmup_s)))
    return rows


def run_stage(cfg: DictConfig) -> dict:
    from smasense.control.stage import load_wire, under_root
    from smasense.tracking.mlflow_utils import stage_run

    check_disjoint(cfg)
    a = cfg.aggregate
    rig0 = rig_from_config(cfg.rig)
    raw_out, models_out = under_root(cfg, a.raw_dir), under_root(cfg, a.models_dir)
    for d in (raw_out, models_out):
        if d.exists():
            shutil.rmtree(d)
    (raw_out / a.wire).mkdir(parents=True)  # a declared output even when no round collects (rounds=0)
    rounds = []
    with tempfile.TemporaryDirectory() as tmp, stage_run(cfg.tracking, run_name="aggregate", params=stage_params(cfg),
                                                         tags={"stage": "aggregate", "wire": a.wire}) as mlf:
        work = Path(tmp)
        base_ctx = load_wire(cfg, a.wire, rig0, None)
        rounds.append({"round": 0, "closed_loop_runs": 0,
                       "controllers": evaluate(cfg, Path(cfg.paths.models), Path(cfg.paths.processed), rig0,
                                               work / "build0", ctx=base_ctx)})
        last_models = Path(cfg.paths.models)  # round 0: the pipeline's own model
        last_processed = Path(cfg.paths.processed)
        collected: list[str] = []
        for k in range(1, int(a.rounds) + 1):
            collected += collect_round(cfg, base_ctx, rig0, k, raw_out)
            round_models = work / f"models_{k}"
            info = retrain(cfg, [Path(cfg.paths.raw) / a.wire, raw_out / a.wire], work / f"round_{k}", round_models)
            counts = info["spec"][a.wire]["counts"]["train"]
            rounds.append({"round": k, "closed_loop_runs": len(collected), "ingested_files": info["ingest_files"],
                           "training_runs": counts["runs"], "training_samples": counts["samples"],
                           "retrained": info["fit"],
                           "controllers": evaluate(cfg, round_models, work / f"round_{k}" / "processed", rig0,
                                                   work / f"build{k}")})
            last_models, last_processed = round_models, work / f"round_{k}" / "processed"
            if mlf:
                mlf.log_metrics({f"round{k}.{n}.estimate_rmse_mm_max": v["estimate_rmse_mm_max"]
                                 for n, v in rounds[-1]["controllers"].items()})
        copy_model(last_models, models_out, a.wire, a.model)
        # the model's training data beside it: the closed loop calibrates its monitor on it
        shutil.copytree(last_processed / a.wire, models_out / "processed" / a.wire)
        result = {"wire": a.wire, "rounds": rounds}
        atomic_write_bytes(Path(cfg.paths.reports) / "aggregate.json", json.dumps(result, indent=2).encode())
    return result


def copy_model(models_root: Path, out: Path, wire: str, model: str) -> None:
    """The last round's model (its training output and its export) to ``out`` in the same layout:
    ``<wire>/<model>/`` and ``exports/<wire>/<model>/``; after round 0 that is the pipeline's own."""
    for part in (Path(wire) / model, Path("exports") / wire / model):
        shutil.copytree(models_root / part, out / part)
