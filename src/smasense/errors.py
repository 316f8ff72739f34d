"""The project's error types: each says what is wrong and where, for the user to act on."""

from __future__ import annotations


class SmasenseError(ValueError):
    """Base of the errors an entry point reports as one clear line (exit status 2), not a traceback."""


class ConfigError(SmasenseError):
    """A configuration value is missing, of the wrong type or physically impossible."""
