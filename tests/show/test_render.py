"""The headless video renderer: GL backend choice, a real video decoded back, input checks.

Rendering runs in subprocesses: MUJOCO_GL is read once, at ``import mujoco``, and other test
modules import mujoco (through the simulator) before this one runs, so only a fresh
interpreter can exercise :func:`~bistable_robot.show.render.choose_gl_backend` as the CLI uses it.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from bistable_robot.show import render

PYTHON = sys.executable


def _run(code: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter; fail with its stderr if it exits non-zero."""
    done = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    return done


def _headless_env(**extra: str) -> dict[str, str]:
    """This environment without a display or a MUJOCO_GL choice, plus ``extra``."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")}
    return env | extra


def _decode(path) -> np.ndarray:
    """All frames of ``path`` as an (n, h, w, 3) uint8 array, decoded by the ffmpeg binary mediapy uses."""
    ffmpeg = render.ensure_ffmpeg()
    # The stream's size from ffmpeg's own banner, so a wrong size cannot pass as more frames.
    probe = subprocess.run([ffmpeg, "-hide_banner", "-i", str(path)], capture_output=True, text=True)
    width, height = map(int, re.search(r"Video: .*?, (\d{2,5})x(\d{2,5})", probe.stderr).groups())
    raw = subprocess.run(
        [ffmpeg, "-v", "error", "-i", str(path), "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
        capture_output=True,
        check=True,
    ).stdout
    frame_bytes = width * height * 3
    assert len(raw) % frame_bytes == 0
    return np.frombuffer(raw, np.uint8).reshape(-1, height, width, 3)


def test_building_the_cli_does_not_import_mujoco():
    # The render command must be able to choose the GL backend before mujoco is imported.
    code = "import sys, bistable_robot.cli as c; c.build_parser(); print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_two_second_video_renders_and_decodes(tmp_path):
    output = tmp_path / "crawl.mp4"
    code = (
        "import json\n"
        "from bistable_robot.show.render import choose_gl_backend, render_video\n"
        "choose_gl_backend()\n"
        f"r = render_video('horizontal-acrylic', frequency=1.0, seconds=2.0, output={str(output)!r},\n"
        "                 width=160, height=120, fps=10, progress=False)\n"
        "print(json.dumps(r))\n"
    )
    result = json.loads(_run(code).stdout.splitlines()[-1])
    assert result["frames"] == 20
    assert (result["width"], result["height"], result["fps"], result["seconds"]) == (160, 120, 10.0, 2.0)
    assert result["camera"] == "top"  # the default on the floor (render.default_camera)
    assert result["output"] == str(output)
    assert result["rendering_fps"] == pytest.approx(20 / result["wall_s"])
    assert result["draw_fps"] >= result["rendering_fps"] > 0.0

    frames = _decode(output)
    assert frames.shape == (20, 120, 160, 3)
    # The overlay box sits at the top left: mostly black, with white text in it.
    box = frames[:, 2:10, 2:60].astype(int)
    assert np.median(box) < 40
    assert (box.max(axis=(1, 2, 3)) > 200).all()
    # The time in the overlay advances, so the first and last boxes differ (lossy codec: a margin).
    assert np.abs(box[0] - box[-1]).mean() > 5
    # Below the box the scene is rendered, not a blank buffer.
    assert frames[:, 60:, :].std() > 5


def test_cli_command_prints_one_summary_line_and_rejects_a_bad_camera(tmp_path):
    output = tmp_path / "cli.mp4"
    code = (
        "import argparse\n"
        "from bistable_robot.cli import add_render_command\n"
        "parser = argparse.ArgumentParser()\n"
        "add_render_command(parser.add_subparsers(dest='command', required=True))\n"
        "common = ['render', '--scenario', 'gap-acrylic', '--frequency', '2', '--seconds', '0.4',\n"
        f"          '-o', {str(output)!r}, '--width', '64', '--height', '48', '--fps', '10', '--plain']\n"
        "try:\n"
        "    bad = parser.parse_args([*common, '--camera', 'nope'])\n"
        "    bad.run(bad)\n"
        "except ValueError as error:\n"
        "    print('ValueError:', error)\n"
        "args = parser.parse_args(common)\n"
        "assert args.func is args.run\n"
        "print('exit', args.run(args))\n"
    )
    lines = _run(code).stdout.splitlines()
    assert lines[0].startswith("ValueError: camera='nope' is not a camera of scenario 'gap-acrylic'")
    assert "gap_side" in lines[0]
    summary, status = lines[-2], lines[-1]
    assert status == "exit 0"
    assert summary.startswith("4 frames 64x48 at 10 fps, rendered at ")
    assert "camera fixed" in summary
    assert summary.endswith(str(output))
    assert _decode(output).shape == (4, 48, 64, 3)


def test_backend_is_osmesa_or_egl_when_headless():
    code = (
        "import os\n"
        "from bistable_robot.show.render import _osmesa_loadable, choose_gl_backend\n"
        "print(choose_gl_backend(), os.environ['MUJOCO_GL'], _osmesa_loadable())\n"
        "import mujoco\n"
        "r = mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), 32, 32)\n"
        "print(int(r.render().shape[0]))\n"
        "r.close()\n"
    )
    chosen, env_value, osmesa, rows = _run(code, _headless_env()).stdout.split()
    assert chosen == env_value == ("osmesa" if osmesa == "True" else "egl")
    assert rows == "32"


def test_backend_keeps_an_explicit_choice():
    code = "from bistable_robot.show.render import choose_gl_backend\nprint(choose_gl_backend())\n"
    assert _run(code, _headless_env(MUJOCO_GL="EGL")).stdout.strip() == "egl"


def test_backend_refuses_to_change_after_mujoco_is_imported():
    code = (
        "import mujoco\n"
        "from bistable_robot.show.render import choose_gl_backend\n"
        "try:\n"
        "    choose_gl_backend()\n"
        "except RuntimeError as error:\n"
        "    print(error)\n"
    )
    message = _run(code, _headless_env()).stdout
    assert "mujoco was imported with MUJOCO_GL=''" in message
    assert "before anything imports mujoco" in message


GOOD = {"frequency": 1.0, "seconds": 1.0, "output": "x.mp4", "width": 160, "height": 120, "fps": 10}


@pytest.mark.parametrize(
    ("name", "value", "allowed"),
    [
        ("frequency", 0.0, "> 0"),
        ("frequency", -1.0, "> 0"),
        ("frequency", math.nan, "finite"),
        ("frequency", "1", "finite"),
        ("seconds", 0.0, "> 0"),
        ("seconds", math.inf, "finite"),
        ("seconds", 0.01, "at least one frame"),
        ("width", 161, "even integer in [16, 4096]"),
        ("width", 14, "even integer in [16, 4096]"),
        ("width", 4098, "even integer in [16, 4096]"),
        ("width", 160.0, "even integer"),
        ("height", 121, "even integer in [16, 4096]"),
        ("height", True, "even integer"),
        ("fps", 0, "> 0"),
        ("fps", math.inf, "finite"),
        ("output", "x.avi", "ending in .mp4"),
        ("panel", 1, "True or False"),
        ("camera", 3, "a camera name of the scene"),
    ],
)
def test_bad_input_raises_value_error_naming_it(name, value, allowed):
    with pytest.raises(ValueError) as caught:
        render.render_video("horizontal-acrylic", **(GOOD | {name: value}))
    message = str(caught.value)
    assert message.startswith(f"{name}={value!r}")
    assert allowed in message


# --- what the pictures show ---------------------------------------------------------------------


def test_link_centreline_ends_where_the_solution_was_solved_for():
    # Independent of the drawing: the guided end the mechanism asked the beam solver for
    # (mechanism._target), against the end of the integrated centreline. 65 points: the
    # trapezoid rule of beam.link_shape is within 3e-4 L there, tension boundary layers included.
    from bistable_robot.model.design import calibrated_design
    from bistable_robot.physics import mechanism
    from bistable_robot.show import drawing

    params = calibrated_design().mechanism
    displacements = np.linspace(-0.1e-3, 7.3e-3, 13)  # past a1 (tension) to past a5 (taut)
    path = mechanism.stable_path(displacements, params, axial_stretch=True)
    length = params.link_length_m
    for d, solution in zip(displacements, path.solutions, strict=True):
        line = drawing.link_centreline_m(solution, params, 65)
        assert np.allclose(line[0], 0.0, atol=1e-15)
        target = length * np.array(mechanism._target(float(d), params))
        assert np.hypot(*(line[-1] - target)) < 3e-4 * length, (d, solution.branch)
    with pytest.raises(ValueError, match="n=1 is not allowed"):
        drawing.link_centreline_m(path.solutions[0], params, 1)


def test_link_frame_ends_stay_on_the_frame_while_the_shuttle_moves():
    from bistable_robot.model.design import calibrated_design
    from bistable_robot.show import drawing

    actuator = calibrated_design().bidea()
    shapes = drawing.LinkShapes.solve(actuator, (-1e-3, 6.3e-3), points=9)
    ends = np.array([shapes.links_at(u)[:, -1] for u in np.linspace(-1e-3, 6.3e-3, 9)])
    # Each frame end within 20 um of where it was at the first displacement (the 65-point
    # integration, 3e-4 L, on each end: 13 um), on the frame's inner edge y = +-25 mm.
    assert np.abs(ends - ends[0]).max() < 20e-6
    assert np.allclose(np.abs(ends[0, :, 1]), 0.025, atol=20e-6)
    # The guided ends ride with the shuttle, at its corners.
    u = 2e-3
    guided = shapes.links_at(u)[:, 0]
    assert np.allclose(np.abs(guided[:, 1]), 0.004)
    assert np.allclose(np.sort(guided[:, 0]), u + np.repeat(shapes.link_x_m, 2))
    with pytest.raises(ValueError, match="u_range_m="):
        drawing.LinkShapes.solve(actuator, (1e-3, 0.0))


def test_sector_triangles_cover_the_sectors_area():
    from bistable_robot.show import drawing

    # Straight links across: each sector is the rectangle from the shuttle's edge to the frame's
    # (the strips between the links aside), (25 - 4 - u) mm by 50 mm for Sector I.
    y = np.linspace(0.004, 0.025, 5)
    u = 1e-3
    links = np.array([[(u + x, s * v) for v in y] for s in (1.0, -1.0) for x in (-0.004, 0.004)])
    sector_i, sector_ii = drawing.sector_triangles(links, u, 0.004, 0.025)

    def area(tri):
        a, b = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
        return 0.5 * np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).sum()

    assert area(sector_i) == pytest.approx((0.025 - 0.004 - u) * 0.05)
    assert area(sector_ii) == pytest.approx((0.025 - 0.004 + u) * 0.05)


def test_colours_follow_voltage_and_level():
    from bistable_robot.show import drawing

    assert np.allclose(drawing.pad_rgba(0.0), drawing.PAD_OFF_RGBA)
    assert np.allclose(drawing.pad_rgba(1.0), drawing.PAD_ON_RGBA)
    assert np.allclose(drawing.pad_rgba(2.0), drawing.PAD_ON_RGBA)  # levels above 1 saturate
    assert np.allclose(drawing.sector_rgba(4000.0), drawing.SECTOR_ON_RGBA)
    assert drawing.sector_rgba(2000.0)[3] > drawing.SECTOR_OFF_RGBA[3]


def test_ruler_ticks_every_millimetre_longer_every_ten():
    from bistable_robot.show import drawing

    ticks = drawing.ruler_ticks(-0.0123, 0.0101)
    assert len(ticks) == 23
    assert ticks[0][0] == pytest.approx(-0.012) and ticks[-1][0] == pytest.approx(0.010)
    ranks = {round(x * 1e3): rank for x, rank in ticks}
    assert (ranks[-10], ranks[-5], ranks[0], ranks[3], ranks[10]) == (2, 1, 2, 0, 2)
    with pytest.raises(ValueError, match="start < stop"):
        drawing.ruler_ticks(0.01, 0.0)


_STILLS = """
import json
from bistable_robot.show.render import choose_gl_backend
choose_gl_backend()
import mujoco
import numpy as np
from bistable_robot.show.render import FrameRenderer
from bistable_robot.sim.simulator import Simulator

