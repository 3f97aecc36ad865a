"""The 4 kV step of the three actuators of Fig. 6 on the bench: rise time and ringing.

Usage: .venv/bin/python scripts/step_response.py [--output-dir docs] [--workers 2]

Sector II is commanded from 0 to 4 kV at t = 0 with the frame held (``benches.step_response``)
and the shuttle displacement is sampled every 0.1 ms for 1 s. Read from it: the stroke at 1 s;
the 10-90 % rise time; the overshoot past the stroke; and the ringing, as the frequency of
the swings after the rise and their damping ratio (none where the response does not swing).
For the default model and three sensitivities: ``one-branch`` (the membrane's Wang 2016 branch
alone, no fast tail), ``ideal-drive`` (1 A limit, 1 kOhm bleed: the sector at 4 kV within a
step) and ``before`` (both: the model before the drive and the spectrum were modelled). Writes
``<output-dir>/step_response.md``, ``step_response.json`` and ``figures/step_response.png``
with the CSV of the plotted curves. Under a minute on 2 cores.
"""

import argparse
import csv
import io
import json
import math
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from bistable_robot.sim import benches
from bistable_robot.util.atomic import atomic_write

ACTUATORS = {"I-DEA": None, "h = 4 mm": 4e-3, "h = 4.5 mm": 4.5e-3}
VARIANTS = {
    "default": {},
    "one-branch": {"membrane.branch_count": 1},
    "ideal-drive": {"drive.current_limit_a": 1.0, "drive.bleed_resistance_ohm": 1e3},
    "before": {"membrane.branch_count": 1, "drive.current_limit_a": 1.0, "drive.bleed_resistance_ohm": 1e3},
}
SECONDS, SAMPLE_S = 1.0, 1e-4


def _response(point: tuple[str, str]) -> dict:
    actuator, variant = point
    t, u = benches.step_response(ACTUATORS[actuator], seconds=SECONDS, sample_s=SAMPLE_S, **VARIANTS[variant])
    return {"actuator": actuator, "variant": variant, "t": t.tolist(), "u": u.tolist(), **measures(t, u)}


def measures(t: np.ndarray, u: np.ndarray) -> dict:
    """Stroke (m), 10-90 % rise time (s), overshoot (-) and ringing of a step response.

    The rise ends when the response enters the band above 90 % of the stroke for good (an
    inertial spike through it earlier does not count). Ringing: the successive extrema of
    the displacement whose swings exceed 0.1 % of the stroke; its frequency from their
    spacing, its damping ratio from the decrement of successive swings (a half period each,
    so the logarithmic decrement per period is twice their log ratio)."""
    final = float(u[-1])
    below = np.nonzero(u < 0.9 * final)[0]
    t90 = t[below[-1] + 1] if len(below) else t[0]
    rise = float(t90 - t[np.argmax(u >= 0.1 * final)])
    overshoot = max(0.0, float(np.max(u) - final) / final)
    du = np.diff(u)
    turns = [i for i in range(1, len(du)) if du[i - 1] * du[i] < 0.0]
    extrema = [0, *turns]
    swings = np.abs(np.diff(u[extrema]))
    # From the rise (the first swing of a tenth of the stroke), the swings above the floor.
    first = int(np.argmax(swings > 0.1 * abs(final))) if np.any(swings > 0.1 * abs(final)) else len(swings)
    ringing = []
    for k in range(first, len(swings)):
        if swings[k] <= 1e-3 * abs(final):
            break
        ringing.append(k)
    frequency = damping = None
    if len(ringing) >= 4:  # the rise, then at least three swings back and forth
        times = t[extrema][first + 1 : first + len(ringing) + 1]
        frequency = float(1.0 / (2.0 * np.mean(np.diff(times[:5]))))
        delta = 2.0 * math.log(swings[first + 1] / swings[first + 2])
        damping = float(delta / math.sqrt(4 * math.pi**2 + delta**2))
    return {
        "stroke_mm": final * 1e3,
        "rise_time_ms": rise * 1e3,
        "overshoot": overshoot,
        "ringing_hz": frequency,
        "damping_ratio": damping,
    }


def _fmt(value, spec):
    return "none" if value is None else format(value, spec)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output-dir", type=Path, default=Path("docs"))
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    args = parser.parse_args()
    figures = args.output_dir / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    points = [(a, v) for a in ACTUATORS for v in VARIANTS]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(_response, points))
    fig, axes = plt.subplots(1, len(ACTUATORS), figsize=(10, 3.2), sharey=True)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["actuator", "variant", "time_s", "displacement_m"])
    for ax, actuator in zip(axes, ACTUATORS, strict=True):
        for row in (r for r in rows if r["actuator"] == actuator):
            t, u = np.array(row["t"]), np.array(row["u"])
            ax.plot(t[t <= 0.3] * 1e3, u[t <= 0.3] * 1e3, lw=0.9, label=row["variant"])
            writer.writerows(
                [actuator, row["variant"], f"{a:.4f}", f"{b:.6e}"] for a, b in zip(t, u, strict=True)
            )
        ax.set(title=actuator, xlabel="time after the 4 kV command (ms)")
    axes[0].set_ylabel("shuttle displacement (mm)")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    atomic_write(
        figures / "step_response.png", lambda tmp: fig.savefig(tmp, dpi=130, format="png"), suffix=".png"
    )
    plt.close(fig)
    atomic_write(figures / "step_response.csv", buffer.getvalue())
    summary = [{k: v for k, v in r.items() if k not in ("t", "u")} for r in rows]
    atomic_write(args.output_dir / "step_response.json", json.dumps(summary, indent=1) + "\n")
    lines = [
        "# The 4 kV step on the bench: rise time and ringing",
        "",
        "Made by `scripts/step_response.py` (numbers in `step_response.json`, curves in "
        "`figures/step_response.csv`). Sector II commanded 0 -> 4 kV at t = 0, frame held, default "
        "settings; stroke read at 1 s; rise from 10 % of it until the response stays above 90 %; "
        "ringing = the swings back and forth after the rise (frequency, and the damping ratio from "
        "the decrement of successive swings), `none` where it does not swing by more than 0.1 % of "
        "the stroke.",
        "",
        "| actuator | variant | stroke mm | rise 10-90 % ms | overshoot | ringing Hz | damping ratio |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in summary:
        lines.append(
            f"| {r['actuator']} | {r['variant']} | {r['stroke_mm']:.3f} | {r['rise_time_ms']:.1f} | "
            f"{100 * r['overshoot']:.1f} % | {_fmt(r['ringing_hz'], '.0f')} | "
            f"{_fmt(r['damping_ratio'], '.2g')} |"
        )
    lines += ["", "![step response](figures/step_response.png)", ""]
    atomic_write(args.output_dir / "step_response.md", "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
