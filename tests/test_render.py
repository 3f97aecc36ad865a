"""The headless video renderer: GL backend choice, a real video decoded back, input checks.

Rendering runs in subprocesses: MUJOCO_GL is read once, at ``import mujoco``, and other test
modules import mujoco (through the simulator) before this one runs, so only a fresh
interpreter can exercise :func:`~bistable_robot.render.choose_gl_backend` as the CLI uses it.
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

from bistable_robot import render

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
        "from bistable_robot.render import choose_gl_backend, render_video\n"
        "choose_gl_backend()\n"
        f"r = render_video('horizontal-acrylic', frequency=1.0, seconds=2.0, output={str(output)!r},\n"
        "                 width=160, height=120, fps=10, progress=False)\n"
        "print(json.dumps(r))\n"
    )
    result = json.loads(_run(code).stdout.splitlines()[-1])
    assert result["frames"] == 20
    assert (result["width"], result["height"], result["fps"], result["seconds"]) == (160, 120, 10.0, 2.0)
    assert result["camera"] == "track"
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
    assert "camera gap_side" in summary
    assert summary.endswith(str(output))
    assert _decode(output).shape == (4, 48, 64, 3)


def test_backend_is_osmesa_or_egl_when_headless():
    code = (
        "import os\n"
        "from bistable_robot.render import _osmesa_loadable, choose_gl_backend\n"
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
    code = "from bistable_robot.render import choose_gl_backend\nprint(choose_gl_backend())\n"
    assert _run(code, _headless_env(MUJOCO_GL="EGL")).stdout.strip() == "egl"


def test_backend_refuses_to_change_after_mujoco_is_imported():
    code = (
        "import mujoco\n"
        "from bistable_robot.render import choose_gl_backend\n"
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
    ],
)
def test_bad_input_raises_value_error_naming_it(name, value, allowed):
    with pytest.raises(ValueError) as caught:
        render.render_video("horizontal-acrylic", **(GOOD | {name: value}))
    message = str(caught.value)
    assert message.startswith(f"{name}={value!r}")
    assert allowed in message
