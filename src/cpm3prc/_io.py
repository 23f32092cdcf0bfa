"""Atomic file writes: a temporary file in the target's folder, renamed into place."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Callable, IO


def write_atomic(path: str | os.PathLike, write: Callable[[IO[bytes]], None]) -> None:
    """Call ``write(fh)`` on a temporary binary file, then rename it to ``path``.

    No partial file is ever visible at ``path``, and an existing file there is kept
    intact if ``write`` fails.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent or ".", prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json_atomic(path: str | os.PathLike, data) -> None:
    """Write ``data`` as strict JSON (no NaN) to ``path`` atomically."""
    text = json.dumps(data, indent=2, allow_nan=False)
    write_atomic(path, lambda fh: fh.write(text.encode()))
