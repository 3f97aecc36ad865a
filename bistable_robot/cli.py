"""The ``bistable-robot`` console script.

Every subcommand has ``--help``. Bad input prints one line (the ValueError's message, which
names the parameter, its value and what is allowed, or the OS error of an output path that
cannot be written) and exits 2; output paths are checked before any work. A problem with no
equilibrium or a diverging simulation prints one line and exits 3, as do ``sweep`` and
``validate`` after writing everything when a point or a row failed (unless
``--allow-failures``). Ctrl-C prints one line and exits 130. No tracebacks.

Every flag that takes a physical quantity names its unit in its metavar and help (``--bias MM``,
``--voltage KV``, ``--frequency HZ``, ``--timestep SECONDS``): a bare number is in that unit, and
a unit suffix is taken too (``--bias 0.0045m``, ``--voltage 4000V``, ``--timestep 0.1ms``:
:mod:`bistable_robot.util.units`). ``--set`` and ``--param`` values are SI, as the fields' names say,
or carry the unit the name ends in (``--set link_width_m=0.6mm``).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import warnings
from pathlib import Path

from bistable_robot.model.design import RobotDesign
from bistable_robot.model.scenes import (
    COARSE_TIMESTEP_S,
    FINE_WINDOW_RELEASE_TIMES,
    FINE_WINDOW_S,
    GAIT_NAMES,
    SCENARIOS,
    SETTING_NAMES,
)
from bistable_robot.studies.sweep_store import is_failed, parse_value
from bistable_robot.util import gl_backend, units
from bistable_robot.util.checks import unknown_name_error
from bistable_robot.util.errors import NoEquilibriumError, SimulationError

EXIT_BAD_INPUT = 2
EXIT_FAILED = 3
EXIT_INTERRUPTED = 130
"""128 + SIGINT, what a shell reports for a command stopped by Ctrl-C."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line and exit code 2."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _quantity(unit: str, default_unit: str, slip=None):
    """argparse type: a number in ``default_unit``, or with a unit of ``unit`` (``4mm``, ``0.004m``:
    :func:`bistable_robot.util.units.quantity`), returned in ``unit``. ``slip(text, value)`` says why a
    value that parses is a slip (a wrong unit, most likely), or returns None."""

    def parse(text: str) -> float:
        try:
            value = units.quantity(text, unit, default_unit)
        except ValueError as error:
            raise argparse.ArgumentTypeError(str(error)) from None
        why = slip and slip(text, value)
        if why:
            raise argparse.ArgumentTypeError(why)
        return value

    return parse


def _typed(text: str, default_unit: str) -> str:
    """``text`` as read: ``0.004 mm`` for a bare ``0.004``, ``0.004mm`` as typed."""
    return text.strip() if units.split_unit(text) else f"{text.strip()} {default_unit}"


def _bare_hint(text: str, default_unit: str, meant_unit: str, meant: float) -> str:
    """For a bare number: that it is read in ``default_unit``, and ``text`` in ``meant_unit``
    (``meant``, in ``default_unit``) as the likely intent; nothing if a unit was typed."""
    if units.split_unit(text):
        return ""
    meant_text = f"{text.strip()}{meant_unit} ({meant:g} {default_unit})"
    return f"; a bare number is {default_unit}: did you mean {meant_text}?"


def _bias_slip(text: str, bias: float) -> str | None:
    """A bias under 0.1 mm is a unit slip: no bi-stable link is biased so little (zero and
    negatives pass: the library names the allowed range)."""
    if not 0.0 < bias < 1e-4:
        return None
    why = f"{_typed(text, 'mm')} is far below any bi-stable bias (the paper's robot uses 4 and 4.5 mm)"
    return why + _bare_hint(text, "mm", "m", bias * 1e6)


def _voltage_slip(text: str, volts: float) -> str | None:
    """A voltage above 100 kV is a unit slip: 25 times the paper's 4 kV, where a membrane tens of
    micrometres thick has long broken down."""
    if not volts > 1e5:
        return None
    why = f"{_typed(text, 'kV')} is far above any DEA voltage (the paper drives 4 kV)"
    return why + _bare_hint(text, "kV", "V", volts * 1e-6)


_bias = _quantity("m", "mm", _bias_slip)
"""argparse type: the shuttle bias, bare in mm (the paper's unit), returned in m."""
_kilovolts = _quantity("V", "kV", _voltage_slip)
"""argparse type: a voltage, bare in kV (the paper's unit), returned in V."""
_seconds = _quantity("s", "s")
"""argparse type: a time, bare in s, returned in s (``100ms`` too)."""
_hertz = _quantity("Hz", "Hz")
"""argparse type: a frequency, bare in Hz."""

BIAS_HELP = "shuttle bias h, a bare number in mm or with a unit (4.5mm, 0.0045m)"
FREQUENCY_HELP = "gait frequency, a bare number in Hz or with the unit (0.5Hz)"


