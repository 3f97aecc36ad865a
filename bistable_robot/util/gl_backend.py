"""MuJoCo's OpenGL backend: chosen before ``mujoco`` is imported, and whether a viewer window can open.

MuJoCo reads ``MUJOCO_GL`` once, when ``mujoco`` is first imported (docs/sources.md, GL backend). On a
machine with no display and no ``MUJOCO_GL`` that import picks GLFW, which cannot render
without a display, and nothing can switch it afterwards. So ``import bistable_robot`` calls
:func:`select_default_backend` first thing, before any module that imports ``mujoco``: a
headless Linux process gets ``osmesa`` (Debian ``libosmesa6``), or ``egl`` where OSMesa is
missing (Mesa 25.1 dropped it). That call imports neither ``mujoco`` nor anything heavy and
loads no library: it only looks for OSMesa's file.

:func:`choose_gl_backend` is the renderer's stricter call (it loads OSMesa to be sure, and
raises if ``mujoco`` was imported with a backend that cannot render here);
:func:`viewer_unavailable_reason` says why MuJoCo's interactive viewer cannot open a window.
:mod:`bistable_robot.show.render` re-exports :func:`choose_gl_backend`, :func:`_osmesa_loadable`,
:func:`_canonical` and :data:`OSMESA_LIBRARIES` under the same names.

This module imports only the standard library.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import platform
import sys
from pathlib import Path

OSMESA_LIBRARIES = ("libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so")
_GL_MODULE = "mujoco.rendering.classic.gl_context"
_GLFW_NAMES = ("", "enable", "enabled", "on", "true", "1", "glfw", "glx")
_OFFSCREEN_BACKENDS = ("osmesa", "egl")
"""Backends that render offscreen only: MuJoCo's viewer (GLFW windows) cannot run under them."""

_LIBRARY_FOLDERS = (
    f"/usr/lib/{platform.machine()}-linux-gnu",
    f"/lib/{platform.machine()}-linux-gnu",
    "/usr/lib64",
    "/usr/lib",
    "/usr/local/lib",
)
"""Where Linux distributions put shared libraries (Debian's multiarch folder first)."""


def _osmesa_loadable() -> bool:
    """Whether the OSMesa software renderer (Debian ``libosmesa6``) can be loaded (it is loaded:
    about 0.3 s, mostly LLVM, which rendering would pay anyway)."""
    found = ctypes.util.find_library("OSMesa")
    for name in (found, *OSMESA_LIBRARIES):
        if not name:
            continue
        try:
            ctypes.CDLL(name)
        except OSError:
            continue
        return True
    return False


def _osmesa_present() -> bool:
    """Whether an OSMesa library file exists, without loading it: the known names in
    ``LD_LIBRARY_PATH`` and the system folders (microseconds), else ``ctypes.util.find_library``
    (a ``ldconfig -p`` run, about 20 ms). For the import-time choice, which must stay cheap."""
    folders = [p for p in os.environ.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p]
    for folder in (*folders, *_LIBRARY_FOLDERS):
        if any((Path(folder) / name).exists() for name in OSMESA_LIBRARIES):
            return True
    return ctypes.util.find_library("OSMesa") is not None


def _canonical(backend: str) -> str:
    """MuJoCo's name for a ``MUJOCO_GL`` value: every GLFW spelling becomes ``glfw``."""
    backend = backend.strip().lower()
    return "glfw" if backend in _GLFW_NAMES else backend


