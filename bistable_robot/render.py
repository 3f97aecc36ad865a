"""Headless MP4 videos of a gait run: the mechanism as solved, its states in colour, scale and progress.

Each frame is MuJoCo's view of the model plus what the model has no geometry for, added to
the ``mjvScene`` from Python (:class:`FrameRenderer`, shapes from :mod:`bistable_robot.drawing`):
the links bent as the elastica solution at the shuttle's displacement, the membrane's sectors
coloured by their voltage, the pads by adhesion level, a millimetre ruler and the front edge's
trail; optionally time traces under it (:class:`Panel`). Nothing is written into the model.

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

import itertools
import math
import shutil
import time
from pathlib import Path

import numpy as np

from bistable_robot.atomic import atomic_write, check_writable
from bistable_robot.gl_backend import (  # noqa: F401  (re-exported)
    OSMESA_LIBRARIES,
    _canonical,
    _osmesa_loadable,
    choose_gl_backend,
)

MAX_SIZE_PX = 4096


# --- GL backend -----------------------------------------------------------------------------

# The GL-backend choice lives in bistable_robot.gl_backend (import bistable_robot makes it, before
# anything imports mujoco); re-exported here under the names it always had.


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


def _frame_lines(
    time_s: float,
    phase: float,
    travelled_m: float,
    sector_voltages_v,
    commanded: tuple[bool, bool, bool],
    levels,
    vertical: bool,
) -> list[str]:
    """The overlay: time (s), gait phase (-), distance travelled (mm, along +x: up the wall in the
    vertical scenes), the sectors' voltages (kV), and per pad its command (on/off) and adhesion
    level (the pads' colours show the level too)."""
    way = "climbed" if vertical else "travelled"
    lines = [
        f"t {time_s:6.2f} s  phase {phase:4.2f}",
        f"{way} {travelled_m * 1e3:+6.1f} mm",
        f"sector I {sector_voltages_v[0] / 1e3:3.1f} kV  II {sector_voltages_v[1] / 1e3:3.1f} kV",
    ]
    pads = "  ".join(
        f"{name} {'ON ' if on else 'off'} {level:4.2f}"
        for name, on, level in zip(("F", "M", "R"), commanded, levels, strict=True)
    )
    lines.append(f"pads {pads}")
    if vertical:
        lines.append("gravity: down the picture")
    return lines


# --- the 3-D view ---------------------------------------------------------------------------

CAMERAS = ("fixed", "follow")
"""Cameras placed from Python (any camera of the scene may be named as well). ``fixed`` frames the
robot at its start and the travel expected (one shuttle stroke ``a5 - a1`` per gait cycle, an
upper bound) and never moves, so the progress shows against the ruler; ``follow`` keeps the
frame centred. Both look from in front (-y), 50 deg down, +x to the right; in the vertical scenes
from in front of the wall (30 deg off its normal) with +x, the climb, up the picture and gravity
down; in the gap scene from the side, 30 deg down, with the ceiling's near half cut away."""
DEFAULT_CAMERA = "fixed"

RULER_Y_M = -0.031
"""y (m, world) of the ruler's baseline: just outside the frame's rim (-26.5 mm)."""
TICK_LENGTH_M = (1.5e-3, 3e-3, 5e-3)
"""Ruler ticks (m) every 1, 5 and 10 mm."""
MIN_LINK_RADIUS_M = 0.25e-3
"""Drawn links are at least this thick (m): the calibrated 0.26 mm link would be about one
pixel wide at 640 px."""
RIM_WIDTH_M = 1.5e-3
"""The PETG frame's rim as drawn (m; the paper gives only its 50 mm inside)."""
TRAIL_POINTS = 300
"""At most this many trail marks (older ones are thinned)."""
_Z_MEMBRANE_M, _Z_LINKS_M, _Z_RULER_M = 0.9e-3, 1.05e-3, 2e-5
_LINK_RGBA = (0.08, 0.12, 0.16, 1.0)
_RIM_RGBA = (0.2, 0.33, 0.28, 1.0)
_STRIP_RGBA = (0.85, 0.85, 0.9, 0.22)
_TICK_RGBA = (0.05, 0.05, 0.05, 1.0)
_TRAIL_RGBA = (0.1, 0.35, 0.9, 1.0)
_POINTER_RGBA = (0.9, 0.1, 0.1, 1.0)
_START_RGBA = (0.1, 0.6, 0.2, 1.0)


def panel_rows(height: int) -> int:
    """Rows (px) the panel adds under a 3-D view ``height`` px high: half of it, even (at least 16)."""
    return 2 * max(8, round(0.25 * height))


class FrameRenderer:
    """The 3-D view of one :class:`~bistable_robot.simulator.Simulator`, with what its model lacks.

    Per frame, after ``update_scene`` and without writing the model, it adds to the
    ``mjvScene``: the four links as their elastica shapes at the shuttle's displacement
    (:class:`~bistable_robot.drawing.LinkShapes`, solved once), the membrane's sectors coloured
    by their voltage and the strips between the links, the frame's rim (the model's frame plate
    is hidden: it would cover the membrane), a millimetre ruler on the substrate with its zero at
    the frame's front edge at the start, the front edge's trail and a pointer at it, and, in the
    payload scene, the thread. It recolours the pads by adhesion level and cuts the gap's
    ceiling away over its near half (y < 0).

    Args:
        sim: The simulator (its model and data are read, never written).
        width, height: Image size (px).
        camera: A name of :data:`CAMERAS` or a camera of the scene.
        plain: No shadows or reflections.
        travel_m: Travel (m, signed along +x) the ``fixed`` camera and the ruler make room for.
    """

    def __init__(
        self,
        sim,
        *,
        width: int,
        height: int,
        camera: str = DEFAULT_CAMERA,
        plain: bool = False,
        travel_m: float = 0.0,
    ):
        import mujoco

        from bistable_robot.drawing import LinkShapes, ruler_ticks
        from bistable_robot.scenes import VERTICAL_SCENARIOS

        self._mj, self.sim, self.width, self.height = mujoco, sim, width, height
        model, data = sim.model, sim.data
        names = [model.camera(i).name for i in range(model.ncam)]
        if not isinstance(camera, str) or (camera not in CAMERAS and camera not in names):
            raise ValueError(
                f"camera={camera!r} is not a camera of scenario {sim.scenario!r}; "
                f"allowed: {[*CAMERAS, *names]}"
            )
        self.camera, self.vertical = camera, sim.scenario in VERTICAL_SCENARIOS
        self._gap = sim.scenario.startswith("gap")
        # The offscreen framebuffer is sized from the model when the renderer is made (default 640x480).
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        self.renderer = mujoco.Renderer(model, height=height, width=width)
        if plain:
            # The shadow-map and mirror passes dominate the cost of software rendering.
            self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
            self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        self.shapes = LinkShapes.solve(sim.actuator, tuple(model.joint("shuttle_slide").range))
        self._link_radius = max(0.5 * self.shapes.link_width_m, MIN_LINK_RADIUS_M)
        self._frame = model.body("frame").id
        self._front = model.site("frame_front").id
        self._pads = [model.geom(f"pad_{name}_visual").id for name in ("front", "middle", "rear")]
        self._hidden = model.geom("frame_visual").id
        self._ceiling = model.geom("ceiling").id if self._gap else -1
        self._thread = (
            (model.site("payload_hook").id, model.site("payload_mount").id)
            if "payload" in sim.scenario
            else None
        )
        self.start_front_x_m = float(data.site_xpos[self._front, 0])
        self.start_x_m = sim.frame_x_m
        reach = 0.5 * sim.design.actuator.frame_length_m + 0.5 * sim.design.pads.diameter_m + 5e-3
        centre = float(data.xpos[self._frame, 0])
        self._view_x = (centre - reach + min(travel_m, 0.0), centre + reach + max(travel_m, 0.0))
        ruler = (self._view_x[0] - self.start_front_x_m, self._view_x[1] - self.start_front_x_m)
        self._ticks = [(self.start_front_x_m + x, rank) for x, rank in ruler_ticks(*ruler)]
        self._labels = [(x, round((x - self.start_front_x_m) * 1e3)) for x, rank in self._ticks if rank == 2]
        self._trail: list[float] = []
        self._free = mujoco.MjvCamera()
        self._free.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._label_font = _font(max(8, height // 36))

    # --- scene geoms ---

    def _geom(self, kind, size, pos, mat, rgba):
        scene = self.renderer.scene
        if scene.ngeom >= scene.maxgeom:
            raise RuntimeError(f"the scene is full ({scene.maxgeom} geoms); render a shorter stretch")
        geom = scene.geoms[scene.ngeom]
        self._mj.mjv_initGeom(geom, kind, size, pos, mat, np.asarray(rgba, np.float32))
        scene.ngeom += 1
        return geom

    def _bar(self, a, b, half_width: float, rgba) -> None:
        """A square bar from ``a`` to ``b`` (world, m), its faces along the frame's normal.

        Boxes, not capsules: under software GL a capsule's hundreds of triangles made the
        decorated frame 2.3 times as slow to render as the bare one; a box has 12."""
        a, b = np.asarray(a, float), np.asarray(b, float)
        along = b - a
        length = float(np.linalg.norm(along))
        if length == 0.0:
            return
        x = along / length
        y = np.cross(self._rot[:, 2], x)
        y /= np.linalg.norm(y) + 1e-30
        mat = np.column_stack([x, y, np.cross(x, y)])
        # Half a width longer at each end, so that a chain of bars has no gaps at its bends.
        self._box(0.5 * (a + b), (0.5 * length + half_width, half_width, half_width), rgba, mat)

    def _box(self, centre, half, rgba, mat=None) -> None:
        mat = np.eye(3) if mat is None else mat
        self._geom(
            self._mj.mjtGeom.mjGEOM_BOX, np.asarray(half, float), np.asarray(centre, float), mat.ravel(), rgba
        )

    def _triangles(self, corners: np.ndarray, rgba) -> None:
        """Triangles (k, 3, 3) in world coordinates, each facing up (+z of the frame)."""
        # A triangle geom spans its frame's x and y axes from pos; a sheared frame makes any triangle.
        edges = corners[:, 1:] - corners[:, :1]
        normal = np.cross(edges[:, 0], edges[:, 1])
        flip = normal @ self._rot[:, 2] < 0.0
        edges[flip] = edges[flip][:, ::-1]
        normal[flip] *= -1.0
        normal /= np.linalg.norm(normal, axis=1, keepdims=True) + 1e-30
        ones = np.ones(3)
        for p0, (e1, e2), n in zip(corners[:, 0], edges, normal, strict=True):
            mat = np.column_stack([e1, e2, n]).ravel()
            self._geom(self._mj.mjtGeom.mjGEOM_TRIANGLE, ones, p0, mat, rgba)

    def _world(self, xy: np.ndarray, z: float) -> np.ndarray:
        """Frame-body points ``xy`` (..., 2) at height ``z`` (m) in world coordinates."""
        local = np.concatenate([xy, np.full((*xy.shape[:-1], 1), z)], axis=-1)
        return local @ self._rot.T + self._pos

    # --- per frame ---

    def _place_camera(self) -> None:
        """Point the scene's GL cameras (both eyes) as :data:`CAMERAS` says."""
        model, data = self.sim.model, self.sim.data
        if self.vertical:
            tilt = math.radians(30.0)
            forward, up = np.array([0.0, math.sin(tilt), -math.cos(tilt)]), np.array([1.0, 0.0, 0.0])
        else:
            tilt = math.radians(30.0 if self._gap else 50.0)
            forward = np.array([0.0, math.cos(tilt), -math.sin(tilt)])
            up = np.array([0.0, math.sin(tilt), math.cos(tilt)])
        if self.camera == "fixed":
            low, high = self._view_x
        else:  # follow: the robot, pads included, and 8 mm either side
            x = float(data.xpos[self._frame, 0])
            half = 0.5 * (self.sim.design.actuator.frame_length_m + self.sim.design.pads.diameter_m) + 8e-3
            low, high = x - half, x + half
        lookat = np.array([0.5 * (low + high), 0.5 * RULER_Y_M + 9e-3, 0.0])
        if self._gap:  # the ceiling's section and the robot under it
            lookat[2] = 0.5 * self.sim.design.scene.gap_height_m
        tan_half = math.tan(math.radians(0.5 * model.vis.global_.fovy))
        along = 0.5 * (high - low) * 1.08
        # Along x the picture's width (horizontal scenes) or height (vertical); across, the robot's
        # width, the ruler below it, foreshortened by the view's tilt.
        across = 0.5 * (0.5 * self.sim.design.actuator.frame_length_m + RIM_WIDTH_M - RULER_Y_M + 8e-3) * 1.1
        aspect = self.width / self.height
        if self.vertical:
            distance = max(along / tan_half, across / (tan_half * aspect))
        else:
            distance = max(along / (tan_half * aspect), across * math.sin(tilt) / tan_half)
        for eye in self.renderer.scene.camera:
            eye.pos[:] = lookat - distance * forward
            eye.forward[:] = forward
            eye.up[:] = up

    def _decorate(self) -> None:
        mj, sim, scene = self._mj, self.sim, self.renderer.scene
        data = sim.data
        self._pos, self._rot = data.xpos[self._frame].copy(), data.xmat[self._frame].reshape(3, 3).copy()
        for i in range(scene.ngeom):
            geom = scene.geoms[i]
            if geom.objtype != mj.mjtObj.mjOBJ_GEOM:
                continue
            if geom.objid in self._pads:
                index = self._pads.index(geom.objid)
                geom.rgba[:] = _pad_rgba(sim.pad_levels[index])
                if index == 1:  # the middle disc overlaps the outer ones (models/README.md): no z-fighting
                    geom.pos[:] += 2e-5 * self._rot[:, 2]
            elif geom.objid == self._hidden:
                geom.rgba[3] = 0.0  # the frame plate: the rim and the membrane are drawn instead
            elif geom.objid == self._ceiling:
                # Cut away the near half (y < 0): the robot under the ceiling stays in view.
                half_y = 0.5 * geom.size[1]
                geom.size[1] = half_y
                geom.pos[1] += half_y
                geom.rgba[:] = (0.3, 0.5, 0.85, 0.5)
            elif self._thread is not None and geom.objid == sim.model.geom("payload_geom").id:
                geom.rgba[:] = (0.55, 0.55, 0.62, 1.0)
        u = sim.shuttle_u_m
        shapes = self.shapes
        links = shapes.links_at(u)
        self._membrane(links, u)
        for link in self._world(links, _Z_LINKS_M):
            for a, b in itertools.pairwise(link):
                self._bar(a, b, self._link_radius, _LINK_RGBA)
        self._rim()
        self._ruler()
        if self._thread is not None:
            hook, mount = self._thread
            self._bar(data.site_xpos[hook], data.site_xpos[mount], 0.15e-3, (0.9, 0.9, 0.9, 1.0))

    def _membrane(self, links: np.ndarray, u: float) -> None:
        from bistable_robot.drawing import sector_triangles

        shapes = self.shapes
        for corners, voltage in zip(
            sector_triangles(links, u, shapes.shuttle_half_m, shapes.frame_half_m),
            self.sim.sector_voltages_v,
            strict=True,
        ):
            self._triangles(self._world(corners, _Z_MEMBRANE_M), _sector_rgba(voltage))
        for a, b in ((links[0], links[1]), (links[2], links[3])):  # the strips between a side's links
            quads = np.stack([a[:-1], a[1:], b[1:], b[:-1]], axis=1)
            strips = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
            self._triangles(self._world(strips, _Z_MEMBRANE_M), _STRIP_RGBA)

    def _rim(self) -> None:
        inner, w = self.shapes.frame_half_m, RIM_WIDTH_M
        half_z = 0.5 * 1.1e-3
        for centre, half in (
            ((0.0, inner + 0.5 * w), (inner + w, 0.5 * w)),
            ((0.0, -inner - 0.5 * w), (inner + w, 0.5 * w)),
            ((inner + 0.5 * w, 0.0), (0.5 * w, inner)),
            ((-inner - 0.5 * w, 0.0), (0.5 * w, inner)),
        ):
            world = self._world(np.array(centre), 0.1e-3 + half_z)
            self._box(world, (*half, half_z), _RIM_RGBA, self._rot)

    def _ruler(self) -> None:
        """Ticks along x on the substrate, the start, the front edge's trail and a pointer at it."""
        width = 0.12e-3
        low, high = self._ticks[0][0], self._ticks[-1][0]
        self._box(
            (0.5 * (low + high), RULER_Y_M, _Z_RULER_M), (0.5 * (high - low), width, _Z_RULER_M), _TICK_RGBA
        )
        for x, rank in self._ticks:
            length = TICK_LENGTH_M[rank]
            self._box(
                (x, RULER_Y_M - 0.5 * length, _Z_RULER_M), (width, 0.5 * length, _Z_RULER_M), _TICK_RGBA
            )
        front = float(self.sim.data.site_xpos[self._front, 0])
        self._trail.append(front)
        if len(self._trail) > TRAIL_POINTS:
            self._trail = self._trail[::2]
        size = np.array([0.35e-3, 0.35e-3, _Z_RULER_M])
        for x in self._trail:
            centre = np.array([x, RULER_Y_M + 1e-3, 2 * _Z_RULER_M])
            self._box(centre, size, _TRAIL_RGBA)
        y_top, y_bottom = RULER_Y_M + 3e-3, RULER_Y_M - TICK_LENGTH_M[2] - 1e-3
        start = self.start_front_x_m
        self._bar((start, y_top, 0.1e-3), (start, y_bottom, 0.1e-3), 0.25e-3, _START_RGBA)
        self._bar((front, y_top, 0.3e-3), (front, y_bottom, 0.3e-3), 0.3e-3, _POINTER_RGBA)

    def project(self, points) -> np.ndarray:
        """Pixel ``(column, row)`` of world points ``(..., 3)`` (m) in the last rendered view."""
        scene = self.renderer.scene
        eye = self._mj.mjv_averageCamera(scene.camera[0], scene.camera[1])
        forward, up = np.array(eye.forward), np.array(eye.up)
        right = np.cross(forward, up)
        rel = np.asarray(points, float) - np.array(eye.pos)
        depth = rel @ forward
        x, y = eye.frustum_near * (rel @ right) / depth, eye.frustum_near * (rel @ up) / depth
        half_h = 0.5 * (eye.frustum_top - eye.frustum_bottom)
        half_w = eye.frustum_width or half_h * self.width / self.height
        col = (0.5 + 0.5 * (x - eye.frustum_center) / half_w) * self.width
        row = (0.5 - 0.5 * (y - 0.5 * (eye.frustum_top + eye.frustum_bottom)) / half_h) * self.height
        return np.stack([col, row], axis=-1)

    def render(self, lines: list[str] | None = None, font=None) -> np.ndarray:
        """The current state as an image (height, width, 3) uint8, with ``lines`` of text at the
        top left and the ruler's numbers (mm from the start of the front edge)."""
        from PIL import Image, ImageDraw

        if self.camera in CAMERAS:
            self.renderer.update_scene(self.sim.data, camera=self._free)
            self._place_camera()
        else:
            self.renderer.update_scene(self.sim.data, camera=self.camera)
        self._decorate()
        image = Image.fromarray(self.renderer.render())
        draw = ImageDraw.Draw(image)
        y = RULER_Y_M - TICK_LENGTH_M[2] - 2.5e-3
        for (col, row), (_, mm) in zip(
            self.project([(x, y, 0.0) for x, _ in self._labels]), self._labels, strict=True
        ):
            if 0 <= col < self.width and 0 <= row < self.height:
                draw.text((col, row), f"{mm}", font=self._label_font, fill=(0, 0, 0), anchor="mm")
        if self._gap:
            model = self.sim.model
            x = model.geom_pos[self._ceiling, 0] - model.geom_size[self._ceiling, 0]
            gap_mm = 1e3 * self.sim.design.scene.gap_height_m
            top = 2.0 * model.geom_size[self._ceiling, 2] + self.sim.design.scene.gap_height_m
            col, row = self.project([x, 0.0, top])
            label = f"ceiling, {gap_mm:.1f} mm gap"
            draw.text((col, row - 4), label, font=self._label_font, fill=(0, 0, 0), anchor="lb")
        frame = np.asarray(image)
        return _draw_text(frame, lines, font) if lines else frame

    def close(self) -> None:
        self.renderer.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _pad_rgba(level: float):
    from bistable_robot.drawing import pad_rgba

    return pad_rgba(level)


def _sector_rgba(voltage_v: float):
    from bistable_robot.drawing import sector_rgba

    return sector_rgba(voltage_v)


# --- the panel ------------------------------------------------------------------------------


class Panel:
    """Time traces under the picture: shuttle displacement, frame position and pad levels.

    Drawn with matplotlib (Agg) once; each frame restores the blank axes and redraws only the
    lines (blitting): 12 ms a frame at 640 x 240 px, where redrawing the figure took 370 ms
    (measured on the 2-core development machine, under load). An axis whose
    data leave its range is widened and the whole figure redrawn once.

    Args:
        width, rows: Image size (px).
        seconds: Time axis (s).
        u_range_mm: Shuttle displacement axis (mm), e.g. the shuttle's stops.
        x_range_mm: Frame position axis (mm, from the start), widened as needed.
    """

    def __init__(self, width: int, rows: int, *, seconds: float, u_range_mm, x_range_mm):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        dpi = 100
        self.figure = Figure(figsize=(width / dpi, rows / dpi), dpi=dpi, facecolor="white")
        self.canvas = FigureCanvasAgg(self.figure)
        size = max(5.0, rows / 34)
        axes = self.figure.subplots(3, 1, sharex=True)
        self.figure.subplots_adjust(left=0.12, right=0.98, top=0.97, bottom=0.13, hspace=0.12)
        labels = ("shuttle\nu (mm)", "frame\nx (mm)", "pad\nlevel")
        ranges = (u_range_mm, x_range_mm, (-0.05, 1.1))
        for ax, label, limits in zip(axes, labels, ranges, strict=True):
            ax.set_xlim(0.0, seconds)
            ax.set_ylim(*limits)
            ax.set_ylabel(label, fontsize=size)
            ax.tick_params(labelsize=size, length=2, pad=1)
            ax.grid(True, lw=0.3)
        axes[-1].set_xlabel("time (s)", fontsize=size, labelpad=1)
        self.axes = axes
        self.lines = [
            axes[0].plot([], [], color="#1f3a93", lw=1.2, animated=True)[0],
            axes[1].plot([], [], color="#2a7f3f", lw=1.2, animated=True)[0],
        ]
        for name, colour in zip(("front", "middle", "rear"), ("#e07000", "#8a2be2", "#c0392b"), strict=True):
            self.lines.append(axes[2].plot([], [], color=colour, lw=1.0, label=name, animated=True)[0])
        axes[2].legend(loc="upper right", fontsize=size * 0.9, ncol=3, frameon=False, handlelength=1.2)
        self._data: list[list[float]] = [[] for _ in range(6)]
        self._background = None

    def _redraw(self) -> None:
        self.canvas.draw()
        self._background = self.canvas.copy_from_bbox(self.figure.bbox)

    def image(self, time_s: float, u_mm: float, x_mm: float, levels) -> np.ndarray:
        """The panel up to ``time_s`` with this frame's values appended, (rows, width, 3) uint8."""
        for series, value in zip(self._data, (time_s, u_mm, x_mm, *levels), strict=True):
            series.append(float(value))
        ax = self.axes[1]
        low, high = ax.get_ylim()
        if not low <= x_mm <= high or self._background is None:
            span = max(high - low, 1.0)
            ax.set_ylim(min(low, x_mm - 0.1 * span), max(high, x_mm + 0.1 * span))
            self._redraw()
        self.canvas.restore_region(self._background)
        t = self._data[0]
        for line, series in zip(self.lines, self._data[1:], strict=True):
            line.set_data(t, series)
            line.axes.draw_artist(line)
        return np.asarray(self.canvas.buffer_rgba())[:, :, :3].copy()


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
    panel: bool = False,
    progress: bool = True,
    design=None,
    **simulator_overrides,
) -> dict:
    """Run the default :class:`~bistable_robot.gait.Gait` on a Simulator and write an MP4 of it.

    A frame is grabbed every ``1 / fps`` s of simulated time, starting at t = 0, so the video
    has ``round(seconds * fps)`` frames and plays in real time. Each frame shows the robot as
    :class:`FrameRenderer` draws it (links bent as solved, sectors coloured by voltage, pads by
    adhesion level, a millimetre ruler and the front edge's trail) and, as text, the time (s),
    the gait phase (0-1), the distance travelled (mm), the sectors' voltages (kV) and, per pad,
    whether the gait commands it on and its adhesion level (1 = full force at 2.5 kV).

    Size: the 3-D view is ``width`` x ``height``; ``panel=True`` stacks :class:`Panel` under it,
    :func:`panel_rows` (``height``) rows more (640 x 480 gives a 640 x 720 video).

    Args:
        scenario: A name of :data:`bistable_robot.simulator.SCENARIOS`.
        frequency: Gait frequency (Hz), > 0.
        seconds: Simulated duration (s), > 0 and at least one frame long.
        output: Path of the ``.mp4`` file; its folder is created (the nearest existing folder on
            the way must be writable: checked before any work). Written atomically: a run that
            fails or is interrupted (Ctrl-C) leaves no file there, and any earlier one as it was.
        width, height: Size (px) of the 3-D view, even integers in [16, 4096].
        fps: Frames per second of simulated time (and of the video), > 0.
        camera: ``"fixed"`` (default), ``"follow"`` (:data:`CAMERAS`) or a camera of the scene
            by name (``track``, ``side``; ``gap_side`` in ``gap-acrylic``).
        plain: Turn off shadows and reflections: several times faster under software GL
            (OSMesa), and no washed-out floor.
        panel: Add the time traces under the view (:class:`Panel`).
        progress: Show a tqdm progress bar (on stderr).
        design: The robot; default the calibrated design.
        **simulator_overrides: Design, settings and gait fields, as for
            :func:`~bistable_robot.simulator.simulate` (``bias_m``, ``timestep``, the gait's
            ``reverse``, ...), checked by :func:`bistable_robot.scenes.run_inputs`.

    Returns:
        ``frames``, ``width``, ``height`` (the 3-D view), ``panel_rows`` (0 without the panel),
        ``video_width``, ``video_height`` (the file's), ``fps``, ``seconds`` (of video), ``camera``,
        ``plain``, ``panel``, ``backend`` (MuJoCo's GL backend), ``wall_s`` (wall time of the
        whole run, simulation included), ``rendering_fps`` (frames / ``wall_s``), ``draw_fps``
        (frames per second of the drawing, panel and encoding alone) and ``output`` (a str).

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
        raise ValueError(
            f"camera={camera!r} is not allowed; it must be {CAMERAS} or a camera name of the scene"
        )
    if not isinstance(panel, bool):
        raise ValueError(f"panel={panel!r} is not allowed; it must be True or False")
    check_writable(output, "output", make_folders=True)

    started = time.perf_counter()
    backend = choose_gl_backend()
    import mediapy
    from tqdm import tqdm

    from bistable_robot.scenes import run_inputs
    from bistable_robot.simulator import Simulator

    inputs = run_inputs(scenario, frequency=frequency, design=design, overrides=simulator_overrides)
    gait = inputs.gait
    ensure_ffmpeg()
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    font = _font(max(8, height // 26))
    rows = panel_rows(height) if panel else 0
    draw_s = 0.0
    with Simulator(scenario, design=inputs.design, settings=inputs.settings) as sim:
        model, data = sim.model, sim.data
        camera = camera or DEFAULT_CAMERA
        equilibria = sim.actuator.equilibria
        # An upper bound of the travel: one whole stroke a5 - a1 per cycle.
        stroke = equilibria["a5_m"] - equilibria["a1_m"]
        travel = (-1.0 if gait.reverse else 1.0) * stroke * frequency * seconds
        fine_s = model.opt.timestep
        picture = None
        try:
            picture = FrameRenderer(
                sim, width=width, height=height, camera=camera, plain=plain, travel_m=travel
            )
            traces = None
            if panel:
                u_range = tuple(1e3 * model.joint("shuttle_slide").range)
                x_range = sorted((-1.0, 1e3 * travel * 0.6))
                traces = Panel(width, rows, seconds=frames / fps, u_range_mm=u_range, x_range_mm=x_range)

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
                with mediapy.VideoWriter(path, shape=(height + rows, width), fps=fps) as writer:
                    bar = tqdm(range(frames), desc=f"render {scenario}", unit="frame", disable=not progress)
                    for k in bar:
                        # Frame k shows the state at k / fps, to within half a fine step.
                        until = round(k / fps / fine_s)
                        while sim.tick < until:
                            sim.advance(gait, until)
                        sim.check_warnings()
                        tick = time.perf_counter()
                        command = gait(data.time, sim)
                        outer, middle = command.outer_pads > 0.0, command.middle_pad > 0.0
                        travelled = sim.frame_x_m - picture.start_x_m
                        lines = _frame_lines(
                            data.time,
                            gait.phase(data.time),
                            travelled,
                            sim.sector_voltages_v,
                            (outer, middle, outer),
                            sim.pad_levels,
                            picture.vertical,
                        )
                        image = picture.render(lines, font)
                        if traces is not None:
                            below = traces.image(
                                data.time, 1e3 * sim.shuttle_u_m, 1e3 * travelled, sim.pad_levels
                            )
                            image = np.concatenate([image, below])
                        writer.add_image(image)
                        draw_s += time.perf_counter() - tick

            # Through a temporary .mp4 (ffmpeg picks the format by extension): a run that fails
            # or is killed leaves no partial video under the name asked for.
            atomic_write(output, write_frames, suffix=".mp4")
        finally:
            if picture is not None:
                picture.close()
    wall_s = time.perf_counter() - started
    return {
        "frames": frames,
        "width": width,
        "height": height,
        "panel_rows": rows,
        "video_width": width,
        "video_height": height + rows,
        "fps": fps,
        "seconds": frames / fps,
        "camera": camera,
        "plain": bool(plain),
        "panel": panel,
        "backend": backend,
        "wall_s": wall_s,
        "rendering_fps": frames / wall_s,
        "draw_fps": frames / draw_s if draw_s > 0 else math.inf,
        "output": str(output),
    }
