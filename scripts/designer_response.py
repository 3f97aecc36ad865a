"""What a designer's two main dimensions do: the drawn link width and the pad diameter.

Usage: .venv/bin/python scripts/designer_response.py [--workers N]

Two sweeps of the library (:func:`bistable_robot.studies.sweep.run_sweep`, resumable: a rerun skips the
points already in the CSVs) on the calibrated robot:

- the drawn link width (``mechanism.link_width_m``, the width cut; the links bend with it less
  the calibrated kerf loss) at 1 Hz on horizontal paper: speed and whether the shuttle still
  snaps through the links' unstable state each cycle (``switched``);
- the pad diameter (``pads.diameter_m``; the pads' force and capacitance scale with its area)
  on the 10 g payload climb at 0.5 Hz: speed, or the fall.

A drawn width the design refuses (at or below the kerf loss) is listed with the refusal. Writes
the sweeps' CSVs ``docs/designer/link_width.csv`` and ``pad_diameter.csv``, a figure of each
against its dimension (``speed_vs_link_width.png``, ``climb_vs_pad_diameter.png``, each with the
CSV of the numbers it plots beside it) and ``docs/designer.md`` (the tables, every number from the
sweeps). A fall is a result here (it is what a too small pad does); a point
whose simulation failed (an ``error`` row) makes the script exit 1.
"""

import argparse
import csv
import io
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from bistable_robot.model.design import calibrated_design
from bistable_robot.model.scenes import run_inputs
from bistable_robot.studies.sweep import sweep
from bistable_robot.util.atomic import atomic_write

DOCS = Path(__file__).resolve().parents[1] / "docs"
OUT = DOCS / "designer"
WIDTHS_M = [0.30e-3, 0.35e-3, 0.40e-3, 0.45e-3, 0.50e-3, 0.55e-3, 0.60e-3, 0.65e-3, 0.70e-3]
DIAMETERS_M = [8e-3, 10e-3, 12e-3, 15e-3, 20e-3, 25e-3, 30e-3]
WIDTH_SCENE, WIDTH_HZ = "horizontal-paper", 1.0
PAD_SCENE, PAD_HZ = "vertical-acrylic-payload", 0.5


def _accepted(scenario: str, frequency: float, name: str, values: list[float]) -> tuple[list, dict]:
    """The values the design takes, and ``{value: the refusal}`` of the others."""
    kept, refused = [], {}
    for value in values:
        try:
            run_inputs(scenario, frequency=frequency, overrides={name: value})
            kept.append(value)
        except ValueError as error:
            refused[value] = str(error)
    return kept, refused


def _cell(value, digits: str = ".3f") -> str:
    return "-" if value is None else format(value, digits)


def _width_table(rows: list[dict], refused: dict) -> list[str]:
    loss = calibrated_design().mechanism.kerf_loss_m
    lines = [
        f"| drawn width | effective width | speed at {WIDTH_HZ:g} Hz | switched |",
        "|---|---|---|---|",
    ]
    for width in WIDTHS_M:
        if width in refused:
            lines.append(f"| {width * 1e3:.2f} mm | none | refused: {refused[width]} | |")
            continue
        row = next(r for r in rows if r["mechanism.link_width_m"] == width)
        lines.append(
            f"| {width * 1e3:.2f} mm | {(width - loss) * 1e3:.3f} mm | {_cell(row['speed_mm_s'])} mm/s "
            f"| {row['switched']} |"
        )
    return lines


def _pad_table(rows: list[dict]) -> list[str]:
    reference = calibrated_design().pads
    lines = [
        f"| pad diameter | EA force at 2.5 kV | climb speed at {PAD_HZ:g} Hz | slid back | fell |",
        "|---|---|---|---|---|",
    ]
    for diameter in DIAMETERS_M:
        row = next(r for r in rows if r["pads.diameter_m"] == diameter)
        force = reference.ea_force_at_reference_n * (diameter / reference.reference_diameter_m) ** 2
        lines.append(
            f"| {diameter * 1e3:g} mm | {force * 1e3:.0f} mN | {_cell(row['speed_mm_s'])} mm/s "
            f"| {row['slid_back']} | {row['fell']} |"
        )
    return lines


def _figure(path: Path, xlabel: str, ylabel: str, points: list[dict], title: str, legend: tuple) -> None:
    """Speed (mm/s) against a designer's dimension (mm): filled where the gait worked
    (``ok``), open where it did not (the shuttle did not switch, or the robot slid back), a
    cross on the axis where the robot fell or the design was refused; ``legend``: the names of
    the filled and the open points. The plotted numbers go to the CSV beside the picture."""
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    speed = [p for p in points if p["speed_mm_s"] is not None]
    ax.plot([p["x_mm"] for p in speed], [p["speed_mm_s"] for p in speed], color="tab:blue", lw=1)
    for ok, face, label in ((True, "tab:blue", legend[0]), (False, "white", legend[1])):
        shown = [p for p in speed if p["ok"] is ok]
        ax.scatter([p["x_mm"] for p in shown], [p["speed_mm_s"] for p in shown], s=36, zorder=3,
                   facecolors=face, edgecolors="tab:blue", label=label)  # fmt: skip
    lost = [p for p in points if p["speed_mm_s"] is None]
    if lost:
        ax.scatter([p["x_mm"] for p in lost], [0.0] * len(lost), marker="x", color="tab:red", zorder=3,
                   label=", ".join(sorted({p["outcome"] for p in lost})))  # fmt: skip
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set(xlabel=xlabel, ylabel=ylabel, title=title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=["x_mm", "speed_mm_s", "ok", "outcome"])
    writer.writeheader()
    writer.writerows(points)
    atomic_write(path.with_suffix(".csv"), out.getvalue())