def _has_display() -> bool:
    """Whether an X11 or Wayland display is named in the environment."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


_SET_AT_IMPORT: str | None = None
"""The backend :func:`select_default_backend` set (None: it left ``MUJOCO_GL`` alone)."""


def select_default_backend() -> str | None:
    """At ``import bistable_robot``: set ``MUJOCO_GL`` for a headless Linux process, if nothing has.

    Leaves everything as it is when ``MUJOCO_GL`` is set (non-empty), when a display is named
    (``DISPLAY`` or ``WAYLAND_DISPLAY``: MuJoCo's GLFW default works and the viewer can open),
    off Linux, or when ``mujoco`` is imported already (too late to choose; a renderer then
    raises :func:`choose_gl_backend`'s clear error). Otherwise sets ``osmesa`` if an OSMesa
    library file exists, else ``egl``. Imports nothing and loads no library.

    Returns:
        The backend it set, or None when it left ``MUJOCO_GL`` alone.
    """
    if os.environ.get("MUJOCO_GL", "").strip() or "mujoco" in sys.modules:
        return None
    if platform.system() != "Linux" or _has_display():
        return None
    global _SET_AT_IMPORT
    backend = "osmesa" if _osmesa_present() else "egl"
    os.environ["MUJOCO_GL"] = backend
    _SET_AT_IMPORT = backend
    return backend


def will_not_render() -> bool:
    """For a process that never renders (the CLI's commands but ``render`` and ``view``): turn
    the import-time headless choice into ``MUJOCO_GL=disable``, so that ``import mujoco`` skips
    its GL module and PyOpenGL (about 0.3 s of start-up, measured by scripts/bench_startup.py).

    Only the choice :func:`select_default_backend` made, and only before ``mujoco`` is imported:
    a ``MUJOCO_GL`` the user set is kept. The setting is inherited by the process's children (a
    sweep's workers, which do not render either).

    Returns:
        Whether it changed ``MUJOCO_GL``.
    """
    if _SET_AT_IMPORT is None or "mujoco" in sys.modules or os.environ.get("MUJOCO_GL") != _SET_AT_IMPORT:
        return False
    os.environ["MUJOCO_GL"] = "disable"
    return True


def choose_gl_backend() -> str:
    """Pick MuJoCo's OpenGL backend and set ``MUJOCO_GL``; call it before the first ``import mujoco``.

    A ``MUJOCO_GL`` already set is kept (``import bistable_robot`` sets one on a headless Linux
    machine, :func:`select_default_backend`). Otherwise, on Linux without ``DISPLAY`` (or
    ``WAYLAND_DISPLAY``), it sets ``osmesa`` if libOSMesa loads, else ``egl`` (Mesa 25.1
    dropped OSMesa, docs/sources.md, GL backend). With a display, or off Linux, it leaves MuJoCo's
    default (GLFW, or CGL on macOS).

    Returns:
        The backend in use: ``osmesa``, ``egl``, ``glfw`` or the value of ``MUJOCO_GL``.

    Raises:
        RuntimeError: ``mujoco`` was imported already with another backend; MuJoCo cannot
            switch, so the process must set ``MUJOCO_GL`` (or call this) before importing it.
    """
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    headless = not _has_display()
    if requested:
        backend = requested
    elif platform.system() == "Linux" and headless:
        backend = "osmesa" if _osmesa_loadable() else "egl"
    else:
        backend = "glfw"
    if "mujoco" in sys.modules:
        imported = _imported_backend()
        if imported is not None and _canonical(imported) != _canonical(backend):
            raise RuntimeError(
                f"mujoco was imported with MUJOCO_GL={imported!r} ({_canonical(imported)}), but rendering "
                f"here needs {backend!r}; set MUJOCO_GL={backend} in the environment, or call "
                "bistable_robot.show.render.choose_gl_backend() before anything imports mujoco"
            )
        return _canonical(imported) if imported is not None else _canonical(backend)
    if not requested and backend != "glfw":
        os.environ["MUJOCO_GL"] = backend
    return _canonical(backend)


def _imported_backend() -> str | None:
    """The ``MUJOCO_GL`` value the imported ``mujoco`` froze (MuJoCo 4 reads it in its GL
    module at ``import mujoco``), or None if ``mujoco`` is not imported."""
    module = sys.modules.get(_GL_MODULE)
    return getattr(module, "_MUJOCO_GL", None) if module is not None else None


def viewer_unavailable_reason() -> str | None:
    """Why MuJoCo's interactive viewer (``mujoco.viewer``, a GLFW window) cannot open here, or None.

    It cannot on Linux without ``DISPLAY`` or ``WAYLAND_DISPLAY``, nor under an offscreen
    backend (``MUJOCO_GL`` ``osmesa`` or ``egl``, in the environment or frozen by an earlier
    ``import mujoco``), which opens no windows.
    """
    if platform.system() == "Linux" and not _has_display():
        return (
            "no display: DISPLAY and WAYLAND_DISPLAY are unset, so MuJoCo's viewer cannot open a window "
            "(headless: render a video with `bistable-robot render`, or render_mode='rgb_array')"
        )
    imported = _imported_backend()
    backend = _canonical(imported if imported is not None else os.environ.get("MUJOCO_GL", ""))
    if backend in _OFFSCREEN_BACKENDS:
        how = "mujoco was imported with" if imported is not None else "the environment sets"
        return (
            f"{how} MUJOCO_GL={backend}, an offscreen backend that cannot open windows; "
            "unset MUJOCO_GL (or set MUJOCO_GL=glfw) before Python starts to use MuJoCo's viewer"
        )
    return None


__all__ = [
    "OSMESA_LIBRARIES",
    "choose_gl_backend",
    "select_default_backend",
    "viewer_unavailable_reason",
    "will_not_render",
]
