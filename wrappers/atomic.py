"""Atomic file writes: a crash never leaves a half-written demonstration, partner or session file."""

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "wb") -> Iterator[IO[Any]]:
    """
    Open a temporary file beside ``path`` for writing; on success it is synced and renamed over
    ``path`` (``os.replace`` is atomic), on any error it is removed and ``path`` is left as it was.

    :param path: the file to write
    :param mode: ``"wb"`` or ``"w"``
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode) as file:
            yield file
            file.flush()
            os.fsync(file.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
