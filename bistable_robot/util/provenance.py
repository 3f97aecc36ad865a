"""Which code made a result: a digest of the package's source and models.

A stored result (a sweep row, a fold or a sample of
:mod:`bistable_robot.studies.validation_cases`) is reused only if it was made by the same code,
so its key holds :func:`package_digest`; the version alone does not change when the code does
between releases.
"""

from __future__ import annotations

import functools
import hashlib
from importlib import resources
from pathlib import Path

RESULT_LAYERS = ("physics", "model", "sim", "studies")
"""The sub-packages whose code makes results (the layers that show, write out or parse them,
``util``, ``show`` and the CLI, are left out, so that editing them keeps the stored cases)."""


def package_version() -> str:
    """The installed package's version (``bistable_robot.__version__``), for the layers below the
    package root, which do not import it."""
    from importlib.metadata import version

    return version("bistable-robot")


@functools.lru_cache(maxsize=1)
def package_digest() -> str:
    """sha256 of every source file of :data:`RESULT_LAYERS` (``*.py`` and ``law.c``, the
    compiled law) and of every model file (``models/*.xml``), by path."""
    package = Path(__file__).resolve().parents[1]
    models = Path(str(resources.files("bistable_robot.models"))).resolve()  # models/, installed there
    roots = [package / layer for layer in RESULT_LAYERS] + [models]
    digest = hashlib.sha256()
    for root in roots:
        sources = (p for p in root.rglob("*") if p.suffix in (".py", ".xml", ".c") and p.is_file())
        for path in sorted(sources):
            name = f"{root.name}/{path.relative_to(root)}".encode()
            digest.update(name + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()
