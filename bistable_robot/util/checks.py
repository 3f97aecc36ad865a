"""Input checks shared by the parameter dataclasses and the public functions.

Every check raises ``ValueError`` whose message names the parameter, the value it got
and what is allowed, so that a user (or the CLI, which prints the message alone) can
fix the input without reading a traceback.
"""

from __future__ import annotations

import difflib
import math

import numpy as np


def require_bool(name: str, value) -> bool:
    """Return ``value`` if it is a bool (Python's or numpy's), else raise: a switch is never
    read from a number or a word ("yes", 2)."""
    if isinstance(value, bool | np.bool_):
        return bool(value)
    raise ValueError(f"{name}={value!r} must be true or false")


def require_finite(name: str, value: float) -> float:
    """Return ``value`` as a float if it is a finite real number, else raise. A bool is not a
    number here (``True`` would silently read as 1)."""
    if isinstance(value, bool | np.bool_):
        raise ValueError(f"{name}={value!r} is a bool; a finite real number is required")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} is not a number; a finite real number is required") from None
    if not math.isfinite(number):
        raise ValueError(f"{name}={value!r} is not finite; a finite real number is required")
    return number


def require_positive(name: str, value: float) -> float:
    """Return ``value`` if it is finite and > 0, else raise."""
    number = require_finite(name, value)
    if number <= 0.0:
        raise ValueError(f"{name}={value!r} must be > 0")
    return number


def require_non_negative(name: str, value: float) -> float:
    """Return ``value`` if it is finite and >= 0, else raise."""
    number = require_finite(name, value)
    if number < 0.0:
        raise ValueError(f"{name}={value!r} must be >= 0")
    return number


def require_in_range(
    name: str,
    value: float,
    low: float,
    high: float,
    *,
    low_inclusive: bool = True,
    high_inclusive: bool = True,
) -> float:
    """Return ``value`` if it is finite and inside the interval, else raise.

    The interval is ``[low, high]`` with each end open or closed as asked; the error
    message prints it in that notation.
    """
    left = "[" if low_inclusive else "("
    right = "]" if high_inclusive else ")"
    allowed = f"the allowed range {left}{low:g}, {high:g}{right}"
    try:
        number = require_finite(name, value)
    except ValueError as error:
        raise ValueError(f"{error}, in {allowed}") from None

    def inside(x: float) -> bool:
        return (x >= low if low_inclusive else x > low) and (x <= high if high_inclusive else x < high)

    if not inside(number):
        raise ValueError(f"{name}={value!r} is outside {allowed}{_unit_slip(name, number, inside)}")
    return number


_UNIT_SLIPS = (
    ("_v_per_m", 1e6, "MV/m"),  # before "_m"
    ("_m_s", 1e-3, "mm/s"),  # before "_s"
    ("_m", 1e-3, "mm"),
    ("_v", 1e3, "kV"),
    ("_s", 1e-3, "ms"),
    ("_kg", 1e-3, "g"),
    ("_a", 1e-6, "uA"),
    ("_f", 1e-9, "nF"),
    ("_pa", 1e3, "kPa"),
    ("_n", 1e-3, "mN"),
)
"""Suffix of an SI name, the factor from the unit people type by mistake, and that unit."""


def _unit_slip(name: str, number: float, inside) -> str:
    """``"; did you mean 4e-3 (4 mm)?"`` where the value fits once read in the usual unit."""
    for suffix, factor, unit in _UNIT_SLIPS:
        if name.endswith(suffix) and number != 0.0 and inside(number * factor):
            return f"; did you mean {number * factor:g} ({number:g} {unit})?"
    return ""


def require_finite_array(name: str, values) -> np.ndarray:
    """Return ``values`` as a float array if every element is finite, else raise."""
    array = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(array)):
        bad = array[~np.isfinite(array)].ravel()[0]
        raise ValueError(f"{name} contains {bad!r}; all elements must be finite real numbers")
    return array


def unknown_name_error(what: str, name: str, names) -> ValueError:
    """The ValueError for a ``name`` that is none of ``names``, in one short line: the closest,
    then the next four as leaf names (a dotted name is matched among the dotted ones, a plain
    one among the plain ones)."""
    pool = [n for n in names if ("." in n) == ("." in str(name))] or list(names)
    best, *others = difflib.get_close_matches(str(name), pool, n=5, cutoff=0)
    others = ", ".join(n.rsplit(".", 1)[-1] for n in others)
    return ValueError(f"{what} {name!r} is unknown (did you mean {best!r}?); also close: {others}")
