"""The ``bistable-robot`` console script.

Every subcommand has ``--help``. Bad input prints one line (the ValueError's message, which
names the parameter, its value and what is allowed, or the OS error of an output path that
cannot be written) and exits 2; output paths are checked before any work. A problem with no
equilibrium or a diverging simulation prints one line and exits 3, as do ``sweep`` and
``validate`` after writing everything when a point or a row failed, and ``optimize`` when no
trial is feasible or a trial failed (unless ``--allow-failures``). Ctrl-C prints one line and
exits 130. No tracebacks.

Every flag that takes a physical quantity names its unit in its metavar and help (``--bias MM``,
``--voltage KV``, ``--frequency HZ``, ``--timestep SECONDS``): a bare number is in that unit, and
a unit suffix is taken too (``--bias 0.0045m``, ``--voltage 4000V``, ``--timestep 0.1ms``:
:mod:`bistable_robot.util.units`). ``--set`` and ``--param`` values are SI, as the fields' names say,
or carry the unit the name ends in (``--set link_width_m=0.6mm``).

This module builds the parser (:func:`build_parser`) and turns errors into one line and an exit
code (:func:`main`). The commands live in one module per group, each with ``add_parser(subparsers)``
(its subcommands, their arguments and handlers), added in the order ``--help`` lists them:

- :mod:`~bistable_robot.cli.devices`: ``forces``, ``mechanism``, ``bidea`` (quasi-static);
- :mod:`~bistable_robot.cli.runs`: ``crawl``, ``plot``, ``view`` (one gait run);
- :mod:`~bistable_robot.cli.validate`: ``validate`` (the paper's claims, cross-validation, intervals);
- :mod:`~bistable_robot.cli.designs`: ``design``, ``calibrate`` (a design as TOML);
- :mod:`~bistable_robot.cli.render`: ``render`` (a run to a video);
- :mod:`~bistable_robot.cli.sweep`: ``sweep`` (speed over frequency and parameters);
- :mod:`~bistable_robot.cli.optimize`: ``optimize`` (a design study under the physics' checks).

What they share: :mod:`~bistable_robot.cli._options` (the exit codes, ``--design`` and ``--set``, a
run's options, the step and callback options) and :mod:`~bistable_robot.cli._types` (the argparse
types of numbers with units). Heavy modules (mujoco, the simulator, the renderer) are imported
inside the handlers, so that ``bistable-robot --help`` starts fast.
"""

from __future__ import annotations

import argparse
import sys
import warnings

from bistable_robot.cli import designs, devices, optimize, render, runs, sweep, validate
from bistable_robot.cli._options import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERRUPTED
from bistable_robot.cli.render import add_parser as add_render_command
from bistable_robot.cli.sweep import _param_values as _param_values  # for tests/studies/test_sweep.py
from bistable_robot.cli.sweep import add_parser as add_sweep_command
from bistable_robot.util import gl_backend
from bistable_robot.util.errors import NoEquilibriumError, SimulationError

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "add_render_command",
    "add_sweep_command",
    "build_parser",
    "main",
]

COMMANDS = (devices, runs, validate, designs, render, sweep, optimize)
"""The modules of the commands, in the order ``--help`` lists their subcommands."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line and exit code 2."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the console script (exposed for tests and docs)."""
    parser = _Parser(
        prog="bistable-robot",
        description="Simulator of the bi-stable thin soft crawling robot "
        "(DEA + bi-stable mechanism + EA pads).",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(sub)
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
    renders = args.run in (render.run, runs.run_view) or (args.run is optimize.run and not args.no_video)
    if not renders:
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