def _width_points(rows: list[dict], refused: dict) -> list[dict]:
    points = [{"x_mm": w * 1e3, "speed_mm_s": None, "ok": False, "outcome": "refused"} for w in refused]
    for r in rows:
        outcome = "switched" if r["switched"] else "no switch"
        points.append({"x_mm": r["mechanism.link_width_m"] * 1e3, "speed_mm_s": r["speed_mm_s"],
                       "ok": bool(r["switched"]), "outcome": outcome})  # fmt: skip
    return sorted(points, key=lambda p: p["x_mm"])


def _pad_points(rows: list[dict]) -> list[dict]:
    return [
        {"x_mm": r["pads.diameter_m"] * 1e3, "speed_mm_s": None if r["fell"] else r["speed_mm_s"],
         "ok": not r["fell"] and not r["slid_back"],
         "outcome": "fell" if r["fell"] else ("slid back" if r["slid_back"] else "climbed")}
        for r in rows
    ]  # fmt: skip


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, help="worker processes (default: one per core)")
    args = parser.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    name = "mechanism.link_width_m"
    widths, refused = _accepted(WIDTH_SCENE, WIDTH_HZ, name, WIDTHS_M)
    # The sweeps' CSVs start afresh: a row of a value this script no longer sweeps would stay in
    # them; their figures are this script's, against the dimension (not against frequency).
    for stale in ("link_width", "pad_diameter"):
        for suffix in (".csv", ".png"):
            (OUT / f"{stale}{suffix}").unlink(missing_ok=True)
    width_rows = sweep(
        WIDTH_SCENE, [WIDTH_HZ], {name: widths}, output=OUT / "link_width.csv", workers=args.workers,
        plot=False,
    ).rows  # fmt: skip
    pad_rows = sweep(
        PAD_SCENE, [PAD_HZ], {"pads.diameter_m": DIAMETERS_M}, output=OUT / "pad_diameter.csv",
        workers=args.workers, plot=False,
    ).rows  # fmt: skip
    design = calibrated_design()
    width_title = f"{WIDTH_SCENE}: speed against the drawn link width"
    width_axis = f"crawl speed at {WIDTH_HZ:g} Hz (mm/s)"
    _figure(OUT / "speed_vs_link_width.png", "drawn link width (mm)", width_axis,
            _width_points(width_rows, refused), width_title,
            ("switched every cycle", "did not switch"))  # fmt: skip
    pad_title = f"{PAD_SCENE} (10 g): climb against the pad diameter"
    _figure(OUT / "climb_vs_pad_diameter.png", "pad diameter (mm)", f"climb speed at {PAD_HZ:g} Hz (mm/s)",
            _pad_points(pad_rows), pad_title, ("climbed", "slid back"))  # fmt: skip
    text = [
        "# A designer's dimensions: drawn link width and pad size",
        "",
        "Generated by `scripts/designer_response.py` from `docs/designer/link_width.csv` and",
        "`docs/designer/pad_diameter.csv` (the library's sweeps).",
        "",
        "![Speed against the drawn link width](designer/speed_vs_link_width.png)",
        "![Climb against the pad diameter](designer/climb_vs_pad_diameter.png)",
        "",
        f"**Drawn link width**, {WIDTH_SCENE} at {WIDTH_HZ:g} Hz. The links bend with the drawn",
        f"width less the calibrated kerf loss, {design.mechanism.kerf_loss_m * 1e3:.3f} mm (fitted to",
        "the Bi-DEA stroke, `docs/calibration.md`); `switched` says whether the shuttle snapped",
        "through the links' unstable state and back in every cycle after the first.",
        "",
        *_width_table(width_rows, refused),
        "",
        "The shuttle's stroke equals the stride wherever the anchoring pad holds (the CSV has both).",
        "",
        f"**Pad diameter**, {PAD_SCENE} (10 g hanging) at {PAD_HZ:g} Hz. Each pad's electroadhesive",
        "force and capacitance scale with its area from the paper's 25 mm pad.",
        "",
        *_pad_table(pad_rows),
        "",
    ]
    (DOCS / "designer.md").write_text("\n".join(text))
    print(f"wrote {DOCS / 'designer.md'}")
    failed = [r for r in [*width_rows, *pad_rows] if r.get("error")]
    for row in failed:
        print(f"failed point: {row}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
