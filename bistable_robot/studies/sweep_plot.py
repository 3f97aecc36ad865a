"""The Fig. 11-style figure of a sweep CSV (:mod:`bistable_robot.studies.sweep_store`): speed (mm/s)
against frequency (Hz), one line per combination of the other parameters, failed points as red
crosses, and the paper's stated speed of the scene in black (:data:`PAPER_SPEEDS`). It reads the
CSV alone, so a sweep still running or killed can be plotted too.

Where an interval exists it is drawn as a band: the prediction intervals'
speeds (``bistable_robot/data/speed_bands.json``, written by ``scripts/trust_report.py``) belong
to the default design under this code, so a sweep gets its scene's band only if it swept
nothing but the frequency and every row's ``run_key`` is the default design's (no ``--set`` or
``--design``), and the bands were made by this code (:func:`~bistable_robot.util.provenance.package_digest`).
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from bistable_robot.studies.sweep_store import is_failed, param_columns
from bistable_robot.util.atomic import atomic_write


def plot_data(rows: list[dict], names: list[str]) -> tuple[dict[tuple, tuple[list, list]], list[float]]:
    """What :func:`plot_sweep` draws, from a sweep CSV's rows (dicts of cell text).

    Args:
        rows: The CSV's rows.
        names: Its parameter columns (:func:`~bistable_robot.studies.sweep_store.param_columns`).

    Returns:
        ``lines``: label -> (frequencies in Hz, ascending; speeds in mm/s, NaN at a failed point so
        the line breaks there), the label a tuple of (column, value) pairs (the scenario's column
        named ``""``, present when the rows hold several scenarios); and the sorted frequencies (Hz)
        of the failed points (:func:`~bistable_robot.studies.sweep_store.is_failed`, or no speed).
    """
    scenarios = sorted({r["scenario"] for r in rows})
    points: dict[tuple, list[tuple[float, float]]] = {}
    failed_hz = set()
    for r in rows:
        label = tuple(([("", r["scenario"])] if len(scenarios) > 1 else []) + [(n, r[n]) for n in names])
        broken = is_failed(r) or not r.get("speed_mm_s")
        frequency = float(r["frequency_hz"])
        points.setdefault(label, []).append((frequency, math.nan if broken else float(r["speed_mm_s"])))
        if broken:
            failed_hz.add(frequency)
    lines = {}
    for label, xy in points.items():
        xy.sort(key=lambda p: p[0])
        lines[label] = ([x for x, _ in xy], [y for _, y in xy])
    return lines, sorted(failed_hz)


SWEEP_COLUMNS = ("scenario", "frequency_hz", "speed_mm_s")
"""Columns every sweep CSV has (:mod:`bistable_robot.studies.sweep_store`), which tell it from other CSVs."""


def read_sweep(csv_path) -> tuple[list[dict], list[str]]:
    """A sweep CSV's rows (dicts of cell text) and header, a partial last line (a sweep killed
    mid-write, or still running) left out as :class:`~bistable_robot.studies.sweep_store.SweepStore` does.

    Raises:
        ValueError: One line naming the file: it is not text, lacks a column of
            :data:`SWEEP_COLUMNS`, or a row's frequency or speed is not a number (a failed point's
            speed is empty).
    """
    path = Path(csv_path)
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise ValueError(f"sweep CSV {str(path)!r} is not text; a CSV of `bistable-robot sweep` is") from None
    reader = csv.DictReader(io.StringIO(text[: text.rfind("\n") + 1]))
    try:
        rows = list(reader)
    except csv.Error as error:
        raise ValueError(f"sweep CSV {str(path)!r}: {error}") from None
    header = reader.fieldnames or []
    missing = [c for c in SWEEP_COLUMNS if c not in header]
    if missing:
        raise ValueError(
            f"sweep CSV {str(path)!r} has no column {missing[0]!r}; a CSV of `bistable-robot sweep` has "
            "scenario, frequency_hz, its parameters, then speed_mm_s and the other results"
        )
    for line, row in enumerate(rows, start=2):
        for column, empty_ok in (("frequency_hz", False), ("speed_mm_s", True)):
            cell = row.get(column)
            if not (empty_ok and cell == "") and not _is_number(cell):
                raise ValueError(f"sweep CSV {str(path)!r}, line {line}: {column}={cell!r} is not a number")
    return rows, header


def _is_number(text) -> bool:
    try:
        float(text)
    except (TypeError, ValueError):
        return False
    return True


def plot_sweep(csv_path, png_path=None, *, log_x: bool | None = None) -> Path:
    """Fig. 11-style plot of a sweep CSV: speed (mm/s) against frequency (Hz), one line with markers
    per scenario and combination of the other parameters; a failed point (:func:`plot_data`)
    breaks its line and is a red cross at the bottom of the axes, legend "failed". The title names
    the scenario and, where every row's ``run_key`` shows the sweep ran on the calibrated design
    under this code, that design's digest (its first 8 hex digits): the CSV records no other.

    Args:
        csv_path: A CSV written by :func:`~bistable_robot.studies.sweep.run_sweep`.
        png_path: Output PNG; default the CSV's path with ``.png``.
        log_x: Logarithmic frequency axis; default when the frequencies span a factor 5 or more.

    Returns:
        The PNG's path (written atomically).

    Raises:
        ValueError: The CSV is not a sweep's (:func:`read_sweep`).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    csv_path = Path(csv_path)
    png_path = csv_path.with_suffix(".png") if png_path is None else Path(png_path)
    rows, header = read_sweep(csv_path)
    names = param_columns(header)
    lines, failed_hz = plot_data(rows, names)
    scenarios = sorted({r["scenario"] for r in rows})
    # Figure + Agg canvas rather than pyplot: no global backend state, safe in any process.
    figure = Figure(figsize=(5.0, 3.6), dpi=150, layout="constrained")
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    # Marker and line style as well as colour: lines that coincide still tell apart.
    markers, styles = "osD^v<>ph*", ("-", "--", "-.", ":")
    for i, (label, (x, y)) in enumerate(sorted(lines.items())):
        text = ", ".join(_label(n, v) for n, v in label) or "speed"
        ax.plot(x, y, marker=markers[i % len(markers)], linestyle=styles[i % len(styles)], label=text)
    if failed_hz:
        # x in data, y in axes units: on the bottom edge whatever the speeds' range.
        ax.plot(failed_hz, [0.0] * len(failed_hz), linestyle="", marker="x", color="red", markersize=8,
                clip_on=False, transform=ax.get_xaxis_transform(), label="failed")  # fmt: skip
    _paper_speeds(ax, scenarios)
    if len(scenarios) == 1 and not names:
        band = default_design_band(scenarios[0], rows)
        if band:
            x = sorted(band)
            ax.fill_between(x, [band[f][0] for f in x], [band[f][1] for f in x], color="0.5", alpha=0.2, lw=0,
                            label="interval of the priors (default design)")  # fmt: skip
    frequencies = [f for x, _ in lines.values() for f in x]
    if log_x is None:
        log_x = bool(frequencies) and max(frequencies) >= 5 * min(frequencies)
    if log_x:
        from matplotlib.ticker import NullFormatter, ScalarFormatter

        ax.set_xscale("log")
        # Ticks at the swept frequencies, in plain numbers (0.1, 0.5, 2), as in Fig. 11.
        ax.set_xticks(sorted(set(frequencies)))
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("gait frequency (Hz)")
    ax.set_ylabel("speed (mm/s)")
    title = ", ".join(scenarios) or "no finished points"
    if len(scenarios) == 1:
        title += ": speed against gait frequency"
        if _of_default_design(scenarios[0], rows, names):
            from bistable_robot.model.design import calibrated_design

            title += f", design {calibrated_design().digest[:8]}"
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    atomic_write(png_path, lambda tmp: figure.savefig(tmp, format="png"))
    return png_path


