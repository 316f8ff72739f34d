"""Sweeps beyond one machine: the launcher configs compose, and a two-job multirun runs on a local Ray
cluster where the optional `cluster` extra (Ray and its Hydra launcher) is installed."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from smasense.config import compose_config
from smasense.paths import repo_root


def test_local_parallel_is_the_default_launcher():
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=str(repo_root() / "conf"), version_base="1.3"):
        cfg = compose("train", return_hydra_config=True)
    assert "joblib" in cfg.hydra.launcher._target_.lower() and cfg.hydra.launcher.n_jobs == 2
    assert compose_config("train").train.num_threads == 1  # one thread per job: one job per core


@pytest.mark.parametrize("launcher, plugin", [("slurm", "hydra_plugins.hydra_submitit_launcher"),
                                              ("ray_cluster", "hydra_plugins.hydra_ray_launcher")])
def test_cluster_launcher_configs_need_their_plugin(launcher, plugin):
    pytest.importorskip(plugin, reason=f"optional extra: pip install -e '.[cluster]' for {launcher}")
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=str(repo_root() / "conf"), version_base="1.3"):
        cfg = compose("train", overrides=[f"hydra/launcher={launcher}"], return_hydra_config=True)
    assert "_target_" in cfg.hydra.launcher


def test_two_job_multirun_on_a_local_ray_cluster(smoke_data, tmp_path):
    pytest.importorskip("ray", reason="optional extra: pip install -e '.[cluster]' (Ray is heavy)")
    pytest.importorskip("hydra_plugins.hydra_ray_launcher", reason="optional extra: pip install -e '.[cluster]'")
    root, _ = smoke_data
    env = {**os.environ, "MLFLOW_TRACKING_URI": f"sqlite:///{tmp_path / 'mlflow.db'}"}
    result = subprocess.run([sys.executable, str(repo_root() / "pipelines" / "train.py"), "-m", "model=nn01,nn06",
                             "hydra/launcher=ray_cluster", "profile=smoke", "train.progress_bar=false",
                             f"paths.processed={root / 'data' / 'processed'}", f"paths.models={tmp_path / 'models'}",
                             f"hydra.sweep.dir={tmp_path / 'multirun'}"], cwd=tmp_path, env=env, capture_output=True,
                            text=True, timeout=900)
    assert result.returncode == 0, result.stderr[-3000:]
    assert (tmp_path / "models" / "type1" / "nn01" / "model_card.json").exists()
    assert (tmp_path / "models" / "type1" / "nn06" / "model_card.json").exists()
