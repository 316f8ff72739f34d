"""What every entry point in ``pipelines/`` shares: clear failures instead of tracebacks."""

from __future__ import annotations

import logging
import sys
from typing import Callable

from omegaconf import DictConfig, errors as oc_errors

from smasense.config import apply_params_file, check_names
from smasense.errors import ConfigError, SmasenseError

log = logging.getLogger("smasense")


def _command_line_overrides() -> list[str]:
    """This job's ``key=value`` overrides (for a multirun job: its own, e.g. ``model=nn08``)."""
    from hydra.core.hydra_config import HydraConfig

    return list(HydraConfig.get().overrides.task) if HydraConfig.initialized() else []


def check_group_sweeps(argv: list[str]) -> None:
    """A multirun's glob over a config group (``-m 'model=glob(nn*)'``) that matches none of the group's options
    would launch no job and exit 0: stop with status 2 and a line naming the pattern and the options there are.
    Call it before ``hydra.main`` (``argv``: the command line's arguments)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.core.override_parser.types import Glob

    from smasense.paths import conf_dir

    if not {"-m", "--multirun"} & set(argv):
        return
    overrides = [a for a in argv if "=" in a and not a.startswith("-")]
    for override in OverridesParser.create().parse_overrides(overrides):
        glob, group = override.value(), conf_dir() / override.key_or_group
        if not isinstance(glob, Glob) or not group.is_dir():
            continue
        options = sorted(p.stem for p in group.glob("*.yaml"))
        if not glob.filter(options):
            log.error("configuration error: %s matches no %s; the options (conf/%s/): %s", override.input_line,
                      override.key_or_group, override.key_or_group, ", ".join(options))
            sys.exit(2)


def run_entry(stage: Callable[[DictConfig], object], cfg: DictConfig) -> None:
    """Run ``stage(cfg)``; a bad config or input exits with status 2 and one clear line.

    Under DVC (``paths.params_file=params.yaml``) the pipeline parameters DVC composed are laid over ``cfg``
    first; the command line's own overrides still win (:func:`smasense.config.apply_params_file`). Then every
    name the config chooses is checked against its valid choices (:func:`smasense.config.check_names`).
    """
    try:
        cfg = apply_params_file(cfg, _command_line_overrides())
        check_names(cfg)  # an unknown wire, model, controller or scenario stops here, before any work
        stage(cfg)
    except ConfigError as exc:
        log.error("configuration error: %s", exc)
        sys.exit(2)
    except SmasenseError as exc:
        log.error("%s", exc)
        sys.exit(2)
    except oc_errors.MissingMandatoryValue as exc:
        log.error("configuration error: missing value for '%s'", exc.full_key)
        sys.exit(2)
    except (oc_errors.ConfigAttributeError, oc_errors.ConfigKeyError) as exc:
        log.error("configuration error: missing key '%s'", exc.full_key)
        sys.exit(2)
