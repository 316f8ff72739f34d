"""One way for every stage to talk to MLflow: the tracking URI, a stage run, params, figures.

The default store is ``sqlite:///<project root>/mlflow.db`` (MLflow 3.18 refuses the file store);
``MLFLOW_TRACKING_URI`` or the stage's ``tracking.tracking_uri`` override it. Absolute paths keep
queued DVC experiments and Hydra multirun children pointing at the same store.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import subprocess
from pathlib import Path
from typing import Any, Iterator, Mapping

from omegaconf import DictConfig, OmegaConf

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")


def tracking_uri(configured: str | None = None, root: Path | None = None) -> str:
    """``$MLFLOW_TRACKING_URI``, else ``configured``, else the SQLite store in ``root`` (the cwd)."""
    env = os.environ.get("MLFLOW_TRACKING_URI")
    if env:
        return env
    if configured:
        return configured
    root = Path(root or Path.cwd()).resolve()
    return f"sqlite:///{root / 'mlflow.db'}"


def flatten(cfg: Mapping | DictConfig, prefix: str = "") -> dict[str, Any]:
    """Nested config to ``{"a.b.c": value}`` (lists as their text), for ``mlflow.log_params``."""
    if isinstance(cfg, DictConfig):
        cfg = OmegaConf.to_container(cfg, resolve=True)
    out: dict[str, Any] = {}
    for key, value in cfg.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, f"{name}."))
        else:
            out[name] = str(value)[:6000]
    return out


def git_commit() -> str:
    """The checkout's commit (``unknown`` outside git): every run is tagged with it."""
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True,
                              timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def config_hash(cfg: Mapping | DictConfig) -> str:
    """A short hash of a resolved config: runs with equal hashes ran the same configuration."""
    if isinstance(cfg, DictConfig):
        cfg = OmegaConf.to_container(cfg, resolve=True)
    return hashlib.sha256(repr(sorted(flatten(cfg).items())).encode()).hexdigest()[:12]


def run_tags(params: Mapping | None) -> dict[str, str]:
    """The tags every run carries: the checkout's commit and the hash of the run's params."""
    return {"git_commit": git_commit(), **({"config_hash": config_hash(params)} if params else {})}


def experiment_id(client, name: str) -> str:
    """The id of experiment ``name``, created if missing.

    Parallel jobs (crosswire's trainings, a sweep's) may both find it missing; the one whose create loses the
    race reads the winner's.
    """
    from mlflow.exceptions import MlflowException

    exp = client.get_experiment_by_name(name)
    if exp:
        return exp.experiment_id
    try:
        return client.create_experiment(name)
    except MlflowException:
        exp = client.get_experiment_by_name(name)
        if exp is None:
            raise
        return exp.experiment_id


@contextlib.contextmanager
def stage_run(tracking_cfg: Mapping | DictConfig, run_name: str, params: Mapping | None = None,
              tags: Mapping[str, str] | None = None) -> Iterator[Any]:
    """Start an MLflow run in the stage's experiment; yields the ``mlflow`` module, or None if disabled."""
    if not tracking_cfg.get("enabled", True):
        yield None
        return
    import mlflow

    uri = tracking_uri(tracking_cfg.get("tracking_uri"))
    mlflow.set_tracking_uri(uri)
    mlflow.set_experiment(experiment_id=experiment_id(mlflow.MlflowClient(uri), tracking_cfg.get("experiment", "default")))
    tags = {**run_tags(params), **dict(tags or {})}
    with mlflow.start_run(run_name=run_name, tags=tags):
        if params:
            mlflow.log_params(flatten(params))
        yield mlflow
