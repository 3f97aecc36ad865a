"""The ``optimize`` command: an optuna study of design and gait fields under the physics'
checks, resumable from its storage, on several worker processes (:func:`bistable_robot.optimize`).

:func:`add_parser` adds it; its handler is :func:`run`. ``--vary``'s argparse type is :func:`_vary`.
"""

from __future__ import annotations

import argparse
import sys

from bistable_robot.cli._options import (
    EXIT_FAILED,
    OVERRIDE_HELP,
    _add_callback_for_workers,
    _add_design_arguments,
    _callback_for_workers,
    _design,
    _overrides,
    _value,
)
from bistable_robot.cli._types import _cycles, _hertz, _output_folder, _seconds
from bistable_robot.model.scenes import SCENARIOS


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``optimize`` subcommand to ``subparsers``. Its handler returns 0; or
    :data:`~bistable_robot.cli._options.EXIT_FAILED` (3), after writing everything, when no trial
    is feasible or a trial failed (a timeout, an error) and ``--allow-failures`` is not given."""
    from bistable_robot.studies.design_space import OBJECTIVES

    command = subparsers.add_parser(
        "optimize",
        help="optimise design and gait fields under the physics' checks (optuna), resumable, parallel",
        description="Sample --vary fields with optuna, run and check every trial (bi-stable links that "
        "switch at the voltage, the membrane below breakdown, the middle pad holding the actuator's force, "
        "the links below PETG's yield strain, links above the cutter's narrowest, no fall, a snap in every "
        "cycle), and write "
        "into -o: study.db (the storage, unless --storage), trials.csv, best.toml, history.png, "
        "importances.png, pareto.png (two objectives), report.md and best.mp4. A rerun with the same "
        "storage and study continues it. Exits 3 if no trial is feasible or one failed, 130 on Ctrl-C.",
    )
    command.add_argument("--scenario", required=True, choices=sorted(SCENARIOS), help="the scene")
    command.add_argument(
        "--vary",
        type=_vary,
        action="append",
        required=True,
        metavar="FIELD=LOW:HIGH[:log]",
        help="a varied field and its range, repeatable: frequency_hz or a design or gait field (the names "
        "of --set); SI, or with the unit its name ends in (link_width_m=0.4mm:0.8mm); :log for a log scale",
    )
    command.add_argument(
        "--objective",
        default="speed",
        metavar="NAME[,NAME]",
        help=f"one objective, or two (comma-separated) for a Pareto front: {', '.join(OBJECTIVES)} "
        "(default speed)",
    )
    _add_design_arguments(command, set_help=f"a fixed override of every trial, repeatable: {OVERRIDE_HELP}")
    command.add_argument(
        "--frequency",
        type=_hertz,
        default=1.0,
        metavar="HZ",
        help="the gait frequency where frequency_hz is not varied (default 1 Hz)",
    )
    _add_study_arguments(command)
    command.add_argument("-o", "--output", required=True, type=_output_folder, help="the output folder")
    command.add_argument("--no-video", action="store_true", help="no video of the optimum")
    command.add_argument("--no-progress", action="store_true", help="no progress bar")
    command.add_argument("--allow-failures", action="store_true", help="exit 0 even if trials failed")
    _add_callback_for_workers(command)
    command.set_defaults(
        run=run, func=run, interrupted="interrupted; rerun the same command to continue the study"
    )
    return command


def _add_study_arguments(command) -> None:
    """The options of the study itself: trials, seed, sampler, storage, workers, robustness."""
    from bistable_robot.studies.design_checks import CHECKS
    from bistable_robot.studies.design_trial import ROBUST_MODES
    from bistable_robot.studies.optimize import DEFAULT_SAMPLER, SAMPLERS

    command.add_argument(
        "--trials", type=int, default=50, help="trials the study holds when done (default 50)"
    )
    command.add_argument("--seed", type=int, default=0, help="the sampler's seed (default 0)")
    command.add_argument(
        "--sampler",
        choices=SAMPLERS,
        default=None,
        help=f"optuna's sampler (default {DEFAULT_SAMPLER}, for one objective or two)",
    )
    command.add_argument(
        "--storage", metavar="URL", help="an optuna storage URL (default a SQLite file in -o)"
    )
    command.add_argument("--study", metavar="NAME", help="the study's name (default SCENARIO-OBJECTIVES)")
    command.add_argument("--workers", type=int, default=1, help="worker processes on the storage (default 1)")
    command.add_argument("--cycles", type=_cycles, default="auto", help="cycles per run, or auto (default)")
    command.add_argument(
        "--robust",
        choices=ROBUST_MODES,
        help="the speed as the mean or the worst over the cut's tolerance in link width",
    )
    command.add_argument(
        "--robust-samples", type=int, default=3, help="link widths of a robust trial (default 3)"
    )
    command.add_argument(
        "--skip-check",
        action="append",
        default=[],
        choices=CHECKS,
        metavar="CHECK",
        help="a check that does not decide feasibility, repeatable (its margin is still kept): "
        f"{', '.join(CHECKS)}",
    )
    command.add_argument(
        "--trial-timeout",
        type=_seconds,
        default=120.0,
        metavar="SECONDS",
        help="a trial's most wall time; past it the trial fails (default 120 s)",
    )


def _vary(text: str) -> tuple[str, tuple]:
    """argparse type: ``FIELD=LOW:HIGH`` or ``FIELD=LOW:HIGH:log``, each bound SI or with the unit
    the field's name ends in (:func:`~bistable_robot.cli._options._value`)."""
    key, sep, spec = text.partition("=")
    parts = spec.split(":")
    if not sep or not key.strip() or len(parts) not in (2, 3) or not all(p.strip() for p in parts):
        raise argparse.ArgumentTypeError(
            f"--vary {text!r} is not of the form FIELD=LOW:HIGH or FIELD=LOW:HIGH:log"
        )
    key = key.strip()
    if len(parts) == 3 and parts[2].strip() != "log":
        raise argparse.ArgumentTypeError(f"--vary {text!r}: the third part may only be 'log'")
    bounds = [_value(key, p) for p in parts[:2]]
    for bound, part in zip(bounds, parts, strict=False):
        if isinstance(bound, bool) or not isinstance(bound, float):
            raise argparse.ArgumentTypeError(f"--vary {text!r}: {part!r} is not a number")
    return key, (*bounds, *(["log"] if len(parts) == 3 else []))


