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
    """Every option a multirun asks of a config group (``-m model=nn01,nn99`` or ``'model=glob(nn*)'``) exists,
    before any job starts: a name that is not there would stop the sweep only when its job is composed, after
    the jobs before it have trained (the sweeper composes the first job only, hydra_plugins.smasense_sweeper), and
    a glob matching nothing would launch no job and exit 0. Stop with status 2 and a line naming the override and
    the options there are. Call it before ``hydra.main`` (``argv``: the command line's arguments)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.core.override_parser.types import ChoiceSweep, Glob

    from smasense.paths import conf_dir

    if not {"-m", "--multirun"} & set(argv):
        return
    overrides = [a for a in argv if "=" in a and not a.startswith("-")]
    for override in OverridesParser.create().parse_overrides(overrides):
        value, group = override.value(), conf_dir() / override.key_or_group
        if not group.is_dir():
            continue
        options = sorted(p.stem for p in group.glob("*.yaml"))
        if isinstance(value, Glob):
            unknown = [] if value.filter(options) else [override.input_line]
            what = "matches no"
        else:
            names = value.list if isinstance(value, ChoiceSweep) else [value]
            unknown = [str(n) for n in names if isinstance(n, str) and n not in options]
            what = "is no"
        if unknown:
            log.error("configuration error: %s %s %s; the options (conf/%s/): %s", ", ".join(unknown), what,
                      override.key_or_group, override.key_or_group, ", ".join(options))
            sys.exit(2)


def omegaconf_message(exc: Exception) -> str:
    """omegaconf's own first line ("Key 'x' is not in struct", "Interpolation key 'y' not found", ...) with the
    key it concerns: what went wrong, not a guess at it (every such error was once reported as a missing key)."""
    first = (str(exc).splitlines() or [type(exc).__name__])[0].strip()
    key = getattr(exc, "full_key", None)
    return f"{first} (at '{key}')" if key and f"'{key}'" not in first else first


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
    except oc_errors.OmegaConfBaseException as exc:  # a key not in the config, a value of the wrong type, ...
        log.error("configuration error: %s", omegaconf_message(exc))
        sys.exit(2)
