"""Frame rate of the video renderer per scene and layout (3-D view alone or with the panel,
shaded or plain), headless, in this one process.

Usage: .venv/bin/python scripts/bench_render.py [--seconds 2] [--width 640] [--height 480]
       [--output-dir out/bench_render]

Each cell is one :func:`bistable_robot.show.render.render_video` run of the default gait at 1 Hz:
``rendering_fps`` (frames over the whole run's wall time, simulation and encoding included) and
``draw_fps`` (frames over the time spent drawing, overlaying and encoding alone). Prints a
markdown table and one JSON object (every number, with the inputs) last.
"""

import argparse
import json
import os
import platform

from bistable_robot.show.render import choose_gl_backend

SCENES = ("horizontal-paper", "vertical-acrylic", "gap-acrylic", "vertical-acrylic-payload")
"""The paper's scenes: crawling, climbing, the 4 mm gap, the 10 g payload."""
LAYOUTS = {
    "plain": {"plain": True, "panel": False},
    "plain + panel": {"plain": True, "panel": True},
    "shaded": {"plain": False, "panel": False},
    "shaded + panel": {"plain": False, "panel": True},
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="simulated (and video) seconds per cell")
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--output-dir", default="out/bench_render", help="where the videos go")
    args = parser.parse_args()
    backend = choose_gl_backend()
    from bistable_robot.show.render import render_video

    cells = []
    for scene in SCENES:
        for layout, options in LAYOUTS.items():
            result = render_video(
                scene,
                frequency=1.0,
                seconds=args.seconds,
                output=os.path.join(args.output_dir, f"{scene}-{layout.replace(' + ', '-')}.mp4"),
                width=args.width,
                height=args.height,
                progress=False,
                **options,
            )
            cells.append({"scene": scene, "layout": layout, **result})
    print("| scene | " + " | ".join(LAYOUTS) + " |")
    print("|---|" + "---|" * len(LAYOUTS))
    for scene in SCENES:
        row = [c for c in cells if c["scene"] == scene]
        print(
            f"| {scene} | "
            + " | ".join(f"{c['draw_fps']:.1f} / {c['rendering_fps']:.1f}" for c in row)
            + " |"
        )
    print("(frames/s: draw / whole run)")
    record = {
        "inputs": vars(args) | {"frequency_hz": 1.0, "backend": backend, "cpus": os.cpu_count()},
        "machine": platform.platform(),
        "load_average": os.getloadavg(),
        "cells": cells,
    }
    print(json.dumps(record))


if __name__ == "__main__":
    main()