def _cycles(text: str) -> int | str:
    """argparse type: a whole number of cycles, or ``auto``."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number of cycles or 'auto'") from None


def _output_folder(text: str) -> str:
    """argparse type: a folder to write files into, created if missing; checked before any work."""
    from bistable_robot.util.atomic import check_writable

    try:
        check_writable(text, "-o", folder=True, make_folders=True)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    return text


def _cmd_forces(args) -> int:
    from bistable_robot.studies.report import force_laws_report

    summary = force_laws_report(args.output)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        for line in summary["lines"]:
            print(line)
        print(f"figure: {summary['figure']}\nnumbers: {summary['csv']}")
    return 0


def _quasi_static_design(args, **given):
    """The design of ``mechanism`` and ``bidea``: ``--design`` (default the calibrated design) with
    ``--set`` and the ``given`` flags' fields (:func:`_with_flags`) applied."""
    from bistable_robot.model.design import calibrated_design

    return (_design(args) or calibrated_design()).replace(_with_flags(args, given))


def _cmd_mechanism(args) -> int:
    from bistable_robot.physics.mechanism import MechanismLookup, MechanismParams, equilibria

    if args.nominal and (args.design or args.set):
        raise ValueError("--nominal is the paper's nominal links, --design and --set your own: give one")
    inextensible = False if args.inextensible else None  # the flag sets axial_stretch false
    design = _quasi_static_design(args, bias_m=args.bias_m, axial_stretch=inextensible)
    params = MechanismParams(bias_m=design.mechanism.bias_m) if args.nominal else design.mechanism
    axial_stretch = design.assembly.axial_stretch
    found = equilibria(params, axial_stretch=axial_stretch)
    lookup = MechanismLookup.build(params, axial_stretch=axial_stretch)
    record = {
        "params": params.__dict__,
        "axial_stretch": axial_stretch,
        **found,
        "lookup_range_m": lookup.displacement_range,
        "lookup_max_interpolation_error_n": lookup.max_interpolation_error_n,
    }
    print(json.dumps(record, indent=2, default=float))
    return 0


def _cmd_bidea(args) -> int:
    """The numbers of :func:`bistable_robot.studies.report.bidea_prediction`, for any design."""
    from bistable_robot.physics import bidea, dea

    design = _quasi_static_design(args, bias_m=args.bias_m, bonded_state=args.bonded_state)
    actuator, volts = design.bidea(), args.voltage
    stroke = bidea.step_stroke(actuator, volts)
    force, where = bidea.max_output_force(actuator, volts)
    record = {
        "bias_m": design.mechanism.bias_m,
        "voltage_v": volts,
        "bonded_state": actuator.bonded_state,
        "link_width_m": actuator.mechanism.link_width_m,
        "effective_link_width_m": actuator.mechanism.effective_link_width_m,
        "stroke_m": stroke,
        "max_output_force_n": force,
        "max_output_force_at_m": where,
        "voltage_off_rest_m": bidea.settle(actuator, stroke, 0.0, 0.0),
        "snap_through_voltage_v": bidea.snap_through_voltage(actuator),
        "idea_stroke_m": dea.step_displacement(volts, material=actuator.material, geometry=design.actuator),
    }
    print(json.dumps(record, indent=2))
    return 0


DESIGN_NAMES = (*RobotDesign.paths(), *(path.rsplit(".", 1)[1] for path in RobotDesign.paths()))
"""The names ``--set`` takes for a design field: its dotted path or its leaf name."""
RUN_NAMES = (*DESIGN_NAMES, *SETTING_NAMES, *GAIT_NAMES)
"""The names a run's ``--set`` and ``--param`` take: design fields, settings, gait fields."""
SECONDS_SETTINGS = ("timestep", "coarse_timestep")
"""The settings in s whose names do not end in ``_s``."""


def _check_name(flag: str, key: str, names) -> None:
    """A ``flag`` key that is none of ``names`` is bad input, named in one short line with the
    five closest (a dotted key among the dotted paths, a plain one among the plain names)."""
    if key not in names:
        raise unknown_name_error(flag, key, names)


def _value(key: str, text: str):
    """``key``'s value from ``text``: a bool, a float or a name (as
    :func:`~bistable_robot.studies.sweep_store.parse_value` reads them, SI), or a number with a unit of
    the quantity ``key`` names by its suffix (``link_width_m=0.6mm``, ``timestep=0.1ms``)."""
    if units.split_unit(text) is None:
        return parse_value(text)
    unit = "s" if key in SECONDS_SETTINGS else units.suffix_unit(key)
    if unit is None and key not in RUN_NAMES:  # a misspelt name: the check of the names says so
        return text
    if unit is None:
        raise argparse.ArgumentTypeError(f"{key}={text}: {key} takes a bare number, without a unit")
    try:
        return units.quantity(text, unit)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{key}={text}: {key} is in {unit} (its name says so); write a bare number in {unit} or "
            f"one with {units.SPELLINGS[unit]}"
        ) from None


