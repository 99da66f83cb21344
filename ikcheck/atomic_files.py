"""Files written so that a reader sees the old content or the new, never half of either.

Used by grade's result cache and its result files (``grading/cache.py``) and by verify's
case cache (``verification/case_cache.py``): several processes may read and write one
entry at once.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["atomic_write"]


def atomic_write(path: Path, data: bytes, *, prefix: str, suffix: str) -> None:
    """Write ``data`` to ``path`` through a temporary file ``prefix*suffix`` beside it
    (mode 0600, ``mkstemp``'s) renamed into place; the temporary file is removed on any
    failure, and the error raised."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=prefix, suffix=suffix)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
