"""The disk cache of computed tables: the links' force tables and the mechanism's equilibria.

What takes a process seconds to compute and only depends on a design (the links' lookup, their
equilibria and stops, the loaded links' table) is kept in one folder (:func:`cache_folder`), so
that sweep workers and repeated CLI calls compute it once. A file's name is a digest of every
input that changes the result and of the source of the modules that compute it, plus the numpy
and scipy versions (:func:`cache_path`): changed code or inputs never read an old file. Files
are written atomically (:mod:`bistable_robot.util.atomic`) by whichever process built the table
first; one that cannot be read or has the wrong shape is computed again, never trusted; a cache
that cannot be written is skipped.

This module imports only numpy and the standard library.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import zipfile
from collections.abc import Callable
from importlib.metadata import version
from pathlib import Path
from types import ModuleType

import numpy as np

from bistable_robot.util.atomic import atomic_write

#: Environment variable naming the cache folder ("off" disables the cache).
CACHE_ENV = "BISTABLE_ROBOT_CACHE"

#: What a kept file may fail with when read: unreadable, not the format, or another shape.
_UNREADABLE = (
    OSError,
    EOFError,
    zipfile.BadZipFile,
    AttributeError,
    KeyError,
    IndexError,
    TypeError,
    ValueError,
)


def cache_folder() -> Path | None:
    """Where built tables are kept: ``$BISTABLE_ROBOT_CACHE``, else
    ``$XDG_CACHE_HOME/bistable-robot`` (``~/.cache/bistable-robot``); None if set to "off"."""
    chosen = os.environ.get(CACHE_ENV)
    if chosen == "off":
        return None
    if chosen:
        return Path(chosen)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "bistable-robot"


@functools.cache
def _libraries() -> str:
    """The numerical libraries under every table (their root finders and splines set the last
    bits), by version; scipy's read from its metadata, as importing it would cost 10-20 ms."""
    return f"numpy {np.__version__} scipy {version('scipy')}"


@functools.cache
def _source_digest(modules: tuple[ModuleType, ...]) -> str:
    """The code that computes a table and the libraries under it: a change to any makes the
    kept tables stale."""
    digest = hashlib.sha256(_libraries().encode())
    for module in modules:
        digest.update(Path(module.__file__).read_bytes())
    return digest.hexdigest()


def cache_path(kind: str, inputs: tuple, modules: tuple[ModuleType, ...], suffix: str) -> Path | None:
    """The file of the table ``kind`` computed by ``modules`` from ``inputs`` (whose ``repr``
    must hold every input that changes the result: floats print exactly), or None with the
    cache off."""
    folder = cache_folder()
    if folder is None:
        return None
    digest = hashlib.sha256((repr(inputs) + _source_digest(modules)).encode()).hexdigest()[:24]
    return folder / f"{kind}-{digest}{suffix}"


def write(path: Path | None, writer: Callable[[str], None] | str, suffix: str) -> None:
    """Keep a table at ``path`` (a cache path or None): written atomically, folders made; a
    cache that cannot be written (a read-only home) is skipped, the table still works."""
    if path is None:
        return
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, writer, suffix=suffix)
    except OSError:
        pass


def read_npz(path: Path | None, decode: Callable[[dict[str, np.ndarray]], object]):
    """``decode`` of the arrays kept at ``path``, or None if there is no such file or it cannot
    be read or decoded (a damaged file, another numpy's format, missing arrays)."""
    if path is None or not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as kept:
            return decode({name: kept[name] for name in kept.files})
    except _UNREADABLE:
        return None


def write_npz(path: Path | None, **arrays: np.ndarray) -> None:
    """Keep ``arrays`` at ``path`` (an ``.npz``; see :func:`write`)."""
    write(path, lambda tmp: np.savez(tmp, **arrays), ".npz")


def json_cached(path: Path | None, compute: Callable[[], object], decode: Callable[[object], object]):
    """``decode`` of the JSON kept at ``path``, else of ``compute()``, which is then kept there.

    A fresh result goes through the same JSON round trip as a kept one before ``decode``, so a
    cache hit and a fresh computation return the same numbers and types (JSON writes a float's
    shortest exact repr: the round trip is bit-exact, ``-0.0``, ``nan`` and ``inf`` included).
    A file that is not JSON or that ``decode`` rejects (KeyError, TypeError, ValueError, ...)
    is computed again and replaced.
    """
    if path is not None and path.exists():
        try:
            return decode(json.loads(path.read_text()))
        except _UNREADABLE:
            pass  # damaged, or of another shape: computed again below, and replaced
    text = json.dumps(compute())
    write(path, text, ".json")
    return decode(json.loads(text))
