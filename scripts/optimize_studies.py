"""The two design studies of docs/optimize.md: five fields on horizontal paper and on the 10 g
payload climb, each 100 trials on two worker processes, against the paper's design.

Usage: .venv/bin/python scripts/optimize_studies.py [--trials 100] [--workers 2] [--only NAME]
       [-o docs/optimize]

Each study is :func:`bistable_robot.optimize` (TPE, seed 0, the default checks and cycles) over
:data:`FIELDS`; its outputs (report.md, trials.csv, best.toml, the figures) go to ``-o/<name>/``,
its storage to ``out/optimize/<name>.db`` (a rerun continues it: delete it for a fresh study).
``-o/studies.json`` records, per study, the command-line equivalent, the wall time of the call,
the trials and the best trial's fields, speed and margins; the tables of docs/optimize.md between
:data:`MARKERS` are rewritten from it and each study's ``comparison.json``. Exits 3 if a study has
no feasible trial or a failed one.
"""

import argparse
import json
import sys
import time
from pathlib import Path

import bistable_robot
from bistable_robot.util.atomic import atomic_write, write_between_markers

FIELDS = {
    "frequency_hz": None,  # per study
    "mechanism.link_width_m": (0.45e-3, 0.8e-3),
    "mechanism.bias_m": (3.5e-3, 5e-3),
    "pads.diameter_m": (15e-3, 30e-3),
    "actuator_voltage_v": (3000.0, 4000.0),
}
"""The five varied fields (SI): the links' drawn width and bias, the pads' size, the actuator
voltage (up to the paper's 4 kV, where the default coarse step holds) and the gait frequency."""

STUDIES = {
    "horizontal-paper": {"scenario": "horizontal-paper", "frequency_hz": (0.3, 2.0)},
    "payload-climb": {"scenario": "vertical-acrylic-payload", "frequency_hz": (0.2, 1.5)},
}


def run(name: str, trials: int, workers: int, output: Path) -> dict:
    settings = STUDIES[name]
    vary = FIELDS | {"frequency_hz": settings["frequency_hz"]}
    folder = output / name
    storage = Path("out/optimize").resolve()
    storage.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    result = bistable_robot.optimize(
        settings["scenario"],
        vary=vary,
        output=folder,
        trials=trials,
        workers=workers,
        seed=0,
        storage=f"sqlite:///{storage / f'{name}.db'}",
        study=name,
        video=False,
    )
    wall = time.perf_counter() - started
    best = result.best
    bounds = " ".join(f"--vary {k}={lo!r}:{hi!r}" for k, (lo, hi) in vary.items())
    return {
        "command": f"bistable-robot optimize --scenario {settings['scenario']} {bounds} --trials {trials} "
        f"--workers {workers} --no-video -o {folder}",
        "wall_s": wall,
        "workers": workers,
        "trials": result.total,
        "ran": result.ran,
        "feasible": sum(1 for r in result.rows if r["feasible"]),
        "failed": result.failed,
        "best": None if best is None else {k: v for k, v in best.items() if k not in ("reason", "failure")},
    }


MARKERS = ("<!-- optimize_studies.py: start -->", "<!-- optimize_studies.py: end -->")
"""The part of docs/optimize.md this script writes."""

UNITS = {"_m": (1e3, "mm"), "_v": (1e-3, "kV"), "_hz": (1.0, "Hz")}
MARGIN_UNITS = {"kerf": (1e3, "mm"), "breakdown": (1e-3, "kV"), "bistable": (1e3, "mm"),
                "switches": (1.0, "V"), "yield": (100.0, "% strain"), "anchor": (1e3, "mN"),
                "runs": (1.0, "met"), "snaps": (1.0, "met")}  # fmt: skip


def _shown(name: str, value) -> tuple[str, str]:
    """A field's label with its display unit, and its value in that unit."""
    for suffix, (scale, unit) in UNITS.items():
        if name.endswith(suffix):
            return f"{name} ({unit})", "-" if value is None else f"{value * scale:.4g}"
    return name, "-" if value is None else f"{value:.4g}"


def _cells(numbers: dict | None, what: str, key: str = "") -> str:
    if numbers is None:
        return "-"
    if what == "field":
        return _shown(key, numbers["fields"][key])[1]
    if what == "speed":
        return "-" if numbers["speed_mm_s"] is None else f"{numbers['speed_mm_s']:.3g}"
    if what == "cut":
        return " / ".join("-" if v is None else f"{v:.3g}" for v in numbers["cut_speeds_mm_s"])
    margin, met = (numbers["margins"] or {}).get(key), (numbers["met"] or {}).get(key)
    if margin is None:
        return "-" if met is None else ("met" if met else "fails")
    return f"{margin * MARGIN_UNITS[key][0]:.3g}{'' if met else ' (fails)'}"


def table(name: str, entry: dict, comparison: dict) -> list[str]:
    """The Markdown table of one study: the paper's design against the optimum."""
    base, best = comparison["base"], comparison["optimum"]
    lines = [
        f"**{name}** ({STUDIES[name]['scenario']}): {entry['trials']} trials, {entry['feasible']} feasible, "
        f"{entry['failed']} failed, {entry['wall_s']:.0f} s wall on {entry['workers']} workers "
        f"([report]({name}/report.md), [trials]({name}/trials.csv)).",
        "",
        "| | the paper's design | optimum |",
        "|---|---|---|",
    ]
    lines += [
        f"| {_shown(k, None)[0]} | {_cells(base, 'field', k)} | {_cells(best, 'field', k)} |" for k in FIELDS
    ]
    lines.append(f"| speed (mm/s) | {_cells(base, 'speed')} | {_cells(best, 'speed')} |")
    for check, (_, unit) in MARGIN_UNITS.items():
        label = f"margin {check} ({unit})" if unit != "met" else check
        lines.append(f"| {label} | {_cells(base, 'margin', check)} | {_cells(best, 'margin', check)} |")
    lines.append(
        f"| speed at link width -0.05 / 0 / +0.05 mm | {_cells(base, 'cut')} | {_cells(best, 'cut')} |"
    )
    return [*lines, ""]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--only", choices=sorted(STUDIES))
    parser.add_argument("-o", "--output", default="docs/optimize")
    args = parser.parse_args(argv)
    output = Path(args.output)
    output.mkdir(parents=True, exist_ok=True)
    record_path = output / "studies.json"
    record = json.loads(record_path.read_text()) if record_path.exists() else {}
    for name in [args.only] if args.only else STUDIES:
        record[name] = run(name, args.trials, args.workers, output)
        atomic_write(record_path, json.dumps(record, indent=2) + "\n")  # as each study ends
        print(f"{name}: {record[name]['wall_s']:.0f} s, {record[name]['trials']} trials", file=sys.stderr)
    text = []
    for name, entry in record.items():
        text += table(name, entry, json.loads((output / name / "comparison.json").read_text()))
    write_between_markers(Path("docs/optimize.md"), *MARKERS, "\n".join(text))
    bad = [n for n, r in record.items() if r["best"] is None or r["failed"]]
    return 3 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
