"""Shared fixtures: configs composed exactly as the entry points compose them, isolated tracking."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
os.environ.setdefault("DVC_NO_ANALYTICS", "1")


@pytest.fixture(autouse=True)
def _isolated_mlflow(tmp_path, monkeypatch):
    """No test writes to the project's mlflow.db."""
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{tmp_path / 'mlflow.db'}")


@pytest.fixture(scope="session")
def sim_cfg():
    from smasense.config import compose_config

    return compose_config("simulate")


@pytest.fixture(scope="session")
def rig_params(sim_cfg):
    from smasense.rig.params import rig_from_config

    return rig_from_config(sim_cfg.rig)


@pytest.fixture(scope="session")
def wires(sim_cfg):
    from smasense.rig.params import wire_from_config

    return {name: wire_from_config(sim_cfg.wires[name]) for name in sim_cfg.wires}


@pytest.fixture(scope="session")
def specimen(sim_cfg):
    from smasense.rig.params import wire_from_config

    return wire_from_config(sim_cfg.specimen)


@pytest.fixture(scope="session")
def smoke_data(tmp_path_factory):
    """simulate -> ingest -> preprocess at profile=smoke for wires type1 and type2, in a temporary root.

    Returns ``(root, overrides)``: the overrides point any stage config at this root.
    """
    from smasense.config import compose_config
    from smasense.features.preprocess import run_stage as preprocess
    from smasense.logs.ingest import run_stage as ingest
    from smasense.paths import reference_dir
    from smasense.rig.simulate import run_stage as simulate

    root = tmp_path_factory.mktemp("smoke")
    common = [f"paths.root={root}", f"paths.reference={reference_dir()}", "tracking.enabled=false"]
    simulate(compose_config("simulate", ["profile=smoke", "simulate.wires=[type1,type2]", "simulate.figures=false",
                                         *common]))
    ingest(compose_config("ingest", common))
    preprocess(compose_config("preprocess", common))
    return root, common


@pytest.fixture(scope="session")
def smoke_models(smoke_data):
    """NN1 and NN10 trained on the smoke data (profile=smoke: seconds), under the smoke root's models/."""
    from smasense.config import compose_config
    from smasense.nets.train import train_one

    root, common = smoke_data
    for model in ("nn01", "nn10"):
        train_one(compose_config("train", ["profile=smoke", f"model={model}", "wire=type1",
                                           "train.progress_bar=false", *common]))
    return root, common
