"""Which code made a result: a digest of the package's source and models.

A stored result (a sweep row, a fold or a sample of :mod:`bistable_robot.cases`) is reused only
if it was made by the same code, so its key holds :func:`package_digest`; the version alone
does not change when the code does between releases.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

PRESENTATION = frozenset(
    {
        "cli.py",
        "drawing.py",
        "gl_backend.py",
        "render.py",
        "sweep_plot.py",
        "trajectory.py",
        "units.py",
        "viewer.py",
    }
)
"""Modules that only show or write out results (videos and their geometry, the GL backend, the
viewer, plots, trajectory files, the CLI and its unit parser): left out of
:func:`package_digest`, so that editing them keeps the stored cases."""


@functools.lru_cache(maxsize=1)
def package_digest() -> str:
    """sha256 of every source and model file of the package (``*.py`` but
    :data:`PRESENTATION`, ``*.xml``, and ``law.c``, the compiled law), by path."""
    from bistable_robot import models

    digest = hashlib.sha256()
    for root in (Path(__file__).resolve().parent, Path(models.__file__).resolve().parent):
        sources = (p for p in root.rglob("*") if p.suffix in (".py", ".xml", ".c"))
        paths = (p for p in sources if p.name not in PRESENTATION)
        for path in sorted(p for p in paths if p.is_file()):
            digest.update(
                f"{root.name}/{path.relative_to(root)}".encode() + b"\0" + path.read_bytes() + b"\0"
            )
    return digest.hexdigest()
