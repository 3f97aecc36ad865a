"""Fit the free parameters to the paper's calibration data only and store them with that data.

Usage: .venv/bin/python scripts/calibrate.py [--output PATH]

Runs ``calibrate(RobotDesign(), PAPER_BENCH)`` (the priors and the paper's six data as bench
rows) and writes bistable_robot/data/calibration.json (the package reads it at run time): the
fitted values, the data they were fitted to with sources, what the calibrated model gives for
each datum, the assumptions of the fit and the fit's report. See
bistable_robot/studies/calibration.py for the method.
"""

import argparse
import json
from pathlib import Path

import bistable_robot
from bistable_robot.model.calibration_record import CALIBRATION_FILE
from bistable_robot.model.design import RobotDesign, field_sources
from bistable_robot.studies.bench import PAPER_BENCH
from bistable_robot.studies.calibration import DATA, FITS, calibrate, paper_record
from bistable_robot.util.atomic import atomic_write, write_between_markers

DEFAULT = Path(bistable_robot.__file__).parent / "data" / CALIBRATION_FILE
DOC = Path(__file__).resolve().parents[1] / "docs" / "calibration.md"
START, END = "<!-- fits:start -->", "<!-- fits:end -->"


def fits_table(design) -> str:
    """docs/calibration.md's table of the fits (calibration.FITS): each field, the paper's
    datum it consumes, its prior and where that comes from, and the fitted value."""
    prior, sources = RobotDesign(), field_sources()
    lines = ["| field | fitted to (paper) | how | prior (source) | fitted |", "|---|---|---|---|---|"]
    for fit in FITS:
        datum = DATA[fit.datum]
        lines.append(
            f"| `{fit.path}` | {datum.value:g} {datum.unit}: {datum.source} | {fit.how} "
            f"| {prior.get(fit.path):.6g} ({sources[fit.path]}) | {design.get(fit.path):.6g} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=DEFAULT, help=f"where to write (default {DEFAULT})")
    args = parser.parse_args()
    design, report = calibrate(RobotDesign(), PAPER_BENCH)
    record = paper_record(design, report)
    record["package_version"] = bistable_robot.__version__
    atomic_write(args.output, json.dumps(record, indent=2) + "\n")  # a reader never sees half a file
    print(report.format())
    data = {d["key"]: d["value"] for d in record["data"]}
    for key, value in record["achieved"].items():
        print(f"{key:32s} model {value:.6g}  datum {data[key]:.6g}  rel. error {value / data[key] - 1:+.2e}")
    print(f"wrote {args.output}")
    if args.output == DEFAULT:  # the package's record: its table in the docs too
        write_between_markers(DOC, START, END, fits_table(design))
        print(f"wrote {DOC}'s table of the fits")


if __name__ == "__main__":
    main()
