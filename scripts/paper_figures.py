"""Counterparts of the paper's Figs. 4b, 6a, 6b, 6c, 8 and 11, and the validation table.

Usage: .venv/bin/python scripts/paper_figures.py [--output-dir docs] [--workers 2]

Runs every bench and scene behind the validation table once (bistable_robot.studies.validation.RUNS,
in parallel), plus one sensitivity line for Fig. 11 (the pads' release time the paper's speeds
imply, 0.12 s, docs/sources.md, Pads; labelled as such, not used anywhere else). Writes into
``<output-dir>/figures/`` one PNG per figure and the CSV of exactly the numbers it plots, and
``<output-dir>/validation.json``; replaces the table between the markers of
``<output-dir>/validation.md``. Fig. 11 draws the prediction intervals' speed bands of
``<output-dir>/trust/intervals.json`` (scripts/trust_report.py) when that file was made by this
code and calibration. About two minutes on 2 cores.
"""

import argparse
import csv
import io
import json
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from bistable_robot.model.design import calibrated_design
from bistable_robot.physics import pad
from bistable_robot.studies import validation
from bistable_robot.studies.bench import PAD_VOLTAGE_V
from bistable_robot.util.atomic import atomic_write, write_between_markers
from bistable_robot.util.provenance import package_digest

LABELS = {"idea": "I-DEA", "h4": "Bi-DEA h = 4 mm", "h4.5": "Bi-DEA h = 4.5 mm"}
SENSITIVITY = {"pads.release_time_s": 0.12}
TABLE_START, TABLE_END = "<!-- table:start -->", "<!-- table:end -->"


def _sensitivity_crawl(frequency: float) -> dict:
    from bistable_robot.sim.rollout import simulate

    cycles = 3 if frequency < 0.5 else 4
    return simulate("horizontal-paper", frequency=frequency, cycles=cycles, **SENSITIVITY).summary


def _write(path: Path, header: list[str], rows: list[list]) -> None:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    atomic_write(path, buffer.getvalue())


def _save(fig, path: Path) -> None:
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=130, format="png"), suffix=".png")
    plt.close(fig)


def fig_4b(r: dict, out: Path) -> None:
    fig, ax = plt.subplots(figsize=(5, 3.6))
    rows = []
    for name in ("h4", "h4.5"):
        d, force = np.array(r["drag", name]["d_m"]), np.array(r["drag", name]["force_n"])
        ax.plot(d * 1e3, force * 1e3, label=LABELS[name].replace("Bi-DEA", "mechanism"))
        rows += [[name, f"{x:.6e}", f"{y:.6e}"] for x, y in zip(d, force, strict=True)]
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set(xlabel="shuttle displacement from a1 (mm)", ylabel="mechanism force (mN)",
           title="Fig. 4b: mechanism dragged at 0.1 mm/s (bench)\n"
           "paper: a curve, no numbers in its text")  # fmt: skip
    ax.legend()
    _save(fig, out / "fig4b_mechanism_force.png")
    _write(out / "fig4b_mechanism_force.csv", ["actuator", "displacement_m", "force_n"], rows)


def _dea_figure(
    r: dict,
    kind: str,
    grid,
    x_scale: float,
    y_scale: float,
    out: Path,
    stem: str,
    columns: list[str],
    paper=None,
    **axes,
) -> None:
    """One curve per actuator of Fig. 6 over ``grid`` from the runs ``(kind, actuator, x)``;
    ``paper``: ``(xs, ys, label)`` of the paper's marked values, in plot units."""
    fig, ax = plt.subplots(figsize=(5, 3.6))
    rows = []
    grid = np.array(grid)
    for name in validation.DEAS:
        values = np.array([r[kind, name, x] for x in grid])
        ax.plot(grid * x_scale, values * y_scale, "o-", label=LABELS[name])
        rows += [[name, f"{x:.6e}", f"{y:.6e}"] for x, y in zip(grid, values, strict=True)]
    if paper is not None:
        ax.plot(paper[0], paper[1], "kx", label=paper[2])
    ax.set(**axes)
    ax.legend()
    _save(fig, out / f"{stem}.png")
    _write(out / f"{stem}.csv", ["actuator", *columns], rows)