out = {}
with Simulator("horizontal-acrylic") as sim:
    model, data = sim.model, sim.data
    q = model.jnt_qposadr[model.joint("shuttle_slide").id]
    front_level = model.actuator("pad_front_adhesion").actadr[0] + 1
    eq = sim.actuator.equilibria
    # u at a mechanism displacement d: d = d_bonded + direction * u (bidea).
    u_a1 = (eq["a1_m"] - sim.actuator.bonded_displacement_m) / sim.actuator.direction
    with FrameRenderer(sim, width=320, height=240, camera="fixed", plain=True) as picture:
        def still(u, level):
            sim.reset()
            data.qpos[q] = u
            data.act[front_level] = level
            mujoco.mj_forward(model, data)
            return picture.render().astype(float)
        a5, a1 = still(0.0, 0.0), still(u_a1, 0.0)
        lit = still(0.0, 1.0)
        # The links' region: every drawn link point of both states, in pixels, and a margin.
        points = [picture._world(picture.shapes.links_at(u), 1e-3).reshape(-1, 3) for u in (0.0, u_a1)]
        cols, rows = picture.project(np.concatenate(points)).T
        box = (
            slice(int(rows.min()) - 3, int(rows.max()) + 4),
            slice(int(cols.min()) - 3, int(cols.max()) + 4),
        )
        # Far from the links: the substrate's far corner (top left, beyond the overlay-free image).
        far = (slice(0, 20), slice(0, 40))
        pad = picture.project([data.site_xpos[model.site("frame_front").id] + [0.008, 0.0, 0.0]])[0]
        c, r = int(round(pad[0])), int(round(pad[1]))
        out = {
            "u_a1": u_a1,
            "box": [box[0].start, box[0].stop, box[1].start, box[1].stop],
            "links_diff": float(np.abs(a5[box] - a1[box]).mean()),
            "far_diff": float(np.abs(a5[far] - a1[far]).max()),
            "pad_off": a5[r - 1:r + 2, c - 1:c + 2].mean(axis=(0, 1)).tolist(),
            "pad_on": lit[r - 1:r + 2, c - 1:c + 2].mean(axis=(0, 1)).tolist(),
        }