def _override(text: str) -> tuple[str, object]:
    """argparse type: ``key=value`` for one override (:func:`_value`; the name is checked by
    :func:`_overrides`)."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"{text!r} is not of the form key=value")
    return key, _value(key, value)


OVERRIDE_HELP = (
    "a design field (a dotted path such as mechanism.link_width_m, or a unique leaf name such as "
    "bias_m: `bistable-robot design` lists them), a numerical setting (timestep, integrator, cone, "
    "impratio, noslip_iterations, lookup_points, lookup_interpolation, fidelity, callback, coarse_timestep, "
    "fine_window_s) or a gait field (actuator_voltage_v, pad_voltage_v, phase_split, reverse, "
    "actuator_delay_s); a value in SI units, or with the unit its name ends in (link_width_m=0.6mm, "
    "timestep=0.1ms)"
)


DESIGN_SET_HELP = (
    "a design field and its value, repeatable (a dotted path or a unique leaf name; SI units, or with "
    "the unit its name ends in: link_width_m=0.6mm)"
)


def _add_design_arguments(
    parser: argparse.ArgumentParser, *, set_help: str | None = None, design_only: bool = False
) -> None:
    """``--design FILE.toml`` and the repeatable ``--set KEY=VALUE``, as every run command has;
    ``design_only``: ``--set`` takes design fields alone (:data:`DESIGN_NAMES`)."""
    parser.add_argument(
        "--design",
        metavar="FILE.toml",
        help="the robot's design (`bistable-robot design -o FILE.toml` writes one); default the "
        "calibrated design",
    )
    parser.add_argument(
        "--set",
        type=_override,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help=set_help or (DESIGN_SET_HELP if design_only else f"an override, repeatable: {OVERRIDE_HELP}"),
    )
    parser.set_defaults(set_names=DESIGN_NAMES if design_only else RUN_NAMES)


def _design(args):
    """The design of ``--design`` (None: the calibrated design)."""
    if getattr(args, "design", None) is None:
        return None
    from bistable_robot.model.design import load_design

    return load_design(args.design)


def _overrides(args) -> dict:
    """``--set`` as a dict; a key that is none of the command's names, or is given twice, is bad input."""
    overrides: dict = {}
    for key, value in args.set:
        _check_name("--set", key, args.set_names)
        if key in overrides:
            raise ValueError(f"--set {key} is given twice ({overrides[key]!r} and {value!r})")
        overrides[key] = value
    return overrides


def _run_design(args):
    """``--design`` with ``--set`` applied: design fields only (None: the calibrated design)."""
    changes = _overrides(args)
    if not changes:
        return _design(args)
    from bistable_robot.model.design import calibrated_design

    return (_design(args) or calibrated_design()).replace(changes)


def _cmd_design(args) -> int:
    from bistable_robot.model.design import calibrated_design
    from bistable_robot.util.atomic import atomic_write, check_writable

    if args.output:
        check_writable(args.output, "-o")
    text = (_run_design(args) or calibrated_design()).to_toml()
    if args.output:
        atomic_write(args.output, text)
    if args.show or not args.output:
        print(text, end="")
    return 0


def _add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of a gait run that ``crawl`` and ``render`` share (:func:`_run_overrides`)."""
    parser.add_argument("--reverse", action="store_true", help="the reverse gait (walks backward)")
    _add_bias_argument(parser)
    parser.add_argument(
        "--timestep",
        type=_seconds,
        metavar="SECONDS",
        help="physics timestep, a bare number in s or with a unit (0.1ms) (default the scene's)",
    )
    _add_step_arguments(parser)
    parser.add_argument("--integrator", help="MuJoCo integrator: euler, implicit, implicitfast, rk4")
    parser.add_argument(
        "--fast",
        action="store_true",
        help="the reduced model for speed sweeps (fidelity=axis: the frame confined to its crawl axis); "
        "its error and cost are in docs/accuracy.md",
    )
    parser.add_argument("--callback", choices=("python", "compiled"), help=CALLBACK_HELP)


def _add_step_arguments(parser: argparse.ArgumentParser) -> None:
    """``--coarse-timestep`` and ``--fine-window``: the step a gait run takes away from its edges."""
    parser.add_argument(
        "--coarse-timestep",
        dest="coarse_timestep",
        type=_seconds,
        metavar="SECONDS",
        help="the step taken away from the gait's edges, in s or with a unit (0.5ms), a whole multiple of "
        f"the timestep; 0: every step at the timestep (default {COARSE_TIMESTEP_S * 1e3:g} ms on the crawl "
        "scenes at their own timestep, else 0)",
    )
    parser.add_argument(
        "--fine-window",
        dest="fine_window_s",
        type=_seconds,
        metavar="SECONDS",
        help="how long the timestep is kept after each change of a commanded voltage, in s or with a unit "
        f"(350ms) (default {FINE_WINDOW_S:g} s, or {FINE_WINDOW_RELEASE_TIMES:g} pad release times where "
        "longer)",
    )


def _add_bias_argument(parser: argparse.ArgumentParser) -> None:
    """``--bias MM``: the design's ``bias_m``, which ``--set bias_m=`` sets too (one or the other)."""
    parser.add_argument(
        "--bias",
        dest="bias_m",
        type=_bias,
        metavar="MM",
        help=f"{BIAS_HELP} (default the design's, 4 mm in the calibrated one; not with --set bias_m=)",
    )


