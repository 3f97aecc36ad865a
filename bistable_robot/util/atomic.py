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


def check_writable(
    path: str | os.PathLike[str], what: str = "-o", *, make_folders: bool = False, folder: bool = False
) -> None:
    """Raise ValueError, before any work, if ``path`` cannot be written by :func:`atomic_write`.

    An atomic write needs a folder it can create files in, so that folder is what is checked
    (``os.access``; as root it passes whatever the mode bits say, as the write would).

    Args:
        path: The file to be written, or with ``folder`` the folder to write files into.
        what: How the user gave the path (``--json``, ``-o``); it starts the message.
        make_folders: Missing folders will be created (``mkdir -p``): then the nearest one that
            exists must be a writable folder.
        folder: ``path`` is itself a folder (to be created if ``make_folders``), not a file.

    Raises:
        ValueError: One line naming ``what``, the path and why, e.g. ``--json '/nonexistent/x.json':
            the folder /nonexistent does not exist``.
    """
    path = Path(path)
    shown = f"{what} {str(path)!r}"
    if not folder and path.is_dir():
        raise ValueError(f"{shown}: is a folder; give a file name")
    target = path if folder else path.parent
    probe = target
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if probe != target and not make_folders:
        raise ValueError(f"{shown}: the folder {target} does not exist")
    if not probe.is_dir():
        raise ValueError(f"{shown}: {probe} is not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ValueError(f"{shown}: the folder {probe} is not writable")


def _naming(error: OSError, path: Path) -> OSError:
    """``error`` of the same class, naming the destination instead of the temporary file."""
    return type(error)(error.errno, error.strerror, str(path))


def atomic_write(path: str | os.PathLike[str], write: Callable[[str], None] | str, *, suffix: str = ".tmp"):
    """Write ``path`` atomically.

    Args:
        path: The target file; its folder must exist.
        write: The text to write, or a function that writes the file at the temporary path it is
            given (for writers that take a path: matplotlib, ffmpeg).
        suffix: Ending of the temporary name, for writers that infer the format from it (``.mp4``).

    Raises:
        OSError: The file cannot be written; the error names ``path``, never the temporary file
            (which users never asked for).
    """
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    except OSError as error:
        raise _naming(error, path) from None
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
    except BaseException as error:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(error, OSError) and error.filename == tmp:
            raise _naming(error, path) from None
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
