"""The commands that write a robot design as TOML: ``design`` (the calibrated design, or
``--design``, with ``--set`` changes; ``--cut`` its laser-cutter file, :mod:`bistable_robot.show.cut`)
and ``calibrate`` (a design fitted to bench measurements).

:func:`add_parser` adds the two; their handlers are :func:`run_design` and :func:`run_calibrate`.
"""

from __future__ import annotations

import json

from bistable_robot.cli._options import _add_design_arguments, _run_design


def add_parser(subparsers) -> None:
    """Add ``design`` and ``calibrate`` to ``subparsers``, in this order."""
    _add_design(subparsers)
    _add_calibrate(subparsers)


def _add_design(subparsers) -> None:
    """``design``: print or write the design (:func:`run_design`)."""
    design = subparsers.add_parser(
        "design",
        help="print or write the whole robot design as TOML",
        description="Every physical parameter of the robot and its scenes, SI units, as TOML: the "
        "calibrated design, or --design FILE.toml, with --set changes. Read back by --design on "
        "crawl, sweep, render and calibrate (a file read back gives a bit-identical run).",
    )
    design.add_argument(
        "--show", action="store_true", help="print the TOML (the default without -o or --cut)"
    )
    design.add_argument("-o", "--output", metavar="FILE.toml", help="write the TOML to this file")
    design.add_argument(
        "--cut",
        metavar="FILE.dxf|FILE.svg",
        help="write the laser-cutter file of the design's PETG part, in mm, DXF or SVG by the suffix: "
        "the outline and the windows on layer CUT, the pads' places on PADS (a reference, not a cut); "
        "the design's digest in the header",
    )
    _add_design_arguments(design, design_only=True)
    design.set_defaults(run=run_design)


def _add_calibrate(subparsers) -> None:
    """``calibrate``: fit a design to bench rows (:func:`run_calibrate`)."""
    calibrate = subparsers.add_parser(
        "calibrate",
        help="fit the design to your own bench measurements (a CSV) and write the fitted design",
        description="Fits what the bench rows identify (electrode width, network-A modulus, pad EA force "
        "and friction, the links' kerf loss, the pads' release time; see docs/calibration.md) and leaves "
        "every other field at the base "
        "design; writes the fitted design as TOML and prints the report.",
    )
    calibrate.add_argument(
        "--bench",
        required=True,
        metavar="FILE.csv",
        help="bench table, header test,bias_m,voltage_v,displacement_m,force_n,substrate (SI units)",
    )
    calibrate.add_argument(
        "--design", metavar="BASE.toml", help="base design (default: the priors, RobotDesign())"
    )
    calibrate.add_argument("-o", "--output", required=True, metavar="FITTED.toml", help="the fitted design")
    calibrate.add_argument("--json", action="store_true", help="print the report as JSON only")
    calibrate.set_defaults(run=run_calibrate)


def run_design(args) -> int:
    """The handler of ``design``: the design as TOML, printed or written, and its laser cut."""
    import sys

    from bistable_robot.model.design import calibrated_design
    from bistable_robot.util.atomic import atomic_write, check_writable

    if args.output:
        check_writable(args.output, "-o")
    if args.cut:
        from bistable_robot.show.cut import check_cut_path, write_cut

        check_cut_path(args.cut, "--cut")
    design = _run_design(args) or calibrated_design()
    text = design.to_toml()
    # The cut first: a design that cannot be cut is refused before the TOML is written.
    counts = write_cut(design, args.cut, what="--cut") if args.cut else None
    if args.output:
        atomic_write(args.output, text)
    printed = args.show or not (args.output or args.cut)
    if printed:
        print(text, end="")
    if counts is not None:
        line = (
            f"wrote {args.cut}: the laser cut of design {design.digest[:12]} in mm, {counts['CUT']} closed "
            f"contours on CUT (outline and windows), {counts['PADS']} pad places on PADS"
        )
        print(line, file=sys.stderr if printed else sys.stdout)  # stdout stays TOML when it is printed
    return 0


def run_calibrate(args) -> int:
    """The handler of ``calibrate``: the fitted design written, its report printed."""
    from bistable_robot.model.design import RobotDesign, load_design
    from bistable_robot.studies.bench import read_bench_csv
    from bistable_robot.studies.calibration import calibrate
    from bistable_robot.util.atomic import atomic_write, check_writable

    check_writable(args.output, "-o")
    rows = read_bench_csv(args.bench)
    base = RobotDesign() if args.design is None else load_design(args.design, base=RobotDesign())
    design, report = calibrate(base, rows)
    provenance = [f"# calibrated by `bistable-robot calibrate` to {args.bench}:"]
    provenance += [f"#   {f.path} <- {f.test}, {len(f.rows)} row(s)" for f in report.fitted] or [
        "#   nothing"
    ]
    provenance += [f"#   left at the base design: {p}" for p in report.left_at_base]
    atomic_write(args.output, "\n".join(provenance) + "\n" + design.to_toml())
    if args.json:
        print(json.dumps({**report.to_dict(), "output": args.output}, indent=2))
    else:
        print(report.format())
        print(f"wrote {args.output}")
    return 0
