"""The ``sweep`` command: crawl speed over gait frequency and the product of ``--param`` values,
on a process pool, resumable from its CSV (:func:`bistable_robot.studies.sweep.sweep`).

:func:`add_parser` adds it; its handler is :func:`run`. The argparse types of its lists are
:func:`_frequency_list` and :func:`_param_values`.
"""

from __future__ import annotations

import argparse
import sys

from bistable_robot.cli._options import (
    EXIT_FAILED,
    OVERRIDE_HELP,
    RUN_NAMES,
    _add_callback_for_workers,
    _add_design_arguments,
    _add_step_arguments,
    _callback_for_workers,
    _check_name,
    _design,
    _step_overrides,
    _value,
    _with_flags,
)
from bistable_robot.cli._types import _cycles, _hertz
from bistable_robot.model.scenes import SCENARIOS
from bistable_robot.studies.sweep_store import is_failed


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand (:func:`bistable_robot.studies.sweep.sweep`) to ``subparsers`` (of
    :func:`~bistable_robot.cli.build_parser`; also exported there as ``add_sweep_command``).

    The handler, :func:`run`, is set as both ``run`` (what :func:`~bistable_robot.cli.main` calls)
    and ``func``; it returns 0, or :data:`~bistable_robot.cli._options.EXIT_FAILED` (3) after
    writing everything if a point failed (:func:`~bistable_robot.studies.sweep_store.is_failed`) and
    ``--allow-failures`` is not given; bad input raises ValueError (one line and exit 2 in
    :func:`~bistable_robot.cli.main`). ``-o``'s folder must exist.
    """
    command = subparsers.add_parser(
        "sweep",
        help="sweep crawl speed over gait frequency and any override, in parallel, resumable",
        description="Run the gait over frequencies x the product of --param values, one process per core; "
        "append one CSV row per point as it finishes (a rerun skips the points already in the CSV with "
        "the same inputs, its run_key column) and plot speed against frequency (PNG next to the CSV). "
        "Exits 3 if a point failed, 130 on Ctrl-C (rerun to resume).",
    )
    command.add_argument("--scenario", required=True, choices=sorted(SCENARIOS), help="the scene")
    command.add_argument(
        "--frequencies",
        required=True,
        type=_frequency_list,
        metavar="HZ,HZ,...",
        help="gait frequencies, bare numbers in Hz or with the unit: 0.1,0.5,1 or 0.1Hz,0.5Hz,1Hz",
    )
    command.add_argument(
        "--param",
        type=_param_values,
        action="append",
        default=[],
        metavar="KEY=V1,V2",
        help=f"a swept override and its values, repeatable: {OVERRIDE_HELP}",
    )
    _add_design_arguments(command, set_help=f"a fixed override of every point, repeatable: {OVERRIDE_HELP}")
    command.add_argument("--workers", type=int, help="worker processes (default: one per core)")
    command.add_argument(
        "--cycles",
        type=_cycles,
        help="cycles per point, or auto: until two successive strides agree (default auto, at most 3 "
        "below 0.5 Hz, else 4)",
    )
    _add_step_arguments(command)
    command.add_argument(
        "-o", "--output", required=True, help="output CSV file in an existing folder (PNG written next to it)"
    )
    command.add_argument(
        "--no-progress", action="store_true", help="no progress bar (shown on a terminal's stderr otherwise)"
    )
    _add_callback_for_workers(command)
    command.add_argument(
        "--allow-failures",
        action="store_true",
        help="exit 0 even if points failed (diverged or fell); default: exit 3",
    )
    command.set_defaults(run=run, func=run, interrupted="interrupted; rerun the same command to resume")
    return command


def _elements(text: str, values: str) -> list[str]:
    """The comma-separated elements of ``values`` (part of the argument ``text``); an empty one
    (``1,,2``, a trailing comma) is refused, not skipped: it is a typo, not a request for fewer points."""
    parts = values.split(",")
    for position, part in enumerate(parts, start=1):
        if not part.strip():
            raise argparse.ArgumentTypeError(
                f"{text!r}: element {position} of {len(parts)} is empty; separate the values by single commas"
            )
    return parts


def _frequency_list(text: str) -> list[float]:
    """argparse type: comma-separated frequencies, each a bare number in Hz or with the unit (1Hz)."""
    return [_hertz(part) for part in _elements(text, text)]


def _param_values(text: str) -> tuple[str, list]:
    """argparse type: ``key=v1,v2,...``; each value a float, true/false or a name (integrator), or a
    number with the unit ``key`` ends in (:func:`_value`; the name is checked by :func:`_sweep`)."""
    key, sep, values = text.partition("=")
    if not sep or not key.strip() or not values.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is not of the form key=v1,v2,...")
    key = key.strip()
    return key, [_value(key, part) for part in _elements(text, values)]


def _describe(row: dict, names: list[str]) -> str:
    """A failed point in a few words: its frequency and parameters, and fell or error."""
    where = " ".join([f"{row['frequency_hz']:g} Hz", *(f"{n}={row[n]}" for n in names)])
    if row.get("error"):
        return f"{where} (error)"
    at = row.get("fell_at_s")
    return f"{where} (fell{f' at {at:g} s' if at is not None else ''})"


def run(args) -> int:
    """The handler of ``sweep``, under the ``--callback`` of its workers."""
    with _callback_for_workers(args):
        return _sweep(args)


def _sweep(args) -> int:
    from bistable_robot.studies.sweep import sweep
    from bistable_robot.util.atomic import check_writable

    check_writable(args.output, "-o")
    params: dict[str, list] = {}
    for key, values in args.param:
        _check_name("--param", key, RUN_NAMES)
        if key in params:
            raise ValueError(f"--param {key} is given twice; list all its values in one: {key}=v1,v2")
        params[key] = values
    for key, value in _with_flags(args, _step_overrides(args)).items():  # fixed: one value
        if key in params:
            raise ValueError(f"{key} is given both as --param and as --set")
        params[key] = [value]
    result = sweep(
        args.scenario,
        args.frequencies,
        params,
        output=args.output,
        workers=args.workers,
        cycles=args.cycles,
        progress=not args.no_progress and sys.stderr.isatty(),  # a log file gets no bar
        design=_design(args),
    )
    print(
        f"sweep {args.scenario}: {result.ran} points run, {result.skipped} skipped (already in the CSV), "
        f"{result.failed} failed, {result.wall_s:.1f} s wall: {result.csv_path}, {result.png_path}"
    )
    if not result.failed:
        return 0
    bad = [_describe(r, list(params)) for r in result.rows if is_failed(r)]
    print(
        f"{len(bad)} of {len(result.rows)} sweep points failed (see the error and fell columns of "
        f"{result.csv_path}): {', '.join(bad)}",
        file=sys.stderr,
    )
    return 0 if args.allow_failures else EXIT_FAILED