def fig_6a(r: dict, out: Path) -> None:
    _dea_figure(r, "stroke", validation.STEP_VOLTAGES_V, 1e-3, 1e3, out, "fig6a_step_displacement",
                ["voltage_v", "displacement_m"], ([4, 4, 4], [2.89, 4.35, 6.71], "paper, 4 kV"),
                xlabel="Sector II step voltage (kV)", ylabel="displacement after 5 s (mm)",
                title="Fig. 6a: step displacement (bench)")  # fmt: skip


def fig_6b(r: dict, out: Path) -> None:
    _dea_figure(r, "wave", validation.WAVE_FREQUENCIES_HZ, 1.0, 1e3, out, "fig6b_amplitude_frequency",
                ["frequency_hz", "amplitude_m"], xscale="log", xlabel="square-wave frequency (Hz)",
                ylabel="displacement amplitude (mm)",
                title="Fig. 6b: 4 kV square wave (bench)\npaper: trends only, no numbers")  # fmt: skip


def fig_6c(r: dict, out: Path) -> None:
    _dea_figure(r, "held", validation.HELD_DISPLACEMENTS_M, 1e3, 1e3, out, "fig6c_force_displacement",
                ["displacement_m", "force_n"], ([0.0, 1.0, 1.0], [180, 400, 630], "paper: 180/400/630 mN"),
                xlabel="held displacement (mm)", ylabel="output force at 4 kV (mN)",
                title="Fig. 6c: force against displacement (bench)")  # fmt: skip


def fig_8(out: Path) -> None:
    params = calibrated_design().pads
    weight = params.mass_kg * 9.81
    volts = np.linspace(0.0, PAD_VOLTAGE_V, 11)
    fig, ax = plt.subplots(figsize=(5, 3.6))
    rows = []
    for surface, paper in (("paper", 549.0), ("acrylic", 490.0)):
        force = pad.tangential_capacity(
            volts, calibrated_design().substrates.substrate(surface), params, weight
        )
        ax.plot(volts / 1e3, force * 1e3, "o-", label=f"model, {surface}")
        ax.plot([2.5], [paper], "kx")
        rows += [[surface, v, f"{y:.6e}"] for v, y in zip(volts, force, strict=True)]
    ax.set(xlabel="pad voltage (kV)", ylabel="tangential force (mN)",
           title="Fig. 8: EA-pad tangential force (pad law; x: paper)")  # fmt: skip
    ax.legend()
    _save(fig, out / "fig8_pad_force.png")
    _write(out / "fig8_pad_force.csv", ["substrate", "voltage_v", "tangential_force_n"], rows)


def _intervals(docs: Path) -> dict:
    """``docs/trust/intervals.json`` (scripts/trust_report.py) if it was made by this code and
    calibration, else {} (and say why): the table and Fig. 11 then go without intervals."""
    path = docs / "trust" / "intervals.json"
    if not path.exists():
        print(f"no {path}: no intervals in the table or Fig. 11 (run scripts/trust_report.py first)")
        return {}
    record = json.loads(path.read_text())
    if (record["code_sha256"], record["design_sha256"]) != (package_digest(), calibrated_design().digest):
        print(f"{path} was made by other code or another calibration: no intervals in the table or Fig. 11")
        return {}
    return record


def _speed_bands(record: dict) -> dict:
    return {s: {float(f): b for f, b in by.items()} for s, by in record.get("speed_bands_mm_s", {}).items()}


