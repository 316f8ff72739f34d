"""The one error type of reading raw logs: it always names the file, and the line and field when known."""

from __future__ import annotations

from pathlib import Path

from smasense.errors import SmasenseError


class IngestError(SmasenseError):
    """A raw log (or its run card) cannot be used as a whole."""

    def __init__(self, path: Path | str, message: str, line: int | None = None, field: str | None = None):
        self.path, self.line, self.field, self.reason = str(path), line, field, message
        where = self.path if line is None else f"{self.path}, line {line}"
        super().__init__(f"{where}: {message}")
