"""The argparse types of the console script's options, and their help texts.

Every flag that takes a physical quantity names its unit in its metavar and help (``--bias MM``,
``--voltage KV``, ``--frequency HZ``, ``--timestep SECONDS``): a bare number is in that unit, and a
unit suffix is taken too (:func:`_quantity`, :mod:`bistable_robot.util.units`); a value that parses
but is far outside anything physical (a bias under 0.1 mm, a voltage over 100 kV) is refused as the
unit slip it most likely is. Also: a whole number of cycles or ``auto`` (:func:`_cycles`) and an
output folder (:func:`_output_folder`). Each raises :class:`argparse.ArgumentTypeError`, which the
parser prints as one line (exit 2).
"""

from __future__ import annotations

import argparse

from bistable_robot.util import units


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
