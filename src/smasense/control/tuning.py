"""The ``tune`` stage: each controller's gains tuned for this plant with Optuna (TPE, in-memory storage).

The objective is the tracking RMSE against the true displacement on the tuning scenario (``tune.scenario``),
on the tuning wire, with the feedback ``tune.feedback``:

- ``self_sensing`` (the default): the trial runs the loop exactly as the closed loop's self-sensing run does,
  on the exported C estimator with the plausibility monitor and its fallback, so the gains are scored by what
  the wire really does when the loop follows the estimate. Gains tuned on the laser alone were measured to
  drive the wire where the estimate is poor (high gains feed the estimate's error and noise back into the
  current, a spectrum the estimator was not trained on: in the closed loop's report of 786a83e, estimate RMSE
  0.05-0.14 mm under laser-tuned gains against 0.01-0.03 mm under the seeds'). Tuning in the loop chooses gains the
  estimate can follow; their laser-feedback RMSE on the tuning scenario is reported beside
  (``laser_tuning_rmse_mm``).
- ``laser``: laser feedback only (no estimator needed), the former objective.

The stage sees the tuning scenario only: it refuses one the closed-loop stage evaluates on, and the objective
runs on a copy of the config that holds no other scenario. The first trial of every study is the seed's gains
(conf/controller/), so the tuned gains are never worse than the seed's on the tuning scenario. Result:
``closedloop.tuned_gains_file`` (gains in conf/controller/ units, read by the closed loop's ``tuned`` gain
set) and ``reports/tune.json``.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import yaml
from omegaconf import DictConfig, open_dict

from smasense.config import stage_params
from smasense.control.metrics import tracking_metrics
from smasense.errors import ConfigError
from smasense.util.io import atomic_write_bytes
from smasense.util.parallel import map_jobs
from smasense.rig.params import rig_from_config

log = logging.getLogger(__name__)

FEEDBACKS = ("laser", "self_sensing")  # tune.feedback: what the trials' loop runs on (module docstring)


def tuning_view(cfg: DictConfig) -> DictConfig:
    """A copy of ``cfg`` whose only scenario is the tuning scenario; ConfigError if that one is also an
    evaluation scenario of the closed loop (tuning on it would grade the gains on their own training data)."""
    t = cfg.tune
    if t.scenario not in cfg.scenarios:
        raise ConfigError(f"unknown tuning scenario '{t.scenario}'; choices: {', '.join(cfg.scenarios)}")
    evaluated = {*cfg.closedloop.scenarios, *cfg.closedloop.all_wire_scenarios}
    if t.scenario in evaluated:
        raise ConfigError(f"tune.scenario '{t.scenario}' is one the closed loop evaluates on "
                          f"(closedloop.scenarios); tune on a scenario of its own")
    if t.feedback not in FEEDBACKS:
        raise ConfigError(f"unknown tune.feedback '{t.feedback}'; choices: {', '.join(FEEDBACKS)}")
    for name in t.controllers:
        if name not in cfg.controllers:
            raise ConfigError(f"unknown controller '{name}'; choices: {', '.join(cfg.controllers)}")
        if name not in t.search_space:
            raise ConfigError(f"tune.search_space has no entry for '{name}'")
    view = cfg.copy()
    with open_dict(view):
        view.scenarios = {t.scenario: cfg.scenarios[t.scenario]}
        view.closedloop.duration_scale = t.duration_scale
    return view


def trial_gains(trial, space: DictConfig) -> dict[str, float]:
    return {name: trial.suggest_float(name, float(b.low), float(b.high), log=bool(b.get("log", False)))
            for name, b in space.items()}


def tune_controller(view: DictConfig, ctx, rig0, name: str, n_trials: int, seed: int,
                    build_dir: Path | None = None) -> dict:
    """One Optuna study; returns the best gains and the RMSE of the seed's and the tuned gains.

    With ``tune.feedback`` self_sensing, ``ctx`` carries the monitor's calibration and the worker builds its own
    C estimator in ``build_dir`` (a loaded library does not cross processes)."""
    import dataclasses

    import optuna

    from smasense.control.stage import Job, estimator_host, simulate_job

    t = view.tune
    feedback = str(t.feedback)
    space = t.search_space[name]
    seed_gains = {k: float(view.controllers[name][k]) for k in space}
    if feedback == "self_sensing":
        build_dir.mkdir(parents=True, exist_ok=True)
        ctx = dataclasses.replace(ctx, host=estimator_host(view, t.wire, build_dir))

    def run(gains: dict, fb: str) -> tuple[float, bool, float]:
        """(tracking RMSE against the true displacement, overheated, the estimate's RMSE) of one run."""
        out, setting = simulate_job(view, ctx, rig0, Job(t.wire, t.scenario, name, fb, "tuned"),
                                    {name: {"gains": gains}})
        rmse = tracking_metrics(out["target_mm"], out["true_mm"])["rmse_mm"]
        est = tracking_metrics(out["true_mm"], out["estimate_mm"])["rmse_mm"] if fb == "self_sensing" else np.nan
        return rmse, bool(out["T_C"].max() >= setting["wire"].max_temperature_C), est

    def objective(trial) -> float:
        rmse, hot, est = run(trial_gains(trial, space), feedback)
        trial.set_user_attr("rmse_mm", float(rmse) if np.isfinite(rmse) else None)  # the objective adds a penalty
        trial.set_user_attr("over_temperature", hot)
        trial.set_user_attr("estimate_rmse_mm", float(est) if np.isfinite(est) else None)
        if not np.isfinite(rmse):
            return float("inf")
        return rmse + (float(t.temperature_penalty_mm) if hot else 0.0)

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=seed))
    study.enqueue_trial(seed_gains)
    study.optimize(objective, n_trials=n_trials)
    best, first = study.best_trial, study.trials[0]
    gains = {k: float(v) for k, v in study.best_params.items()}
    result = {"gains": gains, "seed_gains": seed_gains, "feedback": feedback,
              # the tracking RMSE itself (None where the run diverged), and whether the wire overheated: the
              # objective's temperature penalty stays out of every figure called RMSE
              "tuning_rmse_mm": best.user_attrs["rmse_mm"],
              "tuning_over_temperature": best.user_attrs["over_temperature"],
              "seed_tuning_rmse_mm": first.user_attrs["rmse_mm"],
              "seed_tuning_over_temperature": first.user_attrs["over_temperature"],
              "n_trials": len(study.trials), "scenario": t.scenario, "wire": t.wire}
    if feedback == "self_sensing":
        # the tuned gains with the laser, on the same scenario: what self-sensing costs against the sensor
        laser = run(gains, "laser")[0]
        result.update({"tuning_estimate_rmse_mm": best.user_attrs["estimate_rmse_mm"],
                       "seed_tuning_estimate_rmse_mm": first.user_attrs["estimate_rmse_mm"],
                       "laser_tuning_rmse_mm": float(laser) if np.isfinite(laser) else None})
    return result


