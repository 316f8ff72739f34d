"""The MLflow helpers every stage shares."""

from __future__ import annotations

from mlflow import MlflowClient
from mlflow.exceptions import MlflowException

from smasense.tracking.mlflow_utils import config_hash, experiment_id, flatten


class _LosesTheRace:
    """A client that, like a parallel job, finds the experiment missing and then fails to create it."""

    def __init__(self, real: MlflowClient):
        self.real, self.gets = real, 0

    def get_experiment_by_name(self, name):
        self.gets += 1
        return None if self.gets == 1 else self.real.get_experiment_by_name(name)

    def create_experiment(self, name):
        self.real.create_experiment(name)  # the other job wins ...
        raise MlflowException(f"Experiment(name={name}) already exists")  # ... and this one's insert fails

    def __getattr__(self, name):
        return getattr(self.real, name)


def test_the_job_that_loses_the_create_race_reads_the_winners_experiment(tmp_path):
    real = MlflowClient(f"sqlite:///{tmp_path / 'mlflow.db'}")
    got = experiment_id(_LosesTheRace(real), "crosswire")
    assert got == real.get_experiment_by_name("crosswire").experiment_id


class _LosesTheTagRace:
    """A client that, like a parallel job, finds the new experiment unmarked, but the other job marks it first:
    its own insert of the tag then hits the store's unique constraint (as crosswire's two trainings did)."""

    def __init__(self, real: MlflowClient):
        self.real = real

    def set_experiment_tag(self, experiment_id, key, value):
        self.real.set_experiment_tag(experiment_id, key, value)  # the other job wins ...
        raise MlflowException("(sqlite3.IntegrityError) UNIQUE constraint failed: experiment_tags.key")

    def __getattr__(self, name):
        return getattr(self.real, name)


def test_the_job_that_loses_the_tag_race_finds_the_experiment_marked(tmp_path):
    from smasense.tracking.mlflow_utils import EXPERIMENT_KIND_TAG, MODEL_TRAINING

    real = MlflowClient(f"sqlite:///{tmp_path / 'mlflow.db'}")
    got = experiment_id(_LosesTheTagRace(real), "crosswire")
    assert real.get_experiment(got).tags[EXPERIMENT_KIND_TAG] == MODEL_TRAINING


def test_config_hash_is_the_configuration_not_its_order():
    assert config_hash({"a": 1, "b": {"c": 2}}) == config_hash({"b": {"c": 2}, "a": 1})
    assert config_hash({"a": 1}) != config_hash({"a": 2})
    assert flatten({"a": {"b": [1, 2]}}) == {"a.b": "[1, 2]"}


class _LosesTheDatasetRace:
    """A client whose first log_inputs finds the dataset missing while a parallel job inserts it: its own insert
    hits the store's unique constraint (what a two-job sweep did)."""

    def __init__(self, real: MlflowClient):
        self.real, self.calls = real, 0

    def log_inputs(self, run_id, datasets):
        self.calls += 1
        if self.calls == 1:
            winner = self.real.create_run(self.real.get_run(run_id).info.experiment_id)
            self.real.log_inputs(winner.info.run_id, datasets=datasets)  # the other job wins ...
            raise MlflowException("(sqlite3.IntegrityError) UNIQUE constraint failed: datasets.experiment_id, "
                                  "datasets.name, datasets.digest")  # ... and this one's insert fails
        return self.real.log_inputs(run_id, datasets=datasets)

    def __getattr__(self, name):
        return getattr(self.real, name)


def test_the_job_that_loses_the_dataset_race_still_logs_its_datasets(tmp_path):
    from smasense.tracking.mlflow_utils import log_datasets

    real = MlflowClient(f"sqlite:///{tmp_path / 'mlflow.db'}")
    run = real.create_run(experiment_id(real, "sweep"))
    data = tmp_path / "train.parquet"
    data.write_bytes(b"rows")
    log_datasets(_LosesTheDatasetRace(real), run.info.run_id, {"training": data}, {"train.parquet": "ab" * 32},
                 "type1")
    inputs = real.get_run(run.info.run_id).inputs.dataset_inputs
    assert [(d.dataset.name, d.dataset.digest) for d in inputs] == [("type1-train", "ab" * 16)]


def test_a_stage_run_names_the_data_of_the_models_it_fits_without_runs_of_their_own(tmp_path):
    import json

    from smasense.tracking.mlflow_utils import log_processed_datasets, stage_run

    wire = tmp_path / "processed" / "type2"
    wire.mkdir(parents=True)
    for split in ("train", "val"):
        (wire / f"{split}.parquet").write_bytes(split.encode())
    (wire / "spec.json").write_text(json.dumps({"sha256": {"train.parquet": "cd" * 32, "val.parquet": "ef" * 32}}))
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    with stage_run({"enabled": True, "tracking_uri": uri, "experiment": "crosswire"}, run_name="crosswire") as mlf:
        log_processed_datasets(mlf, wire, "type2-few-shot-60s-spread")
        import mlflow
        run_id = mlflow.active_run().info.run_id
    log_processed_datasets(None, wire, "ignored")   # tracking disabled: nothing to log, no error
    inputs = MlflowClient(uri).get_run(run_id).inputs.dataset_inputs
    got = {(d.dataset.name, d.dataset.digest, next(t.value for t in d.tags if t.key == "mlflow.data.context"))
           for d in inputs}
    assert got == {("type2-few-shot-60s-spread-train", "cd" * 16, "training"),
                   ("type2-few-shot-60s-spread-val", "ef" * 16, "validation")}
    # a part of the training split (a few-shot slice) is its own dataset: the file's hash with the part's name
    import hashlib

    with stage_run({"enabled": True, "tracking_uri": uri, "experiment": "crosswire"}, run_name="crosswire") as mlf:
        log_processed_datasets(mlf, wire, "type2-few-shot-60s-spread", training_part="spread from 0 s")
        run_id = mlflow.active_run().info.run_id
    digests = {d.dataset.name: d.dataset.digest for d in MlflowClient(uri).get_run(run_id).inputs.dataset_inputs}
    assert digests["type2-few-shot-60s-spread-train"] == hashlib.sha256(
        ("cd" * 32 + "|spread from 0 s").encode()).hexdigest()[:32]
    assert digests["type2-few-shot-60s-spread-val"] == "ef" * 16   # validation: the whole split
