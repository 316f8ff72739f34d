"""Where the project's folders are, independent of the working directory (Hydra changes it)."""

from __future__ import annotations

import os
from pathlib import Path


def repo_root() -> Path:
    """The project root: ``$SMASENSE_ROOT`` if set, else the folder holding ``conf/`` above this file."""
    env = os.environ.get("SMASENSE_ROOT")
    if env:
        return Path(env).resolve()
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "conf").is_dir() and (parent / "pyproject.toml").is_file():
            return parent
    return Path.cwd().resolve()


def conf_dir() -> Path:
    return repo_root() / "conf"


def reference_dir() -> Path:
    return repo_root() / "data" / "reference"