STEP_FLAGS = {"coarse_timestep": "--coarse-timestep", "fine_window_s": "--fine-window"}
"""The settings of :func:`_add_step_arguments`, as overrides, and their flags."""
STEP_KEYS = tuple(STEP_FLAGS)


def _step_overrides(args) -> dict:
    """``--coarse-timestep`` and ``--fine-window`` as overrides, where given."""
    return {key: getattr(args, key) for key in STEP_KEYS if getattr(args, key, None) is not None}


CALLBACK_HELP = (
    "how the actuator law runs each step: the Python callback (default, the reference) or its "
    "compiled twin (the same numbers bit for bit, faster; needs a C compiler once, else a warning "
    "and the Python callback)"
)


def _add_callback_for_workers(parser: argparse.ArgumentParser) -> None:
    """``--callback`` for commands whose runs happen in worker processes (:func:`_callback_for_workers`)."""
    parser.add_argument(
        "--callback",
        choices=("python", "compiled"),
        help="how the actuator law runs each step: the compiled law (default here: the same numbers as "
        "the Python callback bit for bit, faster; without a C compiler a warning and the Python "
        "callback) or the Python callback, the reference; sets BISTABLE_ROBOT_CALLBACK, which the "
        "worker processes inherit",
    )


@contextlib.contextmanager
def _callback_for_workers(args):
    """While a study command runs, the callback of this process and the workers it starts
    (``BISTABLE_ROBOT_CALLBACK``, :data:`bistable_robot.model.scenes.CALLBACK_ENV`): ``--callback``,
    else the environment's, else the compiled law (:func:`bistable_robot.model.scenes.study_callback`).
    The numbers are the same either way, so the rows' keys need not change. The environment is
    as it was afterwards (``main`` may be called in a process that goes on)."""
    from bistable_robot.model.scenes import CALLBACK_ENV, study_callback

    before = os.environ.get(CALLBACK_ENV)
    os.environ[CALLBACK_ENV] = study_callback(getattr(args, "callback", None))
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(CALLBACK_ENV, None)
        else:
            os.environ[CALLBACK_ENV] = before


FLAGS = {
    "bias_m": "--bias",
    "bonded_state": "--bonded-state",
    "axial_stretch": "--inextensible",
    "timestep": "--timestep",
    "integrator": "--integrator",
    "callback": "--callback",
    "reverse": "--reverse",
    "fidelity": "--fast",
    **STEP_FLAGS,
}
"""The flags that stand for an override, by the override they set."""


def _with_flags(args, given: dict) -> dict:
    """``--set`` and the ``given`` flags' overrides (``{key: value}``, None where not given). A flag
    whose override ``--set`` names too (``--bias`` and ``--set bias_m=``) is bad input: neither
    silently wins."""
    overrides = _overrides(args)
    named = {_one_name(key): key for key in overrides}
    for key, value in given.items():
        if value is None:
            continue
        if _one_name(key) in named:
            raise ValueError(f"{FLAGS[key]} and --set {named[_one_name(key)]} both set {key}: give one")
        overrides[key] = value
    return overrides


def _one_name(key: str) -> str:
    """An override's one name: a design field's dotted path (bias_m is mechanism.bias_m), else ``key``."""
    return RobotDesign.resolve(key) if key in DESIGN_NAMES else key


def _run_overrides(args) -> dict:
    """``--set`` and the options of :func:`_add_run_arguments` as simulator overrides."""
    given = {key: getattr(args, key, None) for key in ("bias_m", "timestep", "integrator", "callback")}
    given |= {"reverse": args.reverse or None, "fidelity": "axis" if args.fast else None}
    return _with_flags(args, given | _step_overrides(args))


