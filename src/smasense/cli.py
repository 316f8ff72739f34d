"""What every entry point in ``pipelines/`` shares: clear failures instead of tracebacks."""

from __future__ import annotations

import logging
import sys
from typing import Callable

from omegaconf import DictConfig, errors as oc_errors

from smasense.errors import ConfigError, SmasenseError

log = logging.getLogger("smasense")


def run_entry(stage: Callable[[DictConfig], object], cfg: DictConfig) -> None:
    """Run ``stage(cfg)``; a bad config or input exits with status 2 and one clear line."""
    try:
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
    except oc_errors.ConfigAttributeError as exc:
        log.error("configuration error: missing key '%s'", exc.full_key)
        sys.exit(2)
