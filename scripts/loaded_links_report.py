"""The membrane on the links (``assembly.membrane_on_links=True``): fitted, benched, and set
beside the default model (the membrane on the shuttle alone).

Usage: .venv/bin/python scripts/loaded_links_report.py [--output-dir docs/loaded_links] [--workers N]

1. Fits the loaded model to the paper's calibration data (``calibrate``, the same rows as
   ``scripts/calibrate.py``; never a Bi-DEA force), the crawl speed last and apart: if no
   release time reaches it, the default's fitted release time is kept and the miss recorded.
   Writes ``design.toml``: run it with ``--design docs/loaded_links/design.toml``.
2. Runs the validation table's device rows (Figs. 4b, 6a-6c and the pads: every row but the
   crawls) on that design and writes them beside the default model's (``docs/validation.json``)
   in ``validation.json`` / ``validation.md``, with the Fig. 6a-6c figures and their CSVs.
3. Accounts for the strokes: the link width each paper stroke needs under this model, and
   what the other numbers are at each width (quasi-static).
4. Runs one crawl (horizontal paper, 1 Hz) and records how it ends.
Every number goes to ``loaded_links.json``.
"""

import argparse
import importlib.util
import json
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from bistable_robot.model.design import RobotDesign, calibrated_design
from bistable_robot.physics import bidea
from bistable_robot.studies import validation
from bistable_robot.studies.bench import PAPER_BENCH
from bistable_robot.studies.calibration import _link_width_root, calibrate
from bistable_robot.studies.paper import number
from bistable_robot.util.atomic import atomic_write
from bistable_robot.util.errors import SimulationError

CRAWL_ROWS = {"speed_horizontal_paper_1hz", "speed_vertical_acrylic_max", "trend_speed_peak_1hz"}
DEVICE_ROWS = [
    i
    for i in validation.row_ids()
    if i not in CRAWL_ROWS and not i.startswith(("trend_vertical", "gap_", "payload_"))
]
STROKES = {
    "h4": (4e-3, number("bidea_stroke_4kv_h4").si),
    "h4.5": (4.5e-3, number("bidea_stroke_4kv_h4.5").si),
}


