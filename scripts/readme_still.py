"""The README's picture: one frame of the video ``bistable-robot render`` makes, as a PNG.

Usage: .venv/bin/python scripts/readme_still.py [--output docs/figures/readme_still.png]
       [--scenario horizontal-paper] [--frequency 1] [--at 1.8] [--width 800] [--height 400]

Runs the default gait on a :class:`~bistable_robot.sim.simulator.Simulator` exactly as
:func:`bistable_robot.show.render.render_video` does (same inputs, same stepping toward each frame,
the same :class:`~bistable_robot.show.render.FrameRenderer` and its text lines) and keeps the frame
at ``--at`` seconds, seen from the ``top`` camera (orthographic, straight down on the paper).
Writes the PNG and, beside it, a JSON of what it shows (scenario, frequency, time, camera,
backend, the design's and the code's digests). Under ten seconds on one core.
"""

import argparse
import json
import sys
from pathlib import Path

from bistable_robot.show.render import choose_gl_backend
from bistable_robot.util.atomic import atomic_write

ROOT = Path(__file__).resolve().parents[1]
FPS = 30.0
"""The video's frame rate (``render``'s default): the still is the frame nearest ``--at``."""


def still(scenario: str, frequency: float, at_s: float, width: int, height: int, camera: str):
    """The frame of ``render``'s video at ``at_s`` (rounded to a frame) and what it shows."""
    backend = choose_gl_backend()  # before anything imports mujoco
    from bistable_robot.model.scenes import run_inputs
    from bistable_robot.show.render import FrameRenderer
    from bistable_robot.sim.simulator import Simulator
    from bistable_robot.util.provenance import package_digest

    inputs = run_inputs(scenario, frequency=frequency)
    gait = inputs.gait
    frame = round(at_s * FPS)
    with Simulator(scenario, design=inputs.design, settings=inputs.settings) as sim:
        equilibria = sim.actuator.equilibria
        # As render_video: room for one whole stroke a5 - a1 per cycle up to the frame shown.
        travel = (equilibria["a5_m"] - equilibria["a1_m"]) * frequency * frame / FPS
        with FrameRenderer(sim, width=width, height=height, camera=camera, travel_m=travel) as picture:
            # Every frame up to the one kept, as the video draws them: the front edge's trail
            # is the line through the positions of the frames drawn before.
            for k in range(frame + 1):
                until = round(k / FPS / sim.model.opt.timestep)
                while sim.tick < until:
                    sim.advance(gait, until)
                sim.check_warnings()
                command = gait(sim.data.time, sim)
                outer, middle = command.outer_pads > 0.0, command.middle_pad > 0.0
                lines = picture.overlay_lines(gait.phase(sim.data.time), (outer, middle, outer))
                image = picture.render(lines)
        record = {
            "scenario": scenario,
            "frequency_hz": frequency,
            "time_s": round(float(sim.data.time), 6),
            "travelled_mm": round((sim.frame_x_m - picture.start_x_m) * 1e3, 3),
            "camera": camera,
            "width": width,
            "height": height,
            "backend": backend,
            "callback": sim.callback,
            "design_digest": sim.design.digest,
            "code_sha256": package_digest(),
        }
    return image, record


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=ROOT / "docs" / "figures" / "readme_still.png")
    parser.add_argument("--scenario", default="horizontal-paper")
    parser.add_argument("--frequency", type=float, default=1.0, help="gait frequency (Hz)")
    parser.add_argument("--at", type=float, default=1.8, help="simulated time of the frame (s)")
    parser.add_argument("--width", type=int, default=800, help="image width (px, even)")
    parser.add_argument("--height", type=int, default=400, help="image height (px, even)")
    parser.add_argument("--camera", default="top", help="top, fixed, follow or a camera of the scene")
    args = parser.parse_args()
    image, record = still(args.scenario, args.frequency, args.at, args.width, args.height, args.camera)

    from PIL import Image

    args.output.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(args.output, lambda path: Image.fromarray(image).save(path, format="PNG", optimize=True))
    atomic_write(args.output.with_suffix(".json"), json.dumps(record, indent=2) + "\n")
    print(f"{args.output}: {json.dumps(record)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