def _cmd_crawl(args) -> int:
    from bistable_robot.show.trajectory import check_trajectory_path, write_trajectory
    from bistable_robot.sim.simulator import simulate

    if args.trajectory is not None:  # a wrong ending or an unwritable folder: before any work
        check_trajectory_path(args.trajectory)
    progress = not args.no_progress and sys.stderr.isatty()
    try:
        run = simulate(
            args.scenario,
            frequency=args.frequency,
            cycles=args.cycles,
            progress=progress,
            design=_design(args),
            **_run_overrides(args),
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


def _cmd_plot(args) -> int:
    # A trajectory or a sweep CSV, by its header; anything else is one line naming it (exit 2).
    print(f"wrote {plot_file(args.file, args.output)}")
    return 0


def _cmd_view(args) -> int:
    from bistable_robot.show.viewer import view_gait
    from bistable_robot.util.errors import NoDisplayError

    try:
        result = view_gait(
            args.scenario,
            frequency=args.frequency,
            design=_design(args),
            seconds=args.seconds,
            **_run_overrides(args),
        )
    except NoDisplayError as error:  # this machine cannot open a window: nothing was run
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if result["fell"]:
        print(f"error: t={result['time_s']:.6g} s: {result['fell_reason']}", file=sys.stderr)
        return EXIT_FAILED
    print(f"viewer closed at t={result['time_s']:.6g} s simulated")
    return 0


def _cmd_validate(args) -> int:
    with _callback_for_workers(args):
        return _validate(args)


def _validate(args) -> int:
    from concurrent.futures import ProcessPoolExecutor

    from tqdm import tqdm

    from bistable_robot.studies import validation
    from bistable_robot.studies.sweep import ignore_sigint, stop_executor
    from bistable_robot.util.atomic import check_writable

    ids = validation.check_ids(args.ids.split(",") if args.ids else None)
    if args.json and args.json != "-":
        check_writable(args.json, "--json")
    if args.cross_validate and args.intervals:
        raise ValueError("--cross-validate and --intervals are two runs; give one at a time")
    if (args.cross_validate or args.intervals) and _step_overrides(args):
        given = ", ".join(STEP_FLAGS[k] for k in _step_overrides(args))
        raise ValueError(
            f"{given} set the table's crawls; --cross-validate and --intervals run their cases at the "
            "default steps (their stored cases are keyed by the code, not by settings)"
        )
    if args.cross_validate:
        return _cross_validate(args, ids)
    if args.intervals:
        return _intervals(args)
    design = _run_design(args)
    pool = ProcessPoolExecutor(max_workers=args.workers, initializer=ignore_sigint)
    try:
        with tqdm(desc="runs", file=sys.stderr, disable=None) as bar:  # None: on a terminal only

            def progress(done, total):
                bar.total = total
                bar.update(done - bar.n)

            table = validation.validate(
                ids, executor=pool, progress=progress, design=design, settings=_step_overrides(args)
            )
    except BaseException:
        stop_executor(pool)  # Ctrl-C or a failed run: no queued run goes on, no worker is left
        raise
    pool.shutdown()
    _emit(args, validation.format_table(table), table)
    failed = [r["id"] for r in table if not r["passed"]]
    if not failed:
        return 0
    print(f"{len(failed)} of {len(table)} validation rows failed: {', '.join(failed)}", file=sys.stderr)
    return 0 if args.allow_failures else EXIT_FAILED


def _priors_base(args):
    """The base design of refits: RobotDesign() under --design and --set (the priors)."""
    from bistable_robot.model.design import RobotDesign, load_design

    base = load_design(args.design, base=RobotDesign()) if args.design else RobotDesign()
    return base.replace(_overrides(args)) if args.set else base


def _run_folds(cases_to_run, store: str, workers, what: str) -> dict:
    """Run ``cases_to_run`` on a process pool (cases.run_cases), resuming from ``store``."""
    from tqdm import tqdm

    from bistable_robot.studies.cases import CaseStore, run_cases
    from bistable_robot.studies.sweep import default_executor, stop_executor

    store = CaseStore(store)
    pool = default_executor(workers)
    try:
        with tqdm(desc=what, file=sys.stderr, disable=None) as bar:  # None: on a terminal only

            def progress(done, total):
                bar.total = total
                bar.update(done - bar.n)

            records = run_cases(cases_to_run, pool, store, progress)
    except BaseException:
        stop_executor(pool)  # Ctrl-C or a bug: no queued run goes on, no worker is left
        raise
    pool.shutdown()
    return records


def _emit(args, text: str, record) -> None:
    """``text`` to stdout, ``record`` (JSON-ready) to ``--json``; with ``--json -`` stdout carries
    the JSON alone and ``text`` goes to stderr."""
    from bistable_robot.util.atomic import atomic_write

    print(text, file=sys.stderr if args.json == "-" else sys.stdout)
    if args.json == "-":
        print(json.dumps(record, indent=2))
    elif args.json:
        atomic_write(args.json, json.dumps(record, indent=2) + "\n")


def _intervals(args) -> int:
    from bistable_robot.studies import intervals
    from bistable_robot.util.atomic import check_writable

    n = args.intervals
    if n < 2 or n & (n - 1):
        raise ValueError(
            f"--intervals {n}: allowed: a power of 2 >= 2 (the Sobol' sample's balance), e.g. 32"
        )
    check_writable(args.samples, "--samples")
    base = _priors_base(args)
    samples = intervals.sample_cases(n, args.seed, base=base)
    ends = intervals.oat_cases(base=base)
    records = _run_folds([*samples, *ends], args.samples, args.workers, "samples")
    sampled = {c.name: records[c.name] for c in samples}
    counts, table = intervals.sample_counts(sampled), intervals.interval_table(sampled)
    trends, ranking = (
        intervals.trend_counts(sampled),
        intervals.tornado({c.name: records[c.name] for c in ends}),
    )
    bands = intervals.speed_bands(sampled)
    record = {
        "rows": table,
        "counts": counts,
        "trends": trends,
        "tornado": ranking,
        "speed_bands_mm_s": {s: {repr(f): b for f, b in by.items()} for s, by in bands.items()},
        "samples_file": args.samples,
        "seed": args.seed,
    }
    _emit(args, intervals.format_intervals(table, counts, trends, ranking), record)
    failed = [name for name, rec in records.items() if "error" in rec and not rec["error"].startswith("fit:")]
    if failed:
        print(f"{len(failed)} cases failed in a run: {', '.join(failed)}", file=sys.stderr)
        return EXIT_FAILED
    return 0


def _cross_validate(args, ids: list[str]) -> int:
    from bistable_robot.studies import cross_validation
    from bistable_robot.util.atomic import check_writable

    if args.ids:
        trends = [i for i in ids if i not in cross_validation.FOLD_IDS]
        if trends:
            raise ValueError(
                f"--ids {','.join(trends)}: --cross-validate holds out numbers; allowed: "
                f"{','.join(cross_validation.FOLD_IDS)}"
            )
    else:
        ids = list(cross_validation.FOLD_IDS)
    check_writable(args.folds, "--folds")
    folds = cross_validation.fold_cases(ids=ids, base=_priors_base(args))
    table = cross_validation.fold_table(_run_folds(folds, args.folds, args.workers, "folds"), ids)
    record = {"rows": table, "summary": cross_validation.error_summary(table), "folds_file": args.folds}
    _emit(args, cross_validation.format_fold_table(table), record)
    failed = [r["id"] for r in table if r["loo"] is None]
    if failed:
        print(f"{len(failed)} of {len(table)} folds failed: {', '.join(failed)}", file=sys.stderr)
        return EXIT_FAILED
    return 0


# --- render ---------------------------------------------------------------------------------


def _even_pixels(text: str) -> int:
    """argparse type: an integer number of pixels (range checked by
    :func:`~bistable_robot.show.render.render_video`)."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer number of pixels") from None


def _cmd_render(args) -> int:
    from bistable_robot.show.render import render_video
    from bistable_robot.util.atomic import check_writable

    check_writable(args.output, "-o", make_folders=True)
    # render_video checks its inputs, then chooses the GL backend before importing mujoco.
    result = render_video(
        args.scenario,
        frequency=args.frequency,
        seconds=args.seconds,
        output=args.output,
        width=args.width,
        height=args.height,
        fps=args.fps,
        camera=args.camera,
        plain=args.plain,
        panel=args.panel,
        progress=not args.no_progress,
        design=_design(args),
        **_run_overrides(args),
    )
    print(
        f"{result['frames']} frames {result['video_width']}x{result['video_height']} "
        f"at {result['fps']:g} fps, "
        f"rendered at {result['rendering_fps']:.1f} frames/s ({result['backend']}, camera "
        f"{result['camera']}): {result['output']}"
    )
    return 0


def add_render_command(subparsers) -> argparse.ArgumentParser:
    """Add the ``render`` subcommand (:func:`bistable_robot.show.render.render_video`) to
    ``subparsers`` (of :func:`build_parser`).

    The handler is set as both ``run`` (what :func:`main` calls) and ``func``; it returns 0, and
    bad input raises ValueError (one line and exit 2 in :func:`main`).
    """
    render = subparsers.add_parser(
        "render",
        help="render an MP4 video of a gait run (headless)",
        description="Run the crawling gait in a scenario and write an MP4 of it: the links bent as solved, "
        "the membrane's sectors (I and II) coloured by their voltage, the pads by adhesion level, a "
        "millimetre ruler with the front edge's trail, a colour key, and the time, distance, voltages and "
        "pad states as text. --panel adds time traces under the picture. Picks OSMesa or EGL when there "
        "is no display.",
    )
    render.add_argument("--scenario", required=True, choices=sorted(SCENARIOS), help="scene to run")
    render.add_argument("--frequency", type=_hertz, required=True, metavar="HZ", help=FREQUENCY_HELP)
    render.add_argument(
        "--seconds",
        type=_seconds,
        required=True,
        metavar="SECONDS",
        help="simulated duration in s or with a unit (500ms)",
    )
    render.add_argument(
        "-o", "--output", required=True, help="output file, ending in .mp4 (missing folders are created)"
    )
    render.add_argument(
        "--width",
        type=_even_pixels,
        default=640,
        help="width of the 3-D view and the video in px, even (default 640)",
    )
    render.add_argument(
        "--height",
        type=_even_pixels,
        default=480,
        help="height of the 3-D view in px, even (default 480); --panel adds half of it below "
        "(480 -> a 720 px high video)",
    )
    render.add_argument("--fps", type=float, default=30.0, help="frames per simulated second (default 30)")
    render.add_argument(
        "--camera",
        default=None,
        help="top (orthographic, square-on to the floor, or to the wall in the vertical scenes: the frame "
        "a rectangle, to scale; the default but in gap-acrylic), fixed (oblique; the default in "
        "gap-acrylic, whose ceiling over the robot a top view cannot show), both framing the start and the "
        "expected travel and never moving; follow (oblique, keeps the robot centred); or a camera of the "
        "scene by name (track, side; gap_side in gap-acrylic)",
    )
    render.add_argument(
        "--plain", action="store_true", help="no shadows or reflections (several times faster headless)"
    )
    render.add_argument(
        "--panel",
        action="store_true",
        help="add time traces under the picture: shuttle displacement, frame position and the pad levels",
    )
    render.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_run_arguments(render)
    _add_design_arguments(render)
    render.set_defaults(run=_cmd_render, func=_cmd_render, interrupted="interrupted; no video written")
    return render


# --- sweep ----------------------------------------------------------------------------------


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


def _cmd_sweep(args) -> int:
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


def add_sweep_command(subparsers) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand (:func:`bistable_robot.studies.sweep.sweep`) to ``subparsers`` (of
    :func:`build_parser`).

    The handler is set as both ``run`` (what :func:`main` calls) and ``func``; it returns 0, or
    :data:`EXIT_FAILED` (3) after writing everything if a point failed
    (:func:`~bistable_robot.studies.sweep_store.is_failed`) and ``--allow-failures`` is not given; bad
    input raises ValueError (one line and exit 2 in :func:`main`). ``-o``'s folder must exist.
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
    command.set_defaults(
        run=_cmd_sweep, func=_cmd_sweep, interrupted="interrupted; rerun the same command to resume"
    )
    return command


# --- calibrate ------------------------------------------------------------------------------


def _cmd_calibrate(args) -> int:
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


# --- the parser -----------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the console script (exposed for tests and docs)."""
    parser = _Parser(
        prog="bistable-robot",
        description="Simulator of the bi-stable thin soft crawling robot "
        "(DEA + bi-stable mechanism + EA pads).",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    forces = sub.add_parser(
        "forces",
        help="plot the three force laws and print their key numbers",
        description="Mechanism force F_M (h = 4 and 4.5 mm), Bi-DEA/I-DEA force at 4 kV and the pad capacity "
        "against voltage; writes a PNG and the CSV of its numbers.",
    )
    forces.add_argument(
        "-o",
        "--output",
        type=_output_folder,
        default="out/forces",
        help="output folder, created if missing (default: out/forces)",
    )
    forces.add_argument("--json", action="store_true", help="print the summary as JSON")
    forces.set_defaults(run=_cmd_forces)

    mechanism = sub.add_parser(
        "mechanism",
        help="equilibria and force peaks of the bi-stable mechanism",
        description="Stable and unstable states, force peaks and zero crossings of F_M for one shuttle bias, "
        "of the calibrated design or your own (--design, --set).",
    )
    _add_bias_argument(mechanism)
    mechanism.add_argument(
        "--nominal",
        action="store_true",
        help="nominal 0.6 mm PETG links instead of the calibrated width (not with --design or --set)",
    )
    mechanism.add_argument(
        "--inextensible",
        action="store_true",
        help="inextensible links (the paper's model) instead of links with axial stiffness (the "
        "simulator's; the design's assembly.axial_stretch, which --set axial_stretch=false sets too)",
    )
    _add_design_arguments(mechanism, design_only=True)
    mechanism.set_defaults(run=_cmd_mechanism)

    bidea = sub.add_parser(
        "bidea",
        help="quasi-static Bi-DEA stroke and maximum force at one voltage",
        description="Step displacement of the Bi-DEA and of the I-DEA, and the maximum output force, "
        "at a voltage, of the calibrated design or your own (--design, --set).",
    )
    _add_bias_argument(bidea)
    bidea.add_argument(
        "--voltage",
        type=_kilovolts,
        default=4e3,
        metavar="KV",
        help="Sector II step voltage, a bare number in kV or with a unit (4kV, 4000V) (default 4 kV)",
    )
    bidea.add_argument(
        "--bonded-state",
        choices=("a1", "a5"),
        help="mechanism state in which the membrane was bonded (default the design's, a5 as the paper; "
        "--set bonded_state= sets it too)",
    )
    _add_design_arguments(bidea, design_only=True)
    bidea.set_defaults(run=_cmd_bidea)

    crawl = sub.add_parser(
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
    crawl.set_defaults(run=_cmd_crawl)

    plot = sub.add_parser(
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
    plot.set_defaults(run=_cmd_plot)

    view = sub.add_parser(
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
    view.set_defaults(run=_cmd_view)

    validate = sub.add_parser(
        "validate",
        help="the validation table: every quantitative claim of the paper against the simulator",
        description="Runs the benches and scenes behind each claim (a few minutes on 2 cores) and prints "
        "one row per claim: paper, simulated, kind (calibration / prediction / trend / construction / "
        "demonstration), error, passed; a last line counts each kind apart.",
    )
    validate.add_argument("--json", metavar="FILE", help="also write the rows as a JSON list (- for stdout)")
    validate.add_argument("--ids", help="comma-separated row ids to compute (default: all)")
    validate.add_argument("--workers", type=int, default=None, help="processes (default: one per core)")
    _add_step_arguments(validate)
    _add_callback_for_workers(validate)
    validate.add_argument(
        "--allow-failures", action="store_true", help="exit 0 even if rows failed (default: exit 3)"
    )
    validate.add_argument(
        "--cross-validate",
        action="store_true",
        help="leave-one-out instead: each numeric row predicted from a fit to the other data (the fits "
        "start from the priors, RobotDesign() under --design/--set); exits 3 if a fold failed",
    )
    validate.add_argument(
        "--folds",
        default="cross_validation.jsonl",
        metavar="FILE.jsonl",
        help="with --cross-validate: each finished fold is appended here, and a rerun skips the folds "
        "already in it with the same inputs (default cross_validation.jsonl)",
    )
    validate.add_argument(
        "--intervals",
        type=int,
        metavar="N",
        help="prediction intervals instead: N (a power of 2, e.g. 32) Sobol' samples of the unpinned "
        "priors, each calibrated to the paper's data, give [low, high] per prediction row; each prior at "
        "either end of its range (calibrated too) ranks what moves each most; exits 3 if a run failed",
    )
    validate.add_argument(
        "--seed", type=int, default=0, help="with --intervals: the sample's seed (default 0)"
    )
    validate.add_argument(
        "--samples",
        default="intervals.jsonl",
        metavar="FILE.jsonl",
        help="with --intervals: each finished sample is appended here and reused by a rerun with the "
        "same inputs (default intervals.jsonl)",
    )
    _add_design_arguments(validate, design_only=True)
    validate.set_defaults(run=_cmd_validate)

    design = sub.add_parser(
        "design",
        help="print or write the whole robot design as TOML",
        description="Every physical parameter of the robot and its scenes, SI units, as TOML: the "
        "calibrated design, or --design FILE.toml, with --set changes. Read back by --design on "
        "crawl, sweep, render and calibrate (a file read back gives a bit-identical run).",
    )
    design.add_argument("--show", action="store_true", help="print the TOML (the default without -o)")
    design.add_argument("-o", "--output", metavar="FILE.toml", help="write the TOML to this file")
    _add_design_arguments(design, design_only=True)
    design.set_defaults(run=_cmd_design)

    calibrate = sub.add_parser(
        "calibrate",
        help="fit the design to your own bench measurements (a CSV) and write the fitted design",
        description="Fits what the bench rows identify (electrode width, network-A modulus, pad EA force "
        "and friction, link width; see docs/calibration.md) and leaves every other field at the base "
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
    calibrate.set_defaults(run=_cmd_calibrate)

    add_render_command(sub)
    add_sweep_command(sub)
    return parser


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as one line on stderr, ``warning: <message>``, without the source line."""
    print(f"warning: {message}", file=sys.stderr if file is None else file)


def main(argv: list[str] | None = None) -> int:
    """Run the console script; returns the process exit code.

    The one place that turns errors into one line and an exit code; a command cleans up after
    itself (its workers, its partial files) in its own ``finally`` and may set the text
    printed on Ctrl-C as the ``interrupted`` default of its parser.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.run not in (_cmd_render, _cmd_view):
        gl_backend.will_not_render()  # import mujoco then skips PyOpenGL: 0.3 s of start-up
    warnings.showwarning = _one_line_warning
    try:
        return args.run(args)
    except KeyboardInterrupt:
        print(getattr(args, "interrupted", "interrupted"), file=sys.stderr)
        return EXIT_INTERRUPTED
    except (NoEquilibriumError, SimulationError) as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_FAILED
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as error:  # an output path that cannot be written: bad input too
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
