"""Whole files or none: every result file is written to a temporary file beside its target and renamed over it,
so an interrupted run never leaves a half-written CSV, JSON or PNG behind."""
from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

# The process's umask, read once (os.umask can only be read by setting it). mkstemp creates files 0600;
# a finished file gets the permissions an ordinary open() would have given it.
_UMASK = os.umask(0)
os.umask(_UMASK)


@contextmanager
def atomic_path(path: str | Path, suffix: str | None = None):
    """Yield a temporary path beside ``path`` (with ``path``'s suffix, or ``suffix``, so writers that pick the
    format by extension work); on success it replaces ``path``, on any error it is removed and ``path`` is left
    as it was."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix or suffix or ".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_atomically(path: str | Path, text: str) -> None:
    """Write text to ``path`` whole or not at all."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="") as fh:
            fh.write(text)
