"""The resumable CSV of a parameter sweep (:mod:`bistable_robot.studies.sweep`): its columns, the key of
each point's result, and the writes that keep every finished point through a kill.

One row per grid point. A row is appended (flushed and fsynced) with one write of one line, so a
process killed mid-write leaves at most a partial last line, which :class:`SweepStore` drops
when it opens the file. A row's ``run_key`` (:func:`run_key`: every input that changes a result)
says whether it is the current result of its point; a row of the point with another key is
stale and stays until its replacement is written, then is dropped in the same atomic rewrite.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import numbers
import os
from collections.abc import Iterable, Mapping
from pathlib import Path

from bistable_robot.util.atomic import atomic_write

BASE_COLUMNS = ("scenario", "frequency_hz")
RESULT_COLUMNS = (
    "speed_mm_s",
    "stride_mm",
    "shuttle_stroke_mm",
    "switched",
    "crossed",
    "touched_ceiling",
    "slid_back",
    "max_slip_mm",
    "fell",
    "fell_at_s",
    "cycles",
    "timestep",
    "integrator",
    "error",
    "version",
    "wall_s",
    "run_key",
)
"""Columns after the parameters. ``switched``: the shuttle snapped through the links' unstable
state and back in every summarised cycle (simulate's summary). Scene-specific results
(``crossed``/``touched_ceiling`` of the gap scene, ``slid_back``/``max_slip_mm`` of the vertical
ones) are empty elsewhere, as are ``fell``/``fell_at_s`` (s) where simulate() does not report
falls; ``error`` is empty unless the point's simulation diverged; ``wall_s`` is the point's wall
time (s) in its worker; ``version`` the package version the worker ran; ``run_key`` the point's
:func:`run_key`."""

_FLOAT_COLUMNS = {"frequency_hz", "speed_mm_s", "stride_mm", "shuttle_stroke_mm", "max_slip_mm", "timestep"}
_FLOAT_COLUMNS |= {"wall_s", "fell_at_s"}
_BOOL_COLUMNS = {"switched", "crossed", "touched_ceiling", "slid_back", "fell"}
_TEXT_COLUMNS = {"scenario", "integrator", "error", "version", "run_key"}


def sweep_header(names: Iterable[str]) -> list[str]:
    """The header of a sweep over the parameters ``names``: :data:`BASE_COLUMNS`, the parameters,
    :data:`RESULT_COLUMNS`. A swept ``timestep`` or ``integrator`` (results too) is one column,
    among the parameters."""
    names = list(names)
    return [*BASE_COLUMNS, *names, *(c for c in RESULT_COLUMNS if c not in names)]


def param_columns(header: list[str]) -> list[str]:
    """The parameter columns of a sweep CSV's header: between ``frequency_hz`` and ``speed_mm_s``."""
    if "frequency_hz" not in header or "speed_mm_s" not in header:
        return []
    return header[header.index("frequency_hz") + 1 : header.index("speed_mm_s")]


def is_failed(row: Mapping) -> bool:
    """Whether a row (typed, or cells of text) is a failed point: its simulation diverged
    (``error``) or the robot fell."""
    return bool(row.get("error")) or row.get("fell") in (True, "true")


# --- cells and keys -------------------------------------------------------------------------


def cell(value) -> str:
    """A CSV cell (a sweep's, a design study's): floats by repr (round-trips exactly), bools as
    true/false, None empty."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return repr(float(value))
    # One line per row: a partial last line is then exactly the text after the last newline.
    return " ".join(str(value).split())


def parse_value(text: str):
    """A parameter value from text: true/false as bool, a number as float, else the name."""
    if text.strip().lower() in ("true", "false"):
        return text.strip().lower() == "true"
    try:
        return float(text)
    except ValueError:
        return text.strip()


def value_key(value) -> str:
    """A value's identity in a key (a sweep point's, a run's, a design study's): 0.004, "0.004" and
    np.float64(0.004) are one key."""
    if isinstance(value, str):
        value = parse_value(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Real):
        return repr(float(value))
    return str(value)


def point_key(scenario: str, frequency_hz, params: Mapping) -> tuple:
    """Which grid point a row is (its place in the grid; :func:`run_key` says if it is current)."""
    return (
        scenario,
        value_key(frequency_hz),
        tuple((name, value_key(params[name])) for name in sorted(params)),
    )


def run_key(scenario: str, frequency_hz, params: Mapping, cycles: int | str, design=None) -> str:
    """The identity of a point's result: 16 hex digits of the sha256 of a canonical JSON of every
    input that changes it (scenario, frequency in Hz, each parameter value, cycles, the package
    version, the code's digest (:func:`~bistable_robot.util.provenance.package_digest`) and the base
    design's digest, which holds the calibration). A row is reused only if its ``run_key`` is
    the point's."""
    from bistable_robot.model.design import calibrated_design
    from bistable_robot.util.provenance import package_digest, package_version

    inputs = {
        "scenario": scenario,
        "frequency_hz": value_key(frequency_hz),
        "params": {name: value_key(value) for name, value in params.items()},
        "cycles": cycles if cycles == "auto" else int(cycles),
        "version": package_version(),
        "code_sha256": package_digest(),
        "design_sha256": (calibrated_design() if design is None else design).digest,
    }
    canonical = json.dumps(inputs, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:16]


def _typed(column: str, text: str):
    """A cell of an existing CSV back as a value of its column's type (None if empty)."""
    if text == "":
        return None
    if column in _TEXT_COLUMNS:
        return text
    if column == "cycles":  # the cycles run, or "auto" where a point failed before a count
        return int(text) if text.isdigit() else text
    if column in _BOOL_COLUMNS:
        return text == "true"
    if column in _FLOAT_COLUMNS:
        return float(text)
    return parse_value(text)


# --- the file -------------------------------------------------------------------------------


def _line(values: Iterable) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(values)
    return buffer.getvalue()


def _open_csv(path: Path, header: list[str]) -> tuple[list[str], list[list[str]]]:
    """Prepare ``path`` for appending: create it with ``header``, or read its rows, dropping a
    partial last line (atomic rewrite). Returns the file's header (its column order, which new
    rows follow) and its rows as lists of cells.

    A file of an older version of this module (without some of :data:`RESULT_COLUMNS`, such
    as ``run_key``) is rewritten with ``header``, its rows kept with those cells empty: without
    a key they are stale, so their points run again and replace them.

    Raises:
        ValueError: The file has other columns (another set of parameters, or a newer version's).
    """
    text = path.read_text() if path.exists() else ""
    # A row is appended with one write of one line, so a process killed mid-write leaves at
    # most the text after the last newline, which is dropped (its point runs again).
    complete = text[: text.rfind("\n") + 1]
    rows = list(csv.reader(io.StringIO(complete)))
    if not rows:
        atomic_write(path, _line(header))
        return header, []
    existing = rows[0]
    if sorted(param_columns(existing)) != sorted(param_columns(header)) or set(existing) - set(header):
        raise ValueError(
            f"{path} has the columns {existing}, but this sweep writes {header}: another set of "
            "parameters; use another output file"
        )
    body = rows[1:]
    if body and len(body[-1]) != len(existing):
        body = body[:-1]  # a line cut at a quoted newline; cannot happen with _cell, kept for safety
    if set(existing) != set(header):
        body = [[dict(zip(existing, r, strict=True)).get(c, "") for c in header] for r in body]
        existing = header
    complete = _line(existing) + "".join(_line(r) for r in body)
    if complete != text:
        atomic_write(path, complete)
    return existing, body


class SweepStore:
    """The CSV of a sweep over the parameters ``names``, opened to resume.

    Opening creates the file with :func:`sweep_header`, or repairs it (a partial last line
    dropped; an older version's header completed) and reads its rows; see :func:`_open_csv`.

    Attributes:
        path: The CSV.
        columns: Its header, whose order every new row follows.
        rows: The rows found when it was opened, typed (floats, bools, ints, None for empty).

    Raises:
        ValueError: At opening, the file has other columns (another set of parameters).
    """

    def __init__(self, path, names: Iterable[str]):
        self.path = Path(path)
        self._names = list(names)
        self.columns, self._lines = _open_csv(self.path, sweep_header(self._names))
        self.rows = [{c: _typed(c, v) for c, v in zip(self.columns, r, strict=True)} for r in self._lines]
        self._places = [self._place(r) for r in self.rows]

    def _place(self, row: Mapping) -> tuple:
        return point_key(row["scenario"], row["frequency_hz"], {n: row[n] for n in self._names})

    def add(self, row: Mapping) -> None:
        """Write ``row`` (a dict of column -> value) to the file before returning: appended and
        fsynced, or, if rows of its point are there (stale), in one atomic rewrite that drops them."""
        line = [cell(row.get(c)) for c in self.columns]
        place = self._place(row)
        if place in self._places:
            # Stale rows of this point go in the same atomic write that adds their replacement.
            kept = [i for i, p in enumerate(self._places) if p != place]
            self._lines[:] = [self._lines[i] for i in kept] + [line]
            self._places[:] = [self._places[i] for i in kept] + [place]
            atomic_write(self.path, _line(self.columns) + "".join(_line(r) for r in self._lines))
        else:
            with open(self.path, "a", newline="") as f:
                f.write(_line(line))
                f.flush()
                os.fsync(f.fileno())
            self._lines.append(line)
            self._places.append(place)
