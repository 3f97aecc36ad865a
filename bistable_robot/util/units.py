"""Physical quantities as typed on a command line: a number with an optional unit.

``quantity("4", "m", "mm")`` is 0.004 (a bare number is in the default unit), and so are
``quantity("4mm", "m", "mm")``, ``"0.004m"`` and ``"4000 um"``; ``quantity("4kV", "V", "kV")``
is 4000.0. A unit is an SI symbol with an SI prefix or none. The decimal number is scaled
exactly, so ``0.6mm`` is the very float ``0.0006``: a value typed either way keys a stored
result (a sweep row, a cached table) alike. Pure Python: the CLI parses its arguments with it
before anything heavy is imported.
"""

from __future__ import annotations

import re
from decimal import Decimal, InvalidOperation

PREFIXES = {"G": 9, "M": 6, "k": 3, "": 0, "c": -2, "m": -3, "u": -6, "µ": -6, "n": -9}
"""The SI prefixes accepted before a unit symbol, as powers of ten (``u`` and ``µ``: micro)."""

SPELLINGS = {"m": "m, mm, um", "V": "V, kV", "s": "s, ms", "Hz": "Hz", "N": "N, mN", "Pa": "Pa, kPa, MPa"}
"""The spellings an error message suggests for each unit (any prefix of :data:`PREFIXES` works)."""

SUFFIX_UNITS = {"m": "m", "s": "s", "v": "V", "n": "N", "hz": "Hz", "pa": "Pa"}
"""The units that end a design field's name (``link_width_m``, ``pad_voltage_v``, ...)."""

_NUMBER_AND_SYMBOL = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\d\s]+)\s*")


def split_unit(text: str) -> tuple[str, str] | None:
    """``text`` as (number, unit symbol), e.g. ``"4.5 mm"`` as ("4.5", "mm"); None if it is not a
    number followed by a symbol (a bare number, a name such as ``rk4``)."""
    match = _NUMBER_AND_SYMBOL.fullmatch(text)
    return (match[1], match[2]) if match else None


def quantity(text: str, unit: str, default_unit: str | None = None) -> float:
    """``text`` in ``unit`` (an SI symbol: m, V, s, Hz, N, Pa).

    Args:
        text: A number, optionally followed by ``unit`` with an SI prefix (:data:`PREFIXES`):
            ``4``, ``4mm``, ``4 mm``, ``4e-3m``, ``0.1ms``. ``nan`` and ``inf`` pass as bare
            numbers (the caller's range check names them).
        unit: The unit of the result.
        default_unit: The unit of a bare number: ``unit`` with a prefix (default ``unit``).

    Raises:
        ValueError: ``text`` is no number, or its symbol is not ``unit`` with a prefix.
    """
    default_unit = default_unit or unit
    parsed = split_unit(text)
    number, symbol = parsed or (text, default_unit)
    power = _power(symbol, unit)
    if power is None:
        raise ValueError(
            f"{text!r}: {symbol!r} is not a unit of {unit}; write {SPELLINGS.get(unit, unit)}, or a bare "
            f"number in {default_unit}"
        )
    try:
        return float(Decimal(number).scaleb(power))
    except (InvalidOperation, ValueError):
        raise ValueError(
            f"{text!r} is not a number (in {default_unit}, or with a unit: {SPELLINGS.get(unit, unit)})"
        ) from None


def _power(symbol: str, unit: str) -> int | None:
    """The power of ten from ``symbol`` (``unit`` with a prefix, e.g. mm for m) to ``unit``, or None."""
    return PREFIXES.get(symbol[: -len(unit)]) if symbol.endswith(unit) else None


def suffix_unit(name: str) -> str | None:
    """The unit ``name`` ends in, by :data:`SUFFIX_UNITS` (``mechanism.link_width_m``: m); None
    for a name in none of them, or a ratio (``breakdown_field_v_per_m``)."""
    *head, suffix = name.rsplit(".", 1)[-1].split("_")
    return None if not head or head[-1] == "per" else SUFFIX_UNITS.get(suffix)