SPEED_BANDS_FILE = "speed_bands.json"


def default_design_band(scenario: str, rows: list[dict], source=None) -> dict[float, tuple[float, float]]:
    """``{frequency Hz: (low, high) mm/s}`` of ``scenario``'s prediction interval if ``rows``
    (a sweep CSV's, cell text) are all of the default design under this code, else {}.
    ``source``: the bands file (default the package's :data:`SPEED_BANDS_FILE`)."""
    import json
    from importlib import resources

    from bistable_robot.model.design import calibrated_design
    from bistable_robot.util.provenance import package_digest

    if source is None:
        source = resources.files("bistable_robot").joinpath("data", SPEED_BANDS_FILE)
    if not source.is_file():
        return {}
    record = json.loads(source.read_text())
    current = (package_digest(), calibrated_design().digest)
    if (record["code_sha256"], record["design_sha256"]) != current or scenario not in record["bands"]:
        return {}
    if not _of_default_design(scenario, rows, []):  # another design, or rows made by other code
        return {}
    return {float(f): tuple(b) for f, b in record["bands"][scenario].items()}


def _of_default_design(scenario: str, rows: list[dict], names: list[str]) -> bool:
    """Whether every row (cell text) of a sweep of ``scenario`` over the parameters ``names`` has
    the ``run_key`` of the calibrated design under this code (an empty sweep has not)."""
    from bistable_robot.studies.sweep_store import run_key

    for r in rows:
        # A row's key holds the cycles asked for: a count, or "auto" (its column then says how
        # many ran).
        asked = ["auto", *([int(r["cycles"])] if str(r.get("cycles") or "").isdigit() else [])]
        params = {n: r[n] for n in names}
        if r.get("run_key") not in {run_key(scenario, r["frequency_hz"], params, c) for c in asked}:
            return False
    return bool(rows)


PAPER_SPEEDS = {
    "horizontal-paper": ("point", "speed_horizontal_paper_1hz", 1.0),
    "vertical-acrylic": ("line", "speed_vertical_acrylic_max", None),
}
"""The paper's stated speeds per scene (Fig. 11 and Sec. IV-C): a point at its frequency, or a
line where the paper gives no frequency. Other scenes have no stated speed."""


def _paper_speeds(ax, scenarios: list[str]) -> None:
    """Draw the paper's stated speed of each scene in ``scenarios`` (black; see PAPER_SPEEDS)."""
    from bistable_robot.studies.paper import number

    for scenario in scenarios:
        if scenario not in PAPER_SPEEDS:
            continue
        how, key, frequency = PAPER_SPEEDS[scenario]
        speed = number(key).in_unit("mm/s")
        if how == "point":
            ax.plot(
                [frequency], [speed], "kx", markersize=8, label=f"paper: {speed:g} mm/s at {frequency:g} Hz"
            )
        else:
            ax.axhline(
                speed, color="k", ls=":", lw=0.8, label=f"paper: {speed:g} mm/s (largest, no frequency)"
            )


def _label(name: str, text: str) -> str:
    """Legend text of one parameter value: lengths in mm (the bias as the paper's h), numbers
    to 6 significant digits so that a value read back from the CSV shows no float noise."""
    if name == "bias_m":
        return f"h = {float(text) * 1e3:g} mm"
    if not name:
        return text
    try:
        value = float(text)
    except ValueError:
        return f"{name} = {text}"
    if name.endswith("_m"):
        return f"{name.rsplit('.', 1)[-1]} = {value * 1e3:g} mm"
    return f"{name} = {value:g}"
