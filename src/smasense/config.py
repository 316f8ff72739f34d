"""Compose the project's Hydra configs outside a Hydra app (tests, notebooks, benchmarks)."""

from __future__ import annotations

from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import DictConfig

from smasense.paths import conf_dir


def compose_config(config_name: str, overrides: list[str] | None = None) -> DictConfig:
    """The config ``conf/<config_name>.yaml`` with ``overrides``, exactly as the entry point sees it.

    Inside a running Hydra app (a stage composing another stage's config) Hydra is already initialized
    on ``conf/``, so compose directly.
    """
    if GlobalHydra.instance().is_initialized():
        return compose(config_name=config_name, overrides=list(overrides or []))
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        return compose(config_name=config_name, overrides=list(overrides or []))