print(json.dumps(out))
"""


@pytest.fixture(scope="module")
def stills():
    """Frames of horizontal-acrylic at a5 and a1 and with the front pad at level 0 and 1."""
    return json.loads(_run(_STILLS).stdout.splitlines()[-1])


def test_links_region_differs_between_the_stable_states(stills):
    # a5 is the bonded state (u = 0); a1, the as-cut state, is a whole snap (6.2 mm) away, the
    # links straight instead of bent and the shuttle moved: a mean change of more than 10 grey
    # levels over the links' bounding box. Far from the links nothing changes (no shadows).
    assert stills["u_a1"] > 5e-3
    rows, cols = stills["box"][1] - stills["box"][0], stills["box"][3] - stills["box"][2]
    assert 10 < rows < 240 and 10 < cols < 320
    assert stills["links_diff"] > 10.0
    assert stills["far_diff"] == 0.0


def test_pad_colour_follows_its_adhesion_level(stills):
    # The front pad 8 mm ahead of the frame's edge (no membrane over it): grey at level 0
    # (PAD_OFF_RGBA, lit), orange at level 1: red well above blue.
    red_off, _, blue_off = stills["pad_off"]
    red_on, _, blue_on = stills["pad_on"]
    assert abs(red_off - blue_off) < 30
    assert red_on - blue_on > 100


def test_panel_image_size_and_it_advances():
    from bistable_robot.show.render import Panel, panel_rows

    assert panel_rows(480) == 240 and panel_rows(120) == 60 and panel_rows(48) == 24
    panel = Panel(320, 160, seconds=2.0, u_range_mm=(-1.0, 6.0), x_range_mm=(-1.0, 5.0))
    first = panel.image(0.0, 0.0, 0.0, (0.0, 0.0, 0.0))
    for k in range(1, 20):
        last = panel.image(0.1 * k, 5.0 * (k > 10), 0.5 * k, (1.0, 0.0, 1.0))  # x leaves its axis
    assert first.shape == last.shape == (160, 320, 3) and last.dtype == np.uint8
    assert np.abs(first.astype(int) - last).sum() > 0
    low, high = panel.axes[1].get_ylim()
    assert low <= 0.0 and high >= 9.5


def test_video_with_panel_stacks_it_under_the_view(tmp_path):
    output = tmp_path / "panel.mp4"
    code = (
        "import json\n"
        "from bistable_robot.show.render import choose_gl_backend, render_video\n"
        "choose_gl_backend()\n"
        f"r = render_video('vertical-acrylic', frequency=2.0, seconds=0.5, output={str(output)!r},\n"
        "                 width=160, height=120, fps=10, plain=True, panel=True, progress=False)\n"
        "print(json.dumps(r))\n"
    )
    result = json.loads(_run(code).stdout.splitlines()[-1])
    assert (result["width"], result["height"], result["panel_rows"]) == (160, 120, 60)
    assert (result["video_width"], result["video_height"], result["camera"]) == (160, 180, "top")
    frames = _decode(output)
    assert frames.shape == (5, 180, 160, 3)
    # The panel is matplotlib's white figure: its rows are mostly white, the view's are not.
    assert np.median(frames[:, 125:]) > 200


def test_each_scene_gets_the_camera_it_reads_best_from():
    # The gap's point is the ceiling's height over the robot, which only an oblique view shows.
    assert render.default_camera("gap-acrylic") == "fixed"
    for scenario in (
        "horizontal-paper",
        "horizontal-acrylic",
        "vertical-acrylic",
        "vertical-acrylic-payload",
    ):
        assert render.default_camera(scenario) == "top"
    assert "top" in render.CAMERAS


def test_panel_has_its_title_and_tells_the_coinciding_pads_apart():
    from bistable_robot.show.render import Panel

    panel = Panel(320, 160, seconds=1.0, u_range_mm=(-1.0, 6.0), x_range_mm=(-1.0, 5.0), title="scene, 1 Hz")
    assert panel.figure.get_suptitle() == "scene, 1 Hz"
    front, middle, rear = panel.lines[2:]
    assert len({front.get_linestyle(), middle.get_linestyle(), rear.get_linestyle()}) == 3
    assert front.get_color() != rear.get_color()


_VIEWS = """
import json
from bistable_robot.show.render import choose_gl_backend
choose_gl_backend()
import numpy as np
from bistable_robot.show.render import RIM_WIDTH_M, FrameRenderer
from bistable_robot.sim.simulator import Simulator

