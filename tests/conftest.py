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
