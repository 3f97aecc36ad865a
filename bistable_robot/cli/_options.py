"""What several commands share: the exit codes, the options that change a run, and their reading.

- ``--design FILE.toml`` and the repeatable ``--set KEY=VALUE`` (:func:`_add_design_arguments`):
  the names ``--set`` takes (:data:`DESIGN_NAMES`, :data:`RUN_NAMES`, :func:`_check_name`), a
  value as SI or with the unit its name ends in (:func:`_value`), the design they give
  (:func:`_design`, :func:`_run_design`);
- a gait run's options, shared by ``crawl``, ``view`` and ``render`` (:func:`_add_run_arguments`,
  :func:`_run_overrides`), ``--bias`` (:func:`_add_bias_argument`), the step options
  ``--coarse-timestep`` and ``--fine-window`` (:func:`_add_step_arguments`,
  :func:`_step_overrides`);
- ``--callback`` of the commands whose runs happen in worker processes
  (:func:`_add_callback_for_workers`, :func:`_callback_for_workers`);
- a flag that stands for an override and ``--set`` naming it too: bad input (:func:`_with_flags`).
"""

from __future__ import annotations

import argparse
import contextlib
import os

from bistable_robot.cli._types import BIAS_HELP, _bias, _seconds
from bistable_robot.model.design import RobotDesign
from bistable_robot.model.scenes import (
    COARSE_TIMESTEP_S,
    FINE_WINDOW_RELEASE_TIMES,
    FINE_WINDOW_S,
    GAIT_NAMES,
    SETTING_NAMES,
)
from bistable_robot.studies.sweep_store import parse_value
from bistable_robot.util import units
from bistable_robot.util.checks import unknown_name_error

# The exit codes of the commands (bistable_robot.cli's docstring says which is which).
EXIT_BAD_INPUT = 2
EXIT_FAILED = 3
EXIT_INTERRUPTED = 130
"""128 + SIGINT, what a shell reports for a command stopped by Ctrl-C."""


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


def _run_inputs(args):
    """A gait command's run inputs, built and checked once here from its flags, ``--design``
    and ``--set`` (:func:`~bistable_robot.model.scenes.run_inputs`); the run takes them as they are."""
    from bistable_robot.model.scenes import run_inputs

    return run_inputs(
        args.scenario, frequency=args.frequency, design=_design(args), overrides=_run_overrides(args)
    )


def _run_overrides(args) -> dict:
    """``--set`` and the options of :func:`_add_run_arguments` as simulator overrides."""
    given = {key: getattr(args, key, None) for key in ("bias_m", "timestep", "integrator", "callback")}
    given |= {"reverse": args.reverse or None, "fidelity": "axis" if args.fast else None}
    return _with_flags(args, given | _step_overrides(args))