def rim_edges(picture, image):
    # The rim's pixels (its green, lit) and its outer corners as projected.
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    rim = (g > r + 20) & (g > b + 5) & (g < 200)
    half = picture.shapes.frame_half_m + RIM_WIDTH_M
    corners = np.array([(-half, half), (half, half), (half, -half), (-half, -half)])
    cols, rows = picture.project(picture._world(corners, 1.2e-3)).T
    # Rows and columns well inside the frame: each crosses the rim twice (left and right, top and bottom).
    inner_rows = range(int(rows.min()) + 8, int(rows.max()) - 8)
    inner_cols = range(int(cols.min()) + 8, int(cols.max()) - 8)
    left = [np.nonzero(rim[k])[0].min() for k in inner_rows]
    right = [np.nonzero(rim[k])[0].max() for k in inner_rows]
    top = [np.nonzero(rim[:, k])[0].min() for k in inner_cols]
    bottom = [np.nonzero(rim[:, k])[0].max() for k in inner_cols]
    return {
        "spread_px": [int(np.ptp(e)) for e in (left, right, top, bottom)],
        "measured": [float(np.median(e)) for e in (left, right, top, bottom)],
        "projected": [cols.min(), cols.max(), rows.min(), rows.max()],
    }

out = {}
VIEWS = (("horizontal-acrylic", "top"), ("horizontal-acrylic", "fixed"), ("vertical-acrylic", "top"))
for scenario, camera in VIEWS:
    with Simulator(scenario) as sim:
        with FrameRenderer(sim, width=320, height=240, camera=camera, plain=True) as picture:
            out[f"{scenario} {camera}"] = rim_edges(picture, picture.render().astype(int))
