"""The one error type of reading raw logs: it always names the file, and the line and field when known."""

from __future__ import annotations

import os
from pathlib import Path

from smasense.errors import SmasenseError


class IngestError(SmasenseError):
    """A raw log (or its run card) cannot be used as a whole."""

    def __init__(self, path: Path | str, message: str, line: int | None = None, field: str | None = None):
        self.path, self.line, self.field, self.reason = shown_path(path), line, field, message
        where = self.path if line is None else f"{self.path}, line {line}"
        super().__init__(f"{where}: {message}")


def shown_path(path: Path | str) -> str:
    """A path as printable text: bytes of a file name that are not UTF-8 shown as ``\\xNN`` (printed or logged
    as they are, they raise UnicodeEncodeError)."""
    return os.fsencode(path).decode("utf-8", errors="backslashreplace")
