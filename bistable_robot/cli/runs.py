"""The commands of one gait run: ``crawl`` (run and summarise, optionally writing the
trajectory), ``plot`` (a trajectory or a sweep CSV to a PNG: :func:`plot_file`) and ``view``
(MuJoCo's interactive viewer). ``render``, a run written to a video, is
:mod:`bistable_robot.cli.render`.

:func:`add_parser` adds the three; their handlers are :func:`run_crawl`, :func:`run_plot` and
:func:`run_view`. The simulator, the viewer and the plotting are imported inside the handlers.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from bistable_robot.cli._options import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    _add_design_arguments,
    _add_run_arguments,
    _run_inputs,
)
from bistable_robot.cli._types import FREQUENCY_HELP, _cycles, _hertz, _seconds
from bistable_robot.model.scenes import SCENARIOS
from bistable_robot.util.errors import SimulationError


def add_parser(subparsers) -> None:
    """Add ``crawl``, ``plot`` and ``view`` to ``subparsers``, in this order."""
    _add_crawl(subparsers)
    _add_plot(subparsers)
    _add_view(subparsers)


def _add_crawl(subparsers) -> None:
    """``crawl``: one gait run and its summary (:func:`run_crawl`)."""
    crawl = subparsers.add_parser(
        "crawl",
        help="run the Fig. 9c gait in a scenario and print speed, stride and stroke",
        description="Crawl (or climb) for some cycles and summarise: mean speed and stride over whole "
        "cycles with the first left out, mean shuttle stroke, crossed (gap) or slid_back (vertical).",
    )
    crawl.add_argument("--scenario", required=True, choices=sorted(SCENARIOS), help="the scene")
    crawl.add_argument("--frequency", type=_hertz, required=True, metavar="HZ", help=FREQUENCY_HELP)
    crawl.add_argument(
        "--cycles",
        type=_cycles,
        default=4,
        help="whole cycles to run, >= 2, or auto: until two successive strides agree, at most 6 (default 4)",
    )
    _add_run_arguments(crawl)
    _add_design_arguments(crawl)
    crawl.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    crawl.add_argument(
        "--trajectory",
        metavar="FILE.csv|FILE.npz",
        help="also write the time series, one row per 1 ms sample, SI units in the column names "
        "(time_s, frame_x_m, frame_vx_m_s, shuttle_u_m, shuttle_du_m_s, pad levels, commanded and actual "
        "voltages *_v, mechanism_force_n, membrane_force_n); a run that fails writes its samples up to "
        "the failure and still exits 3",
    )
    crawl.add_argument(
        "--no-progress", action="store_true", help="no progress bar (shown on a terminal's stderr otherwise)"
    )
    crawl.set_defaults(run=run_crawl)


def _add_plot(subparsers) -> None:
    """``plot``: a result file to a PNG (:func:`run_plot`)."""
    plot = subparsers.add_parser(
        "plot",
        help="draw a trajectory file (crawl --trajectory) or a sweep CSV (sweep -o) to a PNG",
        description="A trajectory: stacked panels against time (frame position, shuttle displacement, "
        "pad levels, voltages commanded and reached, the forces on the shuttle), units on the axes. A "
        "sweep CSV: speed against gait frequency, one line per combination of the swept parameters. "
        "The title names the scenario, the gait frequency and the design (first 8 hex digits of its "
        "digest) where the file records them. A file of another kind: one line and exit 2.",
    )
    plot.add_argument(
        "file", metavar="FILE", help="a trajectory (.csv or .npz of crawl --trajectory) or a sweep CSV"
    )
    plot.add_argument(
        "-o", "--output", metavar="OUT.png", help="the PNG (default: FILE with .png, beside it)"
    )
    plot.set_defaults(run=run_plot)


def _add_view(subparsers) -> None:
    """``view``: the gait in MuJoCo's viewer (:func:`run_view`)."""
    view = subparsers.add_parser(
        "view",
        help="watch the gait in MuJoCo's interactive viewer, in real time (needs a display)",
        description="Opens MuJoCo's viewer on the scene and runs the Fig. 9c gait in real time until "
        "the window is closed. Without a display (or under MUJOCO_GL=osmesa/egl) prints one line and "
        "exits 2; exits 3 if the robot falls or the run diverges.",
    )
    view.add_argument("--scenario", required=True, choices=sorted(SCENARIOS), help="the scene")
    view.add_argument("--frequency", type=_hertz, required=True, metavar="HZ", help=FREQUENCY_HELP)
    view.add_argument(
        "--seconds",
        type=_seconds,
        metavar="SECONDS",
        help="stop the physics after this simulated time, in s or with a unit (500ms) (default: never)",
    )
    _add_run_arguments(view)
    _add_design_arguments(view)
    view.set_defaults(run=run_view)