# The gap scene as `bistable-robot render` frames it (camera fixed, 50 mm of travel), where the
# ceiling's label used to run off the picture's right edge.
with Simulator("gap-acrylic") as sim, FrameRenderer(sim, width=640, height=480, travel_m=0.05) as picture:
    image = picture.render(picture.overlay_lines(0.0, (True, False, True))).astype(int)
    labels = []
    for text, box in picture.labels:
        left, top, right, bottom = (int(round(v)) for v in box)
        r, g, b = image[max(top, 0):bottom, max(left, 0):right].transpose(2, 0, 1)
        labels.append({
            "text": text, "box": [left, top, right, bottom],
            "dark": int((np.maximum(np.maximum(r, g), b) < 60).sum()),
            "white": int((np.minimum(np.minimum(r, g), b) > 230).sum()),
            "magenta": int(((r > 200) & (g < 150) & (b > 150)).sum()),
            "orange": int(((r > 200) & (g > 100) & (b < 90)).sum()),
        })
    out["gap"] = {"camera": picture.camera, "size": [picture.width, picture.height], "labels": labels}
print(json.dumps(out))
"""


@pytest.fixture(scope="module")
def views():
    """The frame's rim measured in three views; the labels of a gap frame, with their pixels."""
    return json.loads(_run(_VIEWS).stdout.splitlines()[-1])


