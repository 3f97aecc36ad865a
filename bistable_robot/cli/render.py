"""The ``render`` command: a gait run written to an MP4 video, headless
(:func:`bistable_robot.show.render.render_video`).

:func:`add_parser` adds it; its handler is :func:`run`. The renderer, which chooses the GL backend
before importing mujoco, is imported inside it.
"""

from __future__ import annotations

import argparse
import sys

from bistable_robot.cli._options import (
    EXIT_FAILED,
    _add_design_arguments,
    _add_run_arguments,
    _run_inputs,
)
from bistable_robot.cli._types import FREQUENCY_HELP, _hertz, _seconds
from bistable_robot.model.scenes import SCENARIOS


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``render`` subcommand (:func:`bistable_robot.show.render.render_video`) to
    ``subparsers`` (of :func:`~bistable_robot.cli.build_parser`; also exported there as
    ``add_render_command``).

    The handler, :func:`run`, is set as both ``run`` (what :func:`~bistable_robot.cli.main` calls)
    and ``func``; it returns 0, and bad input raises ValueError (one line and exit 2 in
    :func:`~bistable_robot.cli.main`).
    """
    render = subparsers.add_parser(
        "render",
        help="render an MP4 video of a gait run (headless)",
        description="Run the crawling gait in a scenario and write an MP4 of it: the links bent as solved, "
        "the membrane's sectors (I and II) coloured by their voltage, the pads by adhesion level, a "
        "millimetre ruler with the front edge's trail, a colour key, and the time, distance, voltages and "
        "pad states as text. --panel adds time traces under the picture. Picks OSMesa or EGL when there "
        "is no display.",
    )
    render.add_argument("--scenario", required=True, choices=sorted(SCENARIOS), help="scene to run")
    render.add_argument("--frequency", type=_hertz, required=True, metavar="HZ", help=FREQUENCY_HELP)
    render.add_argument(
        "--seconds",
        type=_seconds,
        required=True,
        metavar="SECONDS",
        help="simulated duration in s or with a unit (500ms)",
    )
    render.add_argument(
        "-o", "--output", required=True, help="output file, ending in .mp4 (missing folders are created)"
    )
    render.add_argument(
        "--width",
        type=_even_pixels,
        default=640,
        help="width of the 3-D view and the video in px, even (default 640)",
    )
    render.add_argument(
        "--height",
        type=_even_pixels,
        default=480,
        help="height of the 3-D view in px, even (default 480); --panel adds half of it below "
        "(480 -> a 720 px high video)",
    )
    render.add_argument("--fps", type=float, default=30.0, help="frames per simulated second (default 30)")
    render.add_argument(
        "--camera",
        default=None,
        help="top (orthographic, square-on to the floor, or to the wall in the vertical scenes: the frame "
        "a rectangle, to scale; the default but in gap-acrylic), fixed (oblique; the default in "
        "gap-acrylic, whose ceiling over the robot a top view cannot show), both framing the start and the "
        "expected travel and never moving; follow (oblique, keeps the robot centred); or a camera of the "
        "scene by name (track, side; gap_side in gap-acrylic)",
    )
    render.add_argument(
        "--plain", action="store_true", help="no shadows or reflections (several times faster headless)"
    )
    render.add_argument(
        "--panel",
        action="store_true",
        help="add time traces under the picture: shuttle displacement, frame position and the pad levels",
    )
    render.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_run_arguments(render)
    _add_design_arguments(render)
    render.set_defaults(run=run, func=run, interrupted="interrupted; no video written")
    return render


def _even_pixels(text: str) -> int:
    """argparse type: an integer number of pixels (range checked by
    :func:`~bistable_robot.show.render.render_video`)."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer number of pixels") from None


def run(args) -> int:
    """The handler of ``render``: the video written, one summary line printed."""
    from bistable_robot.show.render import render_video
    from bistable_robot.util.atomic import check_writable

    check_writable(args.output, "-o", make_folders=True)
    # render_video checks its inputs, then chooses the GL backend before importing mujoco.
    result = render_video(
        args.scenario,
        frequency=args.frequency,
        seconds=args.seconds,
        output=args.output,
        width=args.width,
        height=args.height,
        fps=args.fps,
        camera=args.camera,
        plain=args.plain,
        panel=args.panel,
        progress=not args.no_progress,
        inputs=_run_inputs(args),
    )
    print(
        f"{result['frames']} frames {result['video_width']}x{result['video_height']} "
        f"at {result['fps']:g} fps, "
        f"rendered at {result['rendering_fps']:.1f} frames/s ({result['backend']}, camera "
        f"{result['camera']}): {result['output']}"
    )
    if result["fell"]:  # a run that went wrong never exits 0; the video shows the fall
        print(f"error: t={result['fell_at_s']:.6g} s: {result['fell_reason']}", file=sys.stderr)
        return EXIT_FAILED
    return 0
