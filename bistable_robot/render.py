"""Headless MP4 videos of a gait run, with the time, gait phase and pad states drawn on each frame.

MuJoCo reads ``MUJOCO_GL`` once, when ``mujoco`` is first imported (FIELD_NOTES 3.10), so
:func:`choose_gl_backend` must run before anything imports ``mujoco`` (which
:mod:`bistable_robot.simulator` does at import). This module therefore imports ``mujoco``
and the simulator only inside functions: a script or the CLI imports it, calls
:func:`choose_gl_backend`, then renders. :func:`render_video` calls it too, so that a
process which imported ``mujoco`` with a backend that cannot work headless gets a clear
error instead of a GLFW failure.

Text is drawn with Pillow (a dependency of matplotlib) in matplotlib's DejaVu Sans Mono:
MuJoCo's own overlay needs the GL context of :class:`mujoco.Renderer`, which it does not
expose, and a matplotlib figure per frame costs far more than the frame itself.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
import os
import platform
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from bistable_robot.atomic import atomic_write, check_writable

DEFAULT_CAMERA = "track"
"""Camera of ``models/robot_core.xml`` that follows the robot's centre of mass."""

SCENARIO_CAMERAS = {"gap-acrylic": "gap_side"}
"""Default camera per scenario where :data:`DEFAULT_CAMERA` does not show what matters."""

MAX_SIZE_PX = 4096
OSMESA_LIBRARIES = ("libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so")
_GL_MODULE = "mujoco.rendering.classic.gl_context"
_GLFW_NAMES = ("", "enable", "enabled", "on", "true", "1", "glfw", "glx")


# --- GL backend -----------------------------------------------------------------------------


def _osmesa_loadable() -> bool:
    """Whether the OSMesa software renderer (Debian ``libosmesa6``) can be loaded."""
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


def _canonical(backend: str) -> str:
    """MuJoCo's name for a ``MUJOCO_GL`` value: every GLFW spelling becomes ``glfw``."""
    backend = backend.strip().lower()
    return "glfw" if backend in _GLFW_NAMES else backend


def choose_gl_backend() -> str:
    """Pick MuJoCo's OpenGL backend and set ``MUJOCO_GL``; call it before the first ``import mujoco``.

    A ``MUJOCO_GL`` already set is kept. Otherwise, on Linux without ``DISPLAY`` (or
    ``WAYLAND_DISPLAY``), it sets ``osmesa`` if libOSMesa loads, else ``egl`` (Mesa 25.1
    dropped OSMesa, FIELD_NOTES 3.10). With a display, or off Linux, it leaves MuJoCo's
    default (GLFW, or CGL on macOS).

    Returns:
        The backend in use: ``osmesa``, ``egl``, ``glfw`` or the value of ``MUJOCO_GL``.

    Raises:
        RuntimeError: ``mujoco`` was imported already with another backend; MuJoCo cannot
            switch, so the process must set ``MUJOCO_GL`` (or call this) before importing it.
    """
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    headless = not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    if requested:
        backend = requested
    elif platform.system() == "Linux" and headless:
        backend = "osmesa" if _osmesa_loadable() else "egl"
    else:
        backend = "glfw"
    if "mujoco" in sys.modules:
        module = sys.modules.get(_GL_MODULE)
        # MuJoCo 4 imports its GL module with mujoco and freezes the choice there.
        imported = getattr(module, "_MUJOCO_GL", None) if module is not None else None
        if imported is not None and _canonical(imported) != _canonical(backend):
            raise RuntimeError(
                f"mujoco was imported with MUJOCO_GL={imported!r} ({_canonical(imported)}), but rendering "
                f"here needs {backend!r}; set MUJOCO_GL={backend} in the environment, or call "
                "bistable_robot.render.choose_gl_backend() before anything imports mujoco"
            )
        return _canonical(imported) if imported is not None else _canonical(backend)
    if not requested and backend != "glfw":
        os.environ["MUJOCO_GL"] = backend
    return _canonical(backend)


# --- ffmpeg ---------------------------------------------------------------------------------


def ensure_ffmpeg() -> str:
    """Path of the ffmpeg binary mediapy will use: Debian's on PATH, else the imageio-ffmpeg wheel's.

    Raises:
        RuntimeError: Neither is installed.
    """
    import mediapy

    on_path = shutil.which("ffmpeg")
    if on_path:
        return on_path
    try:
        import imageio_ffmpeg
    except ImportError:
        raise RuntimeError(
            "no ffmpeg binary: install Debian's ffmpeg (scripts/bootstrap.sh does) or the imageio-ffmpeg "
            "wheel (pip install imageio-ffmpeg)"
        ) from None
    path = imageio_ffmpeg.get_ffmpeg_exe()
    mediapy.set_ffmpeg(path)
    return path


