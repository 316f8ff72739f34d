"""Files every stage writes and names: atomic writes (no partial file under the final name) and content hashes."""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path


def file_sha256(path: Path) -> str:
    """The sha256 of a file's bytes: how model cards and the report name the data and models they used."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


class PendingFile:
    """A file written under a temporary name in its final folder, renamed onto ``path`` at ``commit``.

    For writers that stream (many blocks, an open file handle): until ``commit`` nothing exists under the final
    name, and ``discard`` leaves no trace; ``atomic_write_bytes`` is the one-write case."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.name}.", suffix=".tmp")
        os.close(fd)
        self.tmp = Path(tmp)

    def commit(self) -> None:
        os.chmod(self.tmp, 0o644)  # mkstemp creates 0600
        os.replace(self.tmp, self.path)

    def discard(self) -> None:
        self.tmp.unlink(missing_ok=True)


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename.

    An interrupted write never leaves a partial file under the final name.
    """
    pending = PendingFile(path)
    try:
        pending.tmp.write_bytes(data)
        pending.commit()
    except BaseException:
        pending.discard()
        raise