def _figures():
    """scripts/paper_figures.py's figure functions (a script, so loaded by path)."""
    path = Path(__file__).with_name("paper_figures.py")
    spec = importlib.util.spec_from_file_location("paper_figures", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


#: Link widths (m) scanned for the stroke closest to a paper stroke that no width meets.
CLOSEST_SCAN_M = np.linspace(0.1e-3, 0.6e-3, 51)


def _at_width(design: RobotDesign, bias: float, width: float) -> bidea.BiDEA:
    """The Bi-DEA of ``design`` with bias ``bias`` (m) whose links bend with ``width`` (m)."""
    return design.replace(
        {"mechanism.bias_m": bias, "mechanism.link_width_m": width, "mechanism.kerf_loss_m": 0.0}
    ).bidea()


def _closest_width(design: RobotDesign, bias: float, stroke: float) -> tuple[float, float]:
    """The scanned link width whose 4 kV stroke comes closest to ``stroke`` (m), and that stroke."""
    strokes = []
    for width in CLOSEST_SCAN_M:
        device = _at_width(design, bias, float(width))
        strokes.append(bidea.step_stroke(device, 4000.0))
    best = int(np.argmin(np.abs(np.array(strokes) - stroke)))
    return float(CLOSEST_SCAN_M[best]), strokes[best]


def _stroke_accounting(design: RobotDesign) -> dict:
    """For each paper stroke: the link width that gives it (or, where none does, the scanned
    width that comes closest), and the strokes and the largest held force of both devices at
    that width (quasi-static, membrane relaxed)."""
    out = {}
    for name, (bias, stroke) in STROKES.items():
        actuator = design.replace({"mechanism.bias_m": bias}).bidea()
        entry = {"paper_stroke_m": stroke}
        try:
            width = _link_width_root(actuator, 4000.0, stroke)
        except ValueError as error:
            width, closest = _closest_width(design, bias, stroke)
            entry |= {"why": str(error), "closest_stroke_m": closest}
        at_width = {}
        for other, (h, _) in STROKES.items():
            device = _at_width(design, h, width)
            force, where = bidea.max_output_force(device, 4000.0, points=201)
            at_width[other] = {
                "stroke_m": bidea.step_stroke(device, 4000.0),
                "max_force_n": force,
                "max_force_at_m": where,
            }
        out[name] = entry | {"link_width_m": width, "at_this_width": at_width}
    return out


def _fit_release_time(design: RobotDesign) -> tuple[RobotDesign, dict]:
    """The pads' release time fitted to the paper's crawl speed (the default's rule 5), or, if
    no release time reaches it, the default model's fitted one kept, and the miss."""
    rows = [r for r in PAPER_BENCH if r.test == "crawl_speed"]
    try:
        fitted, _ = calibrate(design, rows)
    except ValueError as error:
        kept = calibrated_design().pads.release_time_s
        return design.replace({"pads.release_time_s": kept}), {
            "fitted": False,
            "miss": str(error),
            "release_time_s_kept": kept,
        }
    return fitted, {"fitted": True, "release_time_s": fitted.pads.release_time_s}


def _crawl(design: RobotDesign) -> dict:
    from bistable_robot.sim.rollout import simulate

    try:
        summary = simulate("horizontal-paper", frequency=1.0, cycles=4, design=design).summary
    except SimulationError as error:
        return {"error": str(error)}
    return {k: summary.get(k) for k in ("speed_mm_s", "fell", "fell_at_s", "fell_reason")}


def _markdown(rows: list[dict], default: dict) -> str:
    lines = [
        "| id | kind | paper | membrane on the shuttle (default) | membrane on the links too | unit |",
        "|---|---|---|---|---|---|",
    ]

    def cell(r):
        if r is None:
            return ""
        if isinstance(r["sim"], bool):
            return "yes" if r["sim"] else "**no**"
        mark = "" if r["passed"] else "**"
        return f"{mark}{r['sim']:.4g} ({100 * r['rel_error']:+.0f} %){mark}"

    for r in rows:
        paper = "" if r["paper"] is None else f"{r['paper']:.4g}"
        before = cell(default.get(r["id"]))
        lines.append(f"| `{r['id']}` | {r['kind']} | {paper} | {before} | {cell(r)} | {r['unit']} |")
    return "\n".join(lines) + "\n"


def _release_line(fit: dict) -> str:
    if fit["fitted"]:
        return f"Its pads' release time, fitted to the 1 Hz crawl speed, is {fit['release_time_s']:.4g} s."
    miss = fit["miss"].rsplit(": ", 1)[-1]
    return (
        f"The pads' release time cannot be fitted to the 1 Hz crawl speed: {miss}; "
        f"it keeps the default model's {fit['release_time_s_kept']:.4g} s."
    )


def _summary(record: dict) -> str:
    """The prose above the table: what was fitted, what each stroke needs, how a crawl ends."""
    width = RobotDesign().replace(record["design_changes"]).mechanism.effective_link_width_m
    lines = [
        "# The membrane on the links: fitted, benched, beside the default model",
        "",
        "Generated by `scripts/loaded_links_report.py`; every number is in `loaded_links.json`.",
        "The design (`design.toml`) is the loaded model (`assembly.membrane_on_links = true`)",
        "fitted to the same data as the default (`calibration.txt`); never to a Bi-DEA force.",
        f"Its effective link width is {width * 1e3:.3f} mm." if width else "",
        _release_line(record["crawl_fit"]),
        "",
        "**One width for both strokes?** Quasi-static, membrane relaxed, 4 kV:",
        "",
        "| stroke fitted | paper | link width | h = 4 mm: stroke, largest force "
        "| h = 4.5 mm: stroke, largest force |",
        "|---|---|---|---|---|",
    ]
    for name, entry in record["stroke_accounting"].items():
        width = f"{entry['link_width_m'] * 1e3:.3f} mm"
        if "closest_stroke_m" in entry:  # no width meets it: the closest scanned one
            width = f"none; closest {entry['closest_stroke_m'] * 1e3:.2f} mm at {width}"
        cells = [
            f"{v['stroke_m'] * 1e3:.2f} mm, {v['max_force_n'] * 1e3:.0f} mN "
            f"at {v['max_force_at_m'] * 1e3:.2f} mm"
            for v in entry["at_this_width"].values()
        ]
        paper = f"{entry['paper_stroke_m'] * 1e3:.2f} mm"
        lines.append(f"| h = {name[1:]} mm | {paper} | {width} | {cells[0]} | {cells[1]} |")
    crawl = record["crawl_horizontal_paper_1hz"]
    if crawl.get("fell"):
        ending = f"it fell at {crawl['fell_at_s']:.3f} s: {crawl['fell_reason']}"
    elif "error" in crawl:
        ending = f"it stopped: {crawl['error']}"
    else:
        ending = f"it crawled {crawl['speed_mm_s']:.3g} mm/s"
    lines += [
        "",
        f"**Crawling** (horizontal paper, 1 Hz, the default gait): {ending}.",
        "",
        "**The device rows** of the validation table on this design, beside the default model's",
        "(`docs/validation.json`); bold: not passed.",
        "",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output-dir", type=Path, default=Path("docs/loaded_links"))
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    args = parser.parse_args()
    out = args.output_dir
    (out / "figures").mkdir(parents=True, exist_ok=True)

    prior = RobotDesign().replace({"assembly.membrane_on_links": True})
    design, report = calibrate(prior, [r for r in PAPER_BENCH if r.test != "crawl_speed"])
    design, crawl_fit = _fit_release_time(design)
    atomic_write(out / "design.toml", design.to_toml())
    text = report.format() + "\n\ncrawl_speed: " + json.dumps(crawl_fit) + "\n"
    atomic_write(out / "calibration.txt", text)
    print(text)

    rows = [r for r in validation.ROWS if r.id in DEVICE_ROWS]
    needs = list(dict.fromkeys(k for r in rows for k in r.needs()))
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        results = validation.run_all(needs, executor=pool, design=design)
    table = validation.validate(DEVICE_ROWS, results=results, design=design)
    default = {r["id"]: r for r in json.loads(Path("docs/validation.json").read_text())}
    figures = _figures()
    for draw in (figures.fig_4b, figures.fig_6a, figures.fig_6b, figures.fig_6c):
        draw(results, out / "figures")
    accounting = _stroke_accounting(design)
    crawl = _crawl(design)
    record = {
        "design_changes": design.changes_from(RobotDesign()),
        "calibration": report.to_dict(),
        "crawl_fit": crawl_fit,
        "validation": table,
        "stroke_accounting": accounting,
        "crawl_horizontal_paper_1hz": crawl,
    }
    atomic_write(out / "loaded_links.json", json.dumps(record, indent=2, default=str) + "\n")
    atomic_write(out / "validation.json", json.dumps(table, indent=2) + "\n")
    atomic_write(out / "validation.md", _summary(record) + _markdown(table, default))
    print(validation.format_table(table))
    print(json.dumps({"stroke_accounting": accounting, "crawl": crawl}, indent=2, default=str))


if __name__ == "__main__":
    main()
