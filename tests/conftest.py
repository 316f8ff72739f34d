"""Shared fixtures: configs composed exactly as the entry points compose them, isolated tracking."""

from __future__ import annotations

import os
import sys

import pytest

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
os.environ.setdefault("DVC_NO_ANALYTICS", "1")


def pytest_collection_modifyitems(config, items):
    """The end-to-end pipeline (the longest file by far) first: pytest-xdist hands out files in this order
    (``--no-loadscope-reorder`` in pyproject.toml), so it runs on one worker beside all the others instead of
    after them."""
    items.sort(key=lambda item: not item.nodeid.startswith("tests/e2e/"))  # stable: the rest keep their order


@pytest.fixture(autouse=True)
def _isolated_mlflow(tmp_path, monkeypatch):
    """No test writes to the project's mlflow.db, nor to an earlier test's store."""
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    if "mlflow" in sys.modules:  # a stage run earlier in this process set mlflow's global URI, which wins over $MLFLOW_TRACKING_URI
        sys.modules["mlflow"].set_tracking_uri(uri)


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


class MlflowRest:
    """GET and POST on a tracking server's REST API (what the UI reads), as JSON."""

    def __init__(self, base: str):
        self.base = base

    def get(self, path: str, **query) -> dict:
        import json
        import urllib.parse
        import urllib.request

        with urllib.request.urlopen(f"{self.base}/{path}?{urllib.parse.urlencode(query)}", timeout=10) as r:
            return json.loads(r.read())

    def post(self, path: str, body: dict) -> dict:
        import json
        import urllib.request

        req = urllib.request.Request(f"{self.base}/{path}", data=json.dumps(body).encode(),
                                     headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=10) as r:
            return json.loads(r.read())


@pytest.fixture
def mlflow_server():
    """``start(backend_store_uri, cwd, env=None)``: a real ``mlflow server`` on a free 127.0.0.1 port, up and
    answering, as a :class:`MlflowRest`; stopped after the test."""
    import os
    import signal
    import socket
    import subprocess
    import sys
    import time

    servers = []

    def start(backend_store_uri: str, cwd, env: dict | None = None) -> MlflowRest:
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        server = subprocess.Popen([sys.executable, "-m", "mlflow", "server", "--backend-store-uri", backend_store_uri,
                                   "--host", "127.0.0.1", "--port", str(port), "--workers", "1"], cwd=cwd, env=env,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        servers.append(server)
        rest = MlflowRest(f"http://127.0.0.1:{port}/api/2.0/mlflow")
        deadline = time.monotonic() + 300  # a loaded 2-core machine takes a minute to start it
        while True:
            try:
                rest.get("experiments/search", max_results=1)
                return rest
            except OSError:
                if time.monotonic() > deadline or server.poll() is not None:
                    raise RuntimeError(f"mlflow server on port {port} did not answer") from None
                time.sleep(1.0)

    yield start
    for server in servers:  # the server and its workers (their own process group); a graceful shutdown
        os.killpg(server.pid, signal.SIGTERM)  # waits for idle keep-alive connections: give it 3 s
        try:
            server.wait(timeout=3)
        except subprocess.TimeoutExpired:
            pass
        try:
            os.killpg(server.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        server.wait()