# --- validation -----------------------------------------------------------------------------


def _require_positive(name: str, value, unit: str) -> float:
    """``value`` as a float, or a ValueError if it is not a finite number > 0."""
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not math.isfinite(value)
        or value <= 0
    ):
        raise ValueError(f"{name}={value!r} is not allowed; it must be a finite number > 0 {unit}")
    return float(value)


def _require_size(name: str, value) -> int:
    """``value`` as an int, or a ValueError if it is not an even integer in [16, 4096]."""
    if (
        isinstance(value, bool)
        or not isinstance(value, int | np.integer)
        or not 16 <= value <= MAX_SIZE_PX
        or value % 2
    ):
        # H.264 in yuv420p halves the chroma planes, so odd sizes do not encode.
        raise ValueError(
            f"{name}={value!r} px is not allowed; it must be an even integer in [16, {MAX_SIZE_PX}]"
        )
    return int(value)


# --- overlay --------------------------------------------------------------------------------


def _font(size_px: int):
    """matplotlib's DejaVu Sans Mono at ``size_px`` (monospace, so numbers do not jitter)."""
    import matplotlib
    from PIL import ImageFont

    path = Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSansMono.ttf"
    try:
        return ImageFont.truetype(str(path), size_px)
    except OSError:
        return ImageFont.load_default(size_px)