def run_stage(cfg: DictConfig) -> dict:
    import dataclasses
    import tempfile

    from smasense.control.stage import load_wire, monitor_calibration, under_root
    from smasense.features.preprocess import load_spec
    from smasense.tracking.mlflow_utils import stage_run

    view = tuning_view(cfg)
    t = view.tune
    rig0 = rig_from_config(cfg.rig)
    ctx = load_wire(view, t.wire, rig0, None)  # the estimator is built in each worker (tune_controller)
    if t.feedback == "self_sensing":  # the monitor of the self-sensing trials, as the closed loop calibrates it
        ctx = dataclasses.replace(ctx, monitor_calibration=monitor_calibration(
            view, t.wire, rig0, load_spec(Path(view.paths.processed) / t.wire)))
    result = {}
    with tempfile.TemporaryDirectory() as tmp, stage_run(cfg.tracking, run_name="tune", params=stage_params(cfg),
                                                         tags={"stage": "tune", "wire": t.wire}) as mlf:
        # one study per controller, independent and seeded: side by side on the cores, the same results
        studies = map_jobs(tune_controller, [(view, ctx, rig0, name, int(t.n_trials), int(t.seed) + i,
                                              Path(tmp) / name) for i, name in enumerate(t.controllers)],
                           int(t.n_jobs), progress="tune: one study per controller")
        for name, study in zip(t.controllers, studies):
            result[name] = study
            rmse = {k: result[name][k] for k in ("tuning_rmse_mm", "seed_tuning_rmse_mm", "laser_tuning_rmse_mm",
                                                 "tuning_estimate_rmse_mm") if k in result[name]}
            log.info("%s: tuning-scenario RMSE %s mm (%s feedback; seed gains %s)", name, rmse["tuning_rmse_mm"],
                     t.feedback, rmse["seed_tuning_rmse_mm"])
            if mlf:
                mlf.log_metrics({f"{name}.{k}": v for k, v in rmse.items() if v is not None})
        out = under_root(cfg, cfg.closedloop.tuned_gains_file)
        atomic_write_bytes(out, yaml.safe_dump(result, sort_keys=False).encode())
        atomic_write_bytes(Path(cfg.paths.reports) / "tune.json", json.dumps(result, indent=2).encode())
    return result