def run(args) -> int:
    """The handler of ``optimize``, under the ``--callback`` of its workers."""
    with _callback_for_workers(args):
        return _optimize(args)


def _optimize(args) -> int:
    from bistable_robot import optimize

    vary: dict = {}
    for key, spec in args.vary:
        if key in vary:
            raise ValueError(f"--vary {key} is given twice")
        vary[key] = spec
    result = optimize(
        args.scenario,
        vary=vary,
        output=args.output,
        objectives=args.objective,
        fixed=_overrides(args),
        design=_design(args),
        frequency_hz=args.frequency,
        trials=args.trials,
        seed=args.seed,
        sampler=args.sampler,
        storage=args.storage,
        study=args.study,
        workers=args.workers,
        cycles=args.cycles,
        robust=args.robust,
        robust_samples=args.robust_samples,
        trial_timeout_s=args.trial_timeout,
        skip_checks=args.skip_check,
        progress=not args.no_progress and sys.stderr.isatty(),
        video=not args.no_video,
    )
    print(_summary(result))
    if result.best is None:
        print(f"no trial is feasible: see {result.paths['report']}", file=sys.stderr)
        return EXIT_FAILED
    if result.failed and not args.allow_failures:
        print(
            f"{result.failed} trials failed (see the failure column of {result.paths['trials']})",
            file=sys.stderr,
        )
        return EXIT_FAILED
    return 0


def _summary(result) -> str:
    """One line: the study, its trials, the best and the files."""
    feasible = sum(1 for r in result.rows if r["feasible"])
    text = (
        f"optimize {result.study}: {result.total} trials ({result.ran} run now), {feasible} feasible, "
        f"{result.failed} failed, {result.wall_s:.1f} s wall"
    )
    if result.best is not None:
        aims = ", ".join(
            f"{k.removeprefix('objective_')} {v:.4g}"
            for k, v in result.best.items()
            if k.startswith("objective_")
        )
        text += f"; best trial {result.best['number']}: {aims}"
    folder = result.paths["report"].parent
    return text + f"; outputs in {folder} (storage {result.storage})"
