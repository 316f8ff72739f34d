"""The sweep's Hydra sweeper: composes only each batch's first job up front, and is the one conf/train.yaml uses."""

from __future__ import annotations

from smasense.paths import repo_root


class _RecordingLoader:
    def __init__(self):
        self.composed: list[list[str]] = []

    def load_sweep_config(self, master_config, sweep_overrides):
        self.composed.append(list(sweep_overrides))


class _Context:
    def __init__(self, loader):
        self.config_loader = loader


def test_only_the_first_job_of_a_batch_is_composed_before_the_launch():
    # imported here: Hydra's plugin scan (any multirun earlier in this process) re-executes plugin modules and
    # hydra's BasicSweeper in place; a class imported before it would subclass the replaced BasicSweeper
    from hydra_plugins.smasense_sweeper.sweeper import FirstJobCheckedSweeper

    sweeper = FirstJobCheckedSweeper(max_batch_size=None, params=None)
    loader = _RecordingLoader()
    sweeper.hydra_context, sweeper.config = _Context(loader), object()
    sweeper.validate_batch_is_legal([["model=nn01"], ["model=nn02"], ["model=nn03"]])
    assert loader.composed == [["model=nn01"]]


def test_the_sweep_uses_it():
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=str(repo_root() / "conf"), version_base="1.3"):
        cfg = compose("train", return_hydra_config=True)
    assert cfg.hydra.sweeper._target_ == "hydra_plugins.smasense_sweeper.sweeper.FirstJobCheckedSweeper"
