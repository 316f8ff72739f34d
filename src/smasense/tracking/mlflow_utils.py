"""One way for every stage to talk to MLflow: the tracking URI, a stage run, params, figures.

The default store is ``sqlite:///<project root>/mlflow.db`` (MLflow 3.18 refuses the file store);
``MLFLOW_TRACKING_URI`` or the stage's ``tracking.tracking_uri`` override it. Absolute paths keep
queued DVC experiments and Hydra multirun children pointing at the same store.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import subprocess
import time
from pathlib import Path
from typing import Any, Iterator, Mapping

from omegaconf import DictConfig, OmegaConf

from smasense.errors import SmasenseError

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


# MLflow takes metric, param and tag names of letters, digits, '_', '-', '.', ' ', ':' and '/' (':' not on
# Windows; '/' makes path rules apply). Names are built from data (run ids are file stems: "run01 (1)"), so each
# '.'-separated part with any other character is made safe here, the one place for it.
_UNSAFE_IN_KEY = re.compile(r"[^A-Za-z0-9_.\- ]")


def mlflow_key(name: str) -> str:
    """``name`` as a valid MLflow metric/param/tag name, readable and distinct: in each ``.``-separated part, a
    character MLflow refuses becomes ``_`` and the part gains ``-`` and a short hash of its original text (so
    ``run01 (1)`` and ``run01 [1]`` stay two names). Valid names are returned unchanged."""
    name = str(name)
    parts = []
    for part in name.split("."):
        safe = _UNSAFE_IN_KEY.sub("_", part)
        if safe != part:
            safe = f"{safe}-{hashlib.sha256(part.encode()).hexdigest()[:6]}"
        parts.append(safe)
    key = ".".join(parts)
    if key.startswith(".") or not key.strip("."):  # MLflow refuses names that read as a relative path
        key = f"_{key}"
    if len(key) > 250:  # MLflow's key length limit
        key = f"{key[:243]}-{hashlib.sha256(name.encode()).hexdigest()[:6]}"
    return key


class _SafeKeys:
    """The ``mlflow`` module as a stage sees it: metric, param and tag names pass through ``mlflow_key``."""

    def __init__(self, mlflow_module):
        self._mlflow = mlflow_module

    def __getattr__(self, attr):
        return getattr(self._mlflow, attr)

    def log_metric(self, key, value, *args, **kwargs):
        return self._mlflow.log_metric(mlflow_key(key), value, *args, **kwargs)

    def log_metrics(self, metrics, *args, **kwargs):
        return self._mlflow.log_metrics({mlflow_key(k): v for k, v in metrics.items()}, *args, **kwargs)

    def log_param(self, key, value, *args, **kwargs):
        return self._mlflow.log_param(mlflow_key(key), value, *args, **kwargs)

    def log_params(self, params, *args, **kwargs):
        return self._mlflow.log_params({mlflow_key(k): v for k, v in params.items()}, *args, **kwargs)

    def set_tag(self, key, value, *args, **kwargs):
        return self._mlflow.set_tag(mlflow_key(key), value, *args, **kwargs)

    def set_tags(self, tags, *args, **kwargs):
        return self._mlflow.set_tags({mlflow_key(k): v for k, v in tags.items()}, *args, **kwargs)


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


# MLflow 3's UI opens an experiment on its GenAI view (traces) unless the experiment is marked as one that trains
# models: the tag its UI reads and sets ("mlflow.experimentKind", values in its ExperimentKind enum).
EXPERIMENT_KIND_TAG = "mlflow.experimentKind"
MODEL_TRAINING = "custom_model_development"
# The run input tag that MLflow's runs table shows beside a dataset (mlflow.utils.mlflow_tags).
DATASET_CONTEXT_TAG = "mlflow.data.context"


def experiment_id(client, name: str) -> str:
    """The id of experiment ``name``, created if missing, and marked as a model-training experiment.

    Parallel jobs (crosswire's trainings, a sweep's) may both find it missing, or both find it unmarked: the one
    whose create (or tag insert: the SQL store inserts, it does not upsert) loses the race reads the winner's.
    """
    from mlflow.exceptions import MlflowException

    exp = client.get_experiment_by_name(name)
    if exp is None:
        try:
            client.create_experiment(name)
        except MlflowException:
            if client.get_experiment_by_name(name) is None:
                raise
        exp = client.get_experiment_by_name(name)
    if exp.tags.get(EXPERIMENT_KIND_TAG) != MODEL_TRAINING:  # also marks experiments of an older store
        try:
            client.set_experiment_tag(exp.experiment_id, EXPERIMENT_KIND_TAG, MODEL_TRAINING)
        except MlflowException:
            if client.get_experiment(exp.experiment_id).tags.get(EXPERIMENT_KIND_TAG) != MODEL_TRAINING:
                raise
    return exp.experiment_id


def log_datasets(client, run_id: str, files: Mapping[str, Path], sha256: Mapping[str, str], name_prefix: str) -> None:
    """Log the data a model learned from as MLflow datasets of run ``run_id``: ``files`` maps the MLflow context
    (``training``, ``validation``) to a data file, named ``<name_prefix>-<file stem>`` with the file's content
    hash as digest (``sha256`` by file name, as the preprocess stage records it), so the runs table's Dataset
    column tells which models saw the same data."""
    from mlflow.entities import Dataset, DatasetInput, InputTag

    inputs = []
    for context, path in files.items():
        path = Path(path)
        digest = sha256.get(path.name)
        if digest is None:
            raise SmasenseError(f"{path}: no content hash recorded for it (the preprocess stage writes them)")
        dataset = Dataset(name=f"{name_prefix}-{path.stem}", digest=digest[:32], source_type="local",
                          source=json.dumps({"uri": str(path.resolve())}),
                          profile=json.dumps({"sha256": digest, "bytes": path.stat().st_size}))
        inputs.append(DatasetInput(dataset, [InputTag(DATASET_CONTEXT_TAG, context)]))
    _log_inputs_once_more_on_a_race(client, run_id, inputs)


def log_processed_datasets(mlf, processed_wire: Path, name_prefix: str,
                           contexts: Mapping[str, str] = (("training", "train"), ("validation", "val")),
                           training_part: str | None = None) -> None:
    """Inside :func:`stage_run`: log a processed wire's splits (``contexts``: MLflow context -> split) as
    datasets of the stage's run, for the models it fits without a run of their own (few-shot fits, the shared
    model, the controllers' inverse models), with the hashes the preprocess stage recorded as digests.
    ``training_part`` names the part of the training split a model learned from (the few-shot fits' 60 s: its
    slice and start): the training dataset's digest is then that of the file's hash with it, so two slices of
    one file are two datasets."""
    if mlf is None:
        return
    import hashlib

    import mlflow

    spec = json.loads((Path(processed_wire) / "spec.json").read_text())
    files = {c: Path(processed_wire) / f"{split}.parquet" for c, split in dict(contexts).items()}
    sha256 = dict(spec["sha256"])
    if training_part is not None and "training" in files:
        name = files["training"].name
        sha256[name] = hashlib.sha256(f"{sha256[name]}|{training_part}".encode()).hexdigest()
    log_datasets(mlflow.MlflowClient(), mlflow.active_run().info.run_id, files=files, sha256=sha256,
                 name_prefix=name_prefix)


def _log_inputs_once_more_on_a_race(client, run_id: str, inputs: list) -> None:
    """Parallel jobs (a sweep's) log the same dataset to one experiment: the store inserts a dataset it did not
    find, so the job that loses the race hits the unique constraint; its second try finds the winner's row."""
    from mlflow.exceptions import MlflowException

    for attempt in range(3):
        try:
            client.log_inputs(run_id, datasets=inputs)
            return
        except MlflowException as err:
            if "UNIQUE constraint" not in str(err) or attempt == 2:
                raise
            time.sleep(0.2 * (attempt + 1))


@contextlib.contextmanager
def stage_run(tracking_cfg: Mapping | DictConfig, run_name: str, params: Mapping | None = None,
              tags: Mapping[str, str] | None = None) -> Iterator[Any]:
    """Start an MLflow run in the stage's experiment; yields the ``mlflow`` module (whose metric, param and tag
    names pass through ``mlflow_key``), or None if disabled."""
    if not tracking_cfg.get("enabled", True):
        yield None
        return
    import mlflow

    uri = tracking_uri(tracking_cfg.get("tracking_uri"))
    mlflow.set_tracking_uri(uri)
    mlflow.set_experiment(experiment_id=experiment_id(mlflow.MlflowClient(uri), tracking_cfg.get("experiment", "default")))
    tags = {**run_tags(params), **dict(tags or {})}
    safe = _SafeKeys(mlflow)
    with mlflow.start_run(run_name=run_name, tags={mlflow_key(k): v for k, v in tags.items()}):
        if params:
            safe.log_params(flatten(params))
        yield safe
