"""Atomic file writes: a reader sees the old file or the new one, never half of one.

Results that users keep (CSVs, JSON, videos, figures) are written through a temporary file in
the same folder, flushed to disk, then moved over the target with ``os.replace`` (atomic on
POSIX and Windows within one file system). A run killed mid-write leaves the previous file,
or none, plus at most a hidden ``.<name>.*`` temporary.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: str | os.PathLike[str], write: Callable[[str], None] | str, *, suffix: str = ".tmp"):
    """Write ``path`` atomically.

    Args:
        path: The target file; its folder must exist.
        write: The text to write, or a function that writes the file at the temporary path it is
            given (for writers that take a path: matplotlib, ffmpeg).
        suffix: Ending of the temporary name, for writers that infer the format from it (``.mp4``).
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    try:
        if isinstance(write, str):
            with os.fdopen(fd, "w", newline="") as f:
                f.write(write)
                f.flush()
                os.fsync(f.fileno())
        else:
            os.close(fd)
            write(tmp)
        # mkstemp makes the file private (0600); give it the mode a plain open() would.
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_between_markers(path: str | os.PathLike[str], start: str, end: str, text: str) -> None:
    """Replace what lies between the marker lines ``start`` and ``end`` of the document ``path``
    with ``text``, atomically; the prose around them stays. A missing document is created
    holding just the markers and ``text``."""
    path = Path(path)
    document = path.read_text() if path.exists() else f"{start}\n{end}\n"
    if start not in document or end not in document:
        raise ValueError(f"path={str(path)!r} lacks the markers {start!r} and {end!r}")
    head, rest = document.split(start, 1)
    _, tail = rest.split(end, 1)
    atomic_write(path, f"{head}{start}\n{text}\n{end}{tail}")
