"""A Hydra callback that gives a multirun one MLflow parent run; each job's run links to it.

The parent run is created before any job starts (which also creates or upgrades the SQLite store, so
parallel joblib jobs do not race on it) and its id is written to ``<sweep dir>/mlflow_parent_run_id``,
where every job reads it (:func:`parent_run_id`).
"""

from __future__ import annotations

from pathlib import Path

from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from omegaconf import DictConfig

PARENT_FILE = "mlflow_parent_run_id"


class MlflowSweepCallback(Callback):
    def on_multirun_start(self, config: DictConfig, **kwargs) -> None:
        if not config.tracking.get("enabled", True):
            return
        from mlflow import MlflowClient

        from smasense.tracking.mlflow_utils import experiment_id, tracking_uri

        client = MlflowClient(tracking_uri(config.tracking.get("tracking_uri")))
        sweep_dir = Path(config.hydra.sweep.dir)
        run = client.create_run(experiment_id(client, config.tracking.experiment),
                                run_name=f"sweep-{config.wire.name}-{sweep_dir.name}",
                                tags={"stage": "sweep", "sweep": "parent", "wire": str(config.wire.name),
                                      "overrides": " ".join(config.hydra.overrides.task)})
        sweep_dir.mkdir(parents=True, exist_ok=True)
        (sweep_dir / PARENT_FILE).write_text(run.info.run_id)

    def on_multirun_end(self, config: DictConfig, **kwargs) -> None:
        path = Path(config.hydra.sweep.dir) / PARENT_FILE
        if not path.exists():
            return
        from mlflow import MlflowClient

        from smasense.tracking.mlflow_utils import tracking_uri

        client = MlflowClient(tracking_uri(config.tracking.get("tracking_uri")))
        parent = path.read_text().strip()
        children = client.search_runs([client.get_run(parent).info.experiment_id],
                                      filter_string=f"tags.mlflow.parentRunId = '{parent}'")
        client.log_metric(parent, "children", len(children))
        rmse = [c.data.metrics["val_rmse_mm_best"] for c in children if "val_rmse_mm_best" in c.data.metrics]
        if rmse:
            client.log_metric(parent, "best_val_rmse_mm", min(rmse))
        client.set_terminated(parent)


def parent_run_id() -> str | None:
    """The multirun's parent run id, inside a Hydra multirun job; None otherwise."""
    if not HydraConfig.initialized():
        return None
    hc = HydraConfig.get()
    path = Path(hc.sweep.dir) / PARENT_FILE
    return path.read_text().strip() if hc.mode.name == "MULTIRUN" and path.exists() else None