def _draw_text(frame: np.ndarray, lines: list[str], font) -> np.ndarray:
    """``frame`` (h, w, 3 uint8) with ``lines`` in white on a dark box at the top left."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    text = "\n".join(lines)
    margin = max(2, font.size // 4)
    _, _, right, bottom = draw.multiline_textbbox((margin, margin), text, font=font, spacing=1)
    draw.rectangle((0, 0, right + margin, bottom + margin), fill=(0, 0, 0))
    draw.multiline_text((margin, margin), text, font=font, fill=(255, 255, 255), spacing=1)
    return np.asarray(image)


def _frame_lines(time_s: float, phase: float, commanded: tuple[bool, bool, bool], levels) -> list[str]:
    """The overlay: time (s), gait phase (-), and per pad its command (on/off) and adhesion level."""
    lines = [f"t {time_s:6.2f} s  phase {phase:4.2f}"]
    for name, on, level in zip(("front", "middle", "rear"), commanded, levels, strict=True):
        lines.append(f"{name:<6} {'ON ' if on else 'off'} {level:4.2f}")
    return lines


# --- rendering ------------------------------------------------------------------------------


def render_video(
    scenario: str,
    *,
    frequency: float,
    seconds: float,
    output,
    width: int = 640,
    height: int = 480,
    fps: float = 30,
    camera: str | None = None,
    plain: bool = False,
    progress: bool = True,
    design=None,
    **simulator_overrides,
) -> dict:
    """Run the default :class:`~bistable_robot.gait.Gait` on a Simulator and write an MP4 of it.

    A frame is grabbed every ``1 / fps`` s of simulated time, starting at t = 0, so the video
    has ``round(seconds * fps)`` frames and plays in real time. Each frame shows the time (s),
    the gait phase (0-1) and, per pad, whether the gait commands it on and its adhesion level
    (1 = full force at 2.5 kV).

    Args:
        scenario: A name of :data:`bistable_robot.simulator.SCENARIOS`.
        frequency: Gait frequency (Hz), > 0.
        seconds: Simulated duration (s), > 0 and at least one frame long.
        output: Path of the ``.mp4`` file; its folder is created (the nearest existing folder on
            the way must be writable: checked before any work). Written atomically: a run that
            fails or is interrupted (Ctrl-C) leaves no file there, and any earlier one as it was.
        width, height: Frame size (px), even integers in [16, 4096].
        fps: Frames per second of simulated time (and of the video), > 0.
        camera: A camera of the scene; default ``gap_side`` for ``gap-acrylic``, else ``track``.
        plain: Turn off shadows and reflections: about 5-7 times faster under software GL
            (OSMesa, 320x240: 7 ms a frame instead of 47 ms), and no washed-out floor.
        progress: Show a tqdm progress bar (on stderr).
        design: The robot; default the calibrated design.
        **simulator_overrides: Design, settings and gait fields, as for
            :func:`~bistable_robot.simulator.simulate` (``bias_m``, ``timestep``, the gait's
            ``reverse``, ...), checked by :func:`bistable_robot.scenes.run_inputs`.

    Returns:
        ``frames``, ``width``, ``height``, ``fps``, ``seconds`` (of video), ``camera``, ``plain``,
        ``backend`` (MuJoCo's GL backend), ``wall_s`` (wall time of the whole run, simulation
        included), ``rendering_fps`` (frames / ``wall_s``), ``draw_fps`` (frames per second of
        the rendering, overlay and encoding alone) and ``output`` (the path, a str).

    Raises:
        ValueError: A bad argument; the message names it, its value and what is allowed.
        RuntimeError: No usable GL backend or ffmpeg binary.
        SimulationError: The simulation diverged.
    """
    frequency = _require_positive("frequency", frequency, "Hz")
    seconds = _require_positive("seconds", seconds, "s")
    fps = _require_positive("fps", fps, "frames/s")
    width = _require_size("width", width)
    height = _require_size("height", height)
    if not str(output).lower().endswith(".mp4"):
        raise ValueError(f"output={str(output)!r} is not allowed; it must be a file name ending in .mp4")
    frames = round(seconds * fps)
    if frames < 1:
        raise ValueError(
            f"seconds={seconds!r} is not allowed at fps={fps:g}; it must be at least one frame, {1 / fps:g} s"
        )
    if camera is not None and (not isinstance(camera, str) or not camera):
        raise ValueError(f"camera={camera!r} is not allowed; it must be a camera name of the scene")
    check_writable(output, "output", make_folders=True)

    started = time.perf_counter()
    backend = choose_gl_backend()
    import mediapy
    import mujoco
    from tqdm import tqdm

    from bistable_robot.scenes import run_inputs
    from bistable_robot.simulator import Simulator

    inputs = run_inputs(scenario, frequency=frequency, design=design, overrides=simulator_overrides)
    gait = inputs.gait
    ensure_ffmpeg()
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    font = _font(max(8, height // 24))
    draw_s = 0.0
    with Simulator(scenario, design=inputs.design, settings=inputs.settings) as sim:
        model, data = sim.model, sim.data
        camera = camera or SCENARIO_CAMERAS.get(scenario, DEFAULT_CAMERA)
        names = [model.camera(i).name for i in range(model.ncam)]
        if camera not in names:
            raise ValueError(f"camera={camera!r} is not a camera of scenario {scenario!r}; allowed: {names}")
        # The offscreen framebuffer is sized from the model when the renderer is made (default 640x480).
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        half_step = 0.5 * model.opt.timestep
        renderer = None
        try:
            renderer = mujoco.Renderer(model, height=height, width=width)
            if plain:
                # The shadow-map and mirror passes dominate the cost of software rendering.
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False

            def write_frames(path: str) -> None:
                try:
                    encode_frames(path)
                except RuntimeError as error:
                    # Ctrl-C reaches ffmpeg too, and mediapy's close then reports its exit as a
                    # RuntimeError that would hide the interrupt.
                    if isinstance(error.__context__, KeyboardInterrupt):
                        raise error.__context__ from None
                    raise

            def encode_frames(path: str) -> None:
                nonlocal draw_s
                with mediapy.VideoWriter(path, shape=(height, width), fps=fps) as writer:
                    bar = tqdm(range(frames), desc=f"render {scenario}", unit="frame", disable=not progress)
                    for k in bar:
                        # Frame k shows the state at k / fps, to within half a timestep.
                        while data.time < k / fps - half_step:
                            sim.step(gait(data.time, sim))
                        sim.check_warnings()
                        tick = time.perf_counter()
                        renderer.update_scene(data, camera=camera)
                        command = gait(data.time, sim)
                        outer, middle = command.outer_pads > 0.0, command.middle_pad > 0.0
                        lines = _frame_lines(
                            data.time, gait.phase(data.time), (outer, middle, outer), sim.pad_levels
                        )
                        writer.add_image(_draw_text(renderer.render(), lines, font))
                        draw_s += time.perf_counter() - tick

            # Through a temporary .mp4 (ffmpeg picks the format by extension): a run that fails
            # or is killed leaves no partial video under the name asked for.
            atomic_write(output, write_frames, suffix=".mp4")
        finally:
            if renderer is not None:
                renderer.close()
    wall_s = time.perf_counter() - started
    return {
        "frames": frames,
        "width": width,
        "height": height,
        "fps": fps,
        "seconds": frames / fps,
        "camera": camera,
        "plain": bool(plain),
        "backend": backend,
        "wall_s": wall_s,
        "rendering_fps": frames / wall_s,
        "draw_fps": frames / draw_s if draw_s > 0 else math.inf,
        "output": str(output),
    }