def run_crawl(args) -> int:
    """The handler of ``crawl``: one run, its summary, and the trajectory if asked for."""
    from bistable_robot.show.trajectory import check_trajectory_path, write_trajectory
    from bistable_robot.sim.rollout import simulate

    if args.trajectory is not None:  # a wrong ending or an unwritable folder: before any work
        check_trajectory_path(args.trajectory)
    progress = not args.no_progress and sys.stderr.isatty()
    inputs = _run_inputs(args)  # built and checked once, here: the run takes them as they are
    try:
        run = simulate(
            args.scenario, frequency=args.frequency, cycles=args.cycles, progress=progress, inputs=inputs
        )
    except SimulationError as error:
        partial = getattr(error, "partial_run", None)
        if args.trajectory is None or partial is None:
            raise
        # Nothing computed is lost: the samples up to the failure, for diagnosing it.
        write_trajectory(partial, args.trajectory, partial=True)
        note = _trajectory_note(args.trajectory, partial, "partial: up to the failure")
        print(f"error: {error}; {note}", file=sys.stderr)
        return EXIT_FAILED
    summary = run.summary
    note = None
    if args.trajectory is not None:
        write_trajectory(run, args.trajectory)
        note = _trajectory_note(args.trajectory, run, "ends at the fall" if summary["fell"] else None)
    if args.json:
        print(json.dumps(summary))
    elif summary["fell"]:  # no crawl numbers to print: they are None
        print(f"{summary['scenario']}: fell at {summary['fell_at_s']:.6g} s")
    else:
        print(
            f"{summary['scenario']} at {summary['frequency_hz']:g} Hz: "
            f"speed {summary['speed_mm_s']:.3f} mm/s, stride {summary['stride_mm']:.3f} mm, "
            f"shuttle stroke {summary['shuttle_stroke_mm']:.3f} mm"
        )
        for key in ("crossed", "touched_ceiling", "slid_back", "max_slip_mm"):
            if key in summary:
                print(f"{key}: {summary[key]}")
    if summary["fell"]:  # a run that went wrong never exits 0
        settings = f"timestep {summary['timestep']:g} s, integrator {summary['integrator']}"
        message = f"error: t={summary['fell_at_s']:.6g} s: {summary['fell_reason']} ({settings})"
        print(message + (f"; {note}" if note else ""), file=sys.stderr)
        return EXIT_FAILED
    if note:  # with --json, stdout carries the JSON alone
        print(note, file=sys.stderr if args.json else sys.stdout)
    return 0


def _trajectory_note(path, run, how: str | None) -> str:
    """``trajectory FILE: N samples to t = T s`` and, for a failed run, ``how`` the file ends."""
    end = f" to t={run.time_s[-1]:.6g} s" if len(run.time_s) else ""
    return f"trajectory {path}: {len(run.time_s)} samples{end}" + (f" ({how})" if how else "")


PLOT_ACCEPTS = (
    "plot draws a trajectory (.csv or .npz of `bistable-robot crawl --trajectory`) or a sweep CSV "
    "(`bistable-robot sweep -o`)"
)


def plot_file(path, output=None) -> Path:
    """Draw a result file to a PNG, whichever of the two it is: a trajectory (:func:`plot_trajectory`)
    or a sweep CSV (:func:`bistable_robot.studies.sweep_plot.plot_sweep`: speed against gait frequency),
    a CSV told apart by its header (``time_s``, or the sweep's ``scenario``, ``frequency_hz`` and
    ``speed_mm_s``).

    Args:
        path: The file.
        output: The PNG; default :func:`default_plot_path`. Its folder must exist.

    Returns:
        The PNG's path.

    Raises:
        ValueError: One line naming the file, what kind of file it is and what ``plot`` accepts
            (:data:`PLOT_ACCEPTS`); or naming ``-o`` if that is not a writable ``.png``.
    """
    from bistable_robot.show.trajectory import SUFFIXES, default_plot_path, plot_trajectory
    from bistable_robot.studies.sweep_plot import SWEEP_COLUMNS, plot_sweep
    from bistable_robot.util.atomic import check_writable

    path = Path(path)
    output = default_plot_path(path) if output is None else Path(output)
    if output.suffix.lower() != ".png":
        raise ValueError(f"-o {str(output)!r}: the figure is a PNG; give a name ending in .png")
    if not path.is_file():
        what = "is a folder" if path.is_dir() else "does not exist"
        raise ValueError(f"FILE {str(path)!r} {what}; {PLOT_ACCEPTS}")
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        kind = f"a {suffix} file" if suffix else "a file with no ending"
        raise ValueError(f"FILE {str(path)!r} is {kind}; {PLOT_ACCEPTS}")
    if suffix == ".csv":
        try:
            with open(path) as f:
                header = f.readline().strip().split(",")
        except UnicodeDecodeError:
            raise ValueError(f"FILE {str(path)!r} is named .csv but is not text; {PLOT_ACCEPTS}") from None
        if "time_s" not in header:
            if all(c in header for c in SWEEP_COLUMNS):
                check_writable(output, "-o")
                return plot_sweep(path, output)
            shown = ", ".join(header[:6]) + (", ..." if len(header) > 6 else "")
            what = f"a CSV with the columns {shown}" if any(header) else "an empty file"
            lacks = ", ".join(c for c in SWEEP_COLUMNS if c not in header)
            raise ValueError(
                f"FILE {str(path)!r} is {what}: neither a trajectory (no column 'time_s') nor a sweep "
                f"(no {lacks}); {PLOT_ACCEPTS}"
            )
    return plot_trajectory(path, output)


def run_plot(args) -> int:
    """The handler of ``plot``: :func:`plot_file`, and the PNG's path."""
    # A trajectory or a sweep CSV, by its header; anything else is one line naming it (exit 2).
    print(f"wrote {plot_file(args.file, args.output)}")
    return 0


def run_view(args) -> int:
    """The handler of ``view``: the gait in MuJoCo's viewer until its window is closed."""
    from bistable_robot.show.viewer import view_gait
    from bistable_robot.util.errors import NoDisplayError

    try:
        result = view_gait(
            args.scenario,
            frequency=args.frequency,
            seconds=args.seconds,
            inputs=_run_inputs(args),
        )
    except NoDisplayError as error:  # this machine cannot open a window: nothing was run
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if result["fell"]:
        print(f"error: t={result['time_s']:.6g} s: {result['fell_reason']}", file=sys.stderr)
        return EXIT_FAILED
    print(f"viewer closed at t={result['time_s']:.6g} s simulated")
    return 0