def fig_11(r: dict, sensitivity: dict, bands: dict, out: Path) -> None:
    fig, ax = plt.subplots(figsize=(5.4, 3.8))
    rows = []
    freqs = np.array(validation.CRAWL_FREQUENCIES_HZ)
    for scenario in ("horizontal-paper", "horizontal-acrylic", "vertical-acrylic"):
        speed = np.array([r["crawl", scenario, f]["speed_mm_s"] for f in freqs])
        (line,) = ax.plot(freqs, speed, "o-", label=scenario)
        rows += [[scenario, "default", f, f"{v:.6e}"] for f, v in zip(freqs, speed, strict=True)]
        if scenario in bands:
            band = bands[scenario]
            fb = sorted(band)
            low, high = [band[f][0] for f in fb], [band[f][1] for f in fb]
            ax.fill_between(fb, low, high, color=line.get_color(), alpha=0.18, lw=0,
                            label=f"{scenario}: interval of the priors")  # fmt: skip
            rows += [[scenario, "interval-low", f, f"{v:.6e}"] for f, v in zip(fb, low, strict=True)]
            rows += [[scenario, "interval-high", f, f"{v:.6e}"] for f, v in zip(fb, high, strict=True)]
    speed = np.array([sensitivity[f]["speed_mm_s"] for f in freqs])
    ax.plot(freqs, speed, "o--", color="0.4", label="horizontal-paper, pad release 0.12 s (sensitivity)")
    rows += [["horizontal-paper", "release-0.12s", f, f"{v:.6e}"] for f, v in zip(freqs, speed, strict=True)]
    ax.plot([1.0], [3.33], "kx", ms=8, label="paper: 3.33 mm/s (paper, 1 Hz)")
    ax.axhline(2.38, color="k", ls=":", lw=0.8, label="paper: 2.38 mm/s (vertical, max)")
    ax.set(xscale="log", xlabel="gait frequency (Hz)", ylabel="speed (mm/s)",
           title="Fig. 11: locomotion speed (scenes)")  # fmt: skip
    ax.legend(fontsize=7)
    _save(fig, out / "fig11_speed_frequency.png")
    _write(out / "fig11_speed_frequency.csv", ["scenario", "variant", "frequency_hz", "speed_mm_s"], rows)


def _markdown_table(table: list[dict]) -> str:
    lines = [
        "| id | kind | paper | sim | unit | error | passed | interval of the priors |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in table:
        paper = "" if row["paper"] is None else f"{row['paper']:.4g}"
        sim = str(row["sim"]) if isinstance(row["sim"], bool) else f"{row['sim']:.4g}"
        error = "" if row["rel_error"] is None else f"{100 * row['rel_error']:+.1f} %"
        passed = "yes" if row["passed"] else "**no**"
        interval = ""
        if row.get("interval"):
            low, high = row["interval"]
            interval = f"{low:.4g} - {high:.4g} (paper {'inside' if row['paper_inside'] else '**outside**'})"
        lines.append(
            f"| `{row['id']}` | {row['kind']} | {paper} | {sim} | {row['unit']} | {error} | {passed} "
            f"| {interval} |"
        )
    return "\n".join(lines)


def _with_intervals(table: list[dict], record: dict) -> list[dict]:
    """The table's prediction rows with ``interval`` [low, high] and ``paper_inside`` added."""
    found = {r["id"]: r for r in record.get("rows", []) if r["low"] is not None}
    return [
        row
        | {
            "interval": [found[row["id"]]["low"], found[row["id"]]["high"]],
            "paper_inside": found[row["id"]]["inside"],
        }
        if row["id"] in found
        else row
        for row in table
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output-dir", type=Path, default=Path("docs"))
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    args = parser.parse_args()
    figures = args.output_dir / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        pending = {f: pool.submit(_sensitivity_crawl, f) for f in validation.CRAWL_FREQUENCIES_HZ}
        results = validation.run_all(validation.RUNS, executor=pool)
        sensitivity = {f: future.result() for f, future in pending.items()}
    record = _intervals(args.output_dir)
    table = _with_intervals(validation.validate(results=results), record)
    atomic_write(args.output_dir / "validation.json", json.dumps(table, indent=2) + "\n")
    fig_4b(results, figures)
    fig_6a(results, figures)
    fig_6b(results, figures)
    fig_6c(results, figures)
    fig_8(figures)
    fig_11(results, sensitivity, _speed_bands(record), figures)
    write_between_markers(args.output_dir / "validation.md", TABLE_START, TABLE_END, _markdown_table(table))
    print(validation.format_table(table))


if __name__ == "__main__":
    main()
