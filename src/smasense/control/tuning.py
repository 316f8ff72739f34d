"""The ``tune`` stage: each controller's gains tuned for this plant with Optuna (TPE, in-memory storage).

The objective is the tracking RMSE against the true displacement with laser feedback on the tuning scenario
(``tune.scenario``), on the tuning wire. The stage sees that scenario only: it refuses one the closed-loop
stage evaluates on, and the objective runs on a copy of the config that holds no other scenario. The first
trial of every study is the seed's gains (conf/controller/), so the tuned gains are never worse than the
seed's on the tuning scenario. Result: ``closedloop.tuned_gains_file`` (gains in conf/controller/ units, read
by the closed loop's ``tuned`` gain set) and ``reports/tune.json``.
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


def tune_controller(view: DictConfig, ctx, rig0, name: str, n_trials: int, seed: int) -> dict:
    """One Optuna study; returns the best gains and the RMSE of the seed's and the tuned gains."""
    import optuna

    from smasense.control.stage import Job, simulate_job

    t = view.tune
    space = t.search_space[name]
    seed_gains = {k: float(view.controllers[name][k]) for k in space}

    def objective(trial) -> float:
        gains = trial_gains(trial, space)
        out, setting = simulate_job(view, ctx, rig0, Job(t.wire, t.scenario, name, "laser", "tuned"),
                                    {name: {"gains": gains}})
        rmse = tracking_metrics(out["target_mm"], out["true_mm"])["rmse_mm"]
        hot = bool(out["T_C"].max() >= setting["wire"].max_temperature_C)
        trial.set_user_attr("rmse_mm", float(rmse) if np.isfinite(rmse) else None)  # the objective adds a penalty
        trial.set_user_attr("over_temperature", hot)
        if not np.isfinite(rmse):
            return float("inf")
        return rmse + (float(t.temperature_penalty_mm) if hot else 0.0)

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=seed))
    study.enqueue_trial(seed_gains)
    study.optimize(objective, n_trials=n_trials)
    return {"gains": {k: float(v) for k, v in study.best_params.items()},
            "seed_gains": seed_gains,
            # the tracking RMSE itself (None where the run diverged), and whether the wire overheated: the
            # objective's temperature penalty stays out of every figure called RMSE
            "tuning_rmse_mm": study.best_trial.user_attrs["rmse_mm"],
            "tuning_over_temperature": study.best_trial.user_attrs["over_temperature"],
            "seed_tuning_rmse_mm": study.trials[0].user_attrs["rmse_mm"],
            "seed_tuning_over_temperature": study.trials[0].user_attrs["over_temperature"],
            "n_trials": len(study.trials), "scenario": t.scenario, "wire": t.wire}


def run_stage(cfg: DictConfig) -> dict:
    from smasense.control.stage import load_wire, under_root
    from smasense.tracking.mlflow_utils import stage_run

    view = tuning_view(cfg)
    t = view.tune
    rig0 = rig_from_config(cfg.rig)
    ctx = load_wire(view, t.wire, rig0, None)  # laser feedback: no estimator
    result = {}
    with stage_run(cfg.tracking, run_name="tune", params=stage_params(cfg),
                   tags={"stage": "tune", "wire": t.wire}) as mlf:
        # one study per controller, independent and seeded: side by side on the cores, the same results
        studies = map_jobs(tune_controller, [(view, ctx, rig0, name, int(t.n_trials), int(t.seed) + i)
                                             for i, name in enumerate(t.controllers)], int(t.n_jobs))
        for name, study in zip(t.controllers, studies):
            result[name] = study
            rmse = {k: result[name][k] for k in ("tuning_rmse_mm", "seed_tuning_rmse_mm")}
            log.info("%s: tuning-scenario RMSE %s mm (seed gains %s)", name, rmse["tuning_rmse_mm"],
                     rmse["seed_tuning_rmse_mm"])
            if mlf:
                mlf.log_metrics({f"{name}.{k}": v for k, v in rmse.items() if v is not None})
        out = under_root(cfg, cfg.closedloop.tuned_gains_file)
        atomic_write_bytes(out, yaml.safe_dump(result, sort_keys=False).encode())
        atomic_write_bytes(Path(cfg.paths.reports) / "tune.json", json.dumps(result, indent=2).encode())
    return result