@pytest.mark.parametrize("view", ["horizontal-acrylic top", "vertical-acrylic top"])
def test_top_camera_draws_the_square_frame_as_a_square(views, view):
    # Orthographic and square-on: each edge of the rim is one pixel column or row (within 1 px),
    # where the rim is, as projected (so the labels placed by project() land right), and square.
    edges = views[view]
    assert max(edges["spread_px"]) <= 1, edges
    assert np.allclose(edges["measured"], edges["projected"], atol=1.5), edges
    left, right, top, bottom = edges["measured"]
    assert right - left == pytest.approx(bottom - top, abs=2)


def test_oblique_camera_draws_the_frame_as_a_trapezoid(views):
    # The same measure fails for the perspective view: its side edges lean (the top is narrower).
    left_spread, right_spread, _, _ = views["horizontal-acrylic fixed"]["spread_px"]
    assert left_spread > 10 and right_spread > 10


def test_labels_and_key_are_drawn_inside_the_picture(views):
    gap = views["gap"]
    width, height = gap["size"]
    assert gap["camera"] == "fixed"
    labels = {label["text"]: label for label in gap["labels"]}
    assert {"key", "I", "II", "mm", "ceiling, 4.0 mm gap"} <= set(labels)
    assert sum(text.lstrip("-").isdigit() for text in labels) >= 5  # the ruler's numbers
    for label in gap["labels"]:
        left, top, right, bottom = label["box"]
        assert 0 <= left < right <= width and 0 <= top < bottom <= height, label
        assert label["dark"] > 0, label  # black text (or the key's black ground) in its box
    assert labels["I"]["white"] > 0 and labels["II"]["white"] > 0  # on white boxes
    key = labels["key"]
    assert key["white"] > 20 and key["magenta"] > 20 and key["orange"] > 20  # text, sector and pad swatches


def test_a_fall_ends_the_video_at_the_frame_that_shows_it(tmp_path):
    # The gait loop's off-substrate test runs in render as in simulate: a climber with every
    # voltage off slides down the wall, and the video stops at the first frame past the fall.
    from bistable_robot.sim.rollout import simulate

    fell_at = simulate("vertical-acrylic", frequency=0.5, pad_voltage_v=0, actuator_voltage_v=0).summary
    output = tmp_path / "fall.mp4"
    code = (
        "import json\n"
        "from bistable_robot.show.render import choose_gl_backend, render_video\n"
        "choose_gl_backend()\n"
        f"r = render_video('vertical-acrylic', frequency=0.5, seconds=2.0, output={str(output)!r},\n"
        "                 width=96, height=72, fps=10, progress=False,\n"
        "                 pad_voltage_v=0, actuator_voltage_v=0)\n"
        "print(json.dumps(r))\n"
    )
    result = json.loads(_run(code).stdout.splitlines()[-1])
    assert result["fell"] is True and result["fell_reason"].startswith("fell:")
    # Found at the end of an mj_step call: after simulate's (which calls at every 1 ms sample),
    # within the frame period.
    assert fell_at["fell_at_s"] - 1e-9 <= result["fell_at_s"] <= fell_at["fell_at_s"] + 0.1
    assert result["frames"] == round(result["fell_at_s"] * 10) + 1 < 20
    assert _decode(output).shape[0] == result["frames"]


def test_cli_render_of_a_fall_writes_the_video_and_exits_3(tmp_path):
    output = tmp_path / "fall.mp4"
    done = subprocess.run(
        [PYTHON, "-m", "bistable_robot.cli", "render", "--scenario", "vertical-acrylic", "--frequency", "0.5",
         "--seconds", "1", "-o", str(output), "--width", "64", "--height", "48", "--fps", "10", "--plain",
         "--set", "pad_voltage_v=0", "--set", "actuator_voltage_v=0", "--no-progress"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 3, done.stderr
    assert done.stderr.startswith("error: t=") and ": fell:" in done.stderr
    assert len(done.stderr.splitlines()) == 1
    assert 1 <= _decode(output).shape[0] < 10  # the video ends at the frame that shows the fall
