"""Parameter sweeps of :func:`~bistable_robot.simulator.simulate`: crawl speed against gait
frequency and any of its overrides, on any :class:`concurrent.futures.Executor`.

The grid is ``frequencies x product(params values)``. Each point runs in a worker through
:func:`run_point`, a top-level (picklable) function, so any Executor serves: the default
:class:`~concurrent.futures.ProcessPoolExecutor` (one process per core), :class:`SerialExecutor`
(in-process, for tests and debugging), Dask's ``Client.get_executor()`` or loky. Processes,
not threads: the actuator callbacks are Python, and MuJoCo with Python callbacks on threads
serialises on the GIL (FIELD_NOTES 3.12).

Results go to a CSV, one row per point, appended (flushed and fsynced) the moment the point
finishes, so a sweep killed at any time keeps every finished point. A rerun with the same
output skips the points already in the file whose ``run_key`` (:func:`run_key`: every input
that changes a result) is the point's, repairing a partial last line first. A row of the point
with another key (other cycles, another package version or calibration; or no key, from a CSV
written before keys existed) is stale: the point runs again, and the stale row stays in the
file until its replacement is written, then is dropped in the same atomic rewrite, so an
interrupted rerun loses nothing. A Fig. 11-style PNG (speed in mm/s against frequency in Hz,
one line per combination of the other parameters, failed points as red crosses) is written
next to the CSV; the CSV's folder must exist.

Ctrl-C stops a sweep at once: queued points are cancelled, the workers (which ignore SIGINT,
so that only this process handles it) are terminated, and every row already written stays.

Bad input (unknown scenario or parameter, a frequency that is not finite and > 0, a value a
point's gait or simulator would refuse) raises ValueError before any point runs; a point
whose simulation diverges (:class:`~bistable_robot.errors.SimulationError`) gets a row with
the error message, so the sweep finishes.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import contextlib
import csv
import dataclasses
import functools
import hashlib
import io
import itertools
import json
import math
import multiprocessing
import numbers
import os
import signal
import sys
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from bistable_robot.atomic import atomic_write, check_writable
from bistable_robot.scenes import GAIT_OVERRIDES, OVERRIDES, SCENARIOS, unknown_name

BASE_COLUMNS = ("scenario", "frequency_hz")
RESULT_COLUMNS = (
    "speed_mm_s",
    "stride_mm",
    "shuttle_stroke_mm",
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
"""Columns after the parameters. Scene-specific results (``crossed``/``touched_ceiling`` of the
gap scene, ``slid_back``/``max_slip_mm`` of the vertical ones) are empty elsewhere, as are
``fell``/``fell_at_s`` (s) where simulate() does not report falls; ``error`` is empty unless the
point's simulation diverged; ``wall_s`` is the point's wall time (s) in its worker; ``version``
the package version the worker ran; ``run_key`` the point's :func:`run_key`."""

_SUMMARY_KEYS = RESULT_COLUMNS[: RESULT_COLUMNS.index("integrator") + 1]
_FLOAT_COLUMNS = {"frequency_hz", "speed_mm_s", "stride_mm", "shuttle_stroke_mm", "max_slip_mm", "timestep"}
_FLOAT_COLUMNS |= {"wall_s", "fell_at_s"}
_BOOL_COLUMNS = {"crossed", "touched_ceiling", "slid_back", "fell"}
_TEXT_COLUMNS = {"scenario", "integrator", "error", "version", "run_key"}

LOW_FREQUENCY_HZ = 0.5
"""Below this frequency (Hz) a point runs 3 cycles by default, else 4 (the first is dropped by
simulate): a 0.1 Hz cycle is 10 s simulated, about 4 s of wall time."""

MIN_STEPS_PER_CYCLE = 100
"""simulate() refuses a cycle shorter than this many timesteps; checked here up front."""


def default_cycles(frequency_hz: float) -> int:
    """Cycles a point runs when ``cycles`` is not given: 3 below :data:`LOW_FREQUENCY_HZ`, else 4."""
    return 3 if frequency_hz < LOW_FREQUENCY_HZ else 4


# --- executors ------------------------------------------------------------------------------


class SerialExecutor(cf.Executor):
    """An Executor that runs each call in this process, at ``submit``; for tests and debugging.

    The returned futures are already done (result or exception set), so ``as_completed``
    yields them in submission order.
    """

    def submit(self, fn, /, *args, **kwargs):
        future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as error:  # the future carries it, as a pool's would
            future.set_exception(error)
        return future


def ignore_sigint() -> None:
    """Pool initializer: a worker ignores SIGINT. Ctrl-C signals the whole foreground process
    group; only the parent handles it, and it ends the workers (:func:`stop_executor`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def default_executor(workers: int | None = None) -> cf.ProcessPoolExecutor:
    """A ProcessPoolExecutor of ``workers`` processes (default ``os.cpu_count()``), started by spawn,
    whose workers ignore SIGINT (:func:`ignore_sigint`).

    Spawn, not fork: the parent has imported MuJoCo and runs tqdm's monitor thread, and a
    forked child of a threaded process can inherit held locks; spawned workers also start
    clean, as Dask's do, so every executor runs the points in the same kind of interpreter.
    """
    return cf.ProcessPoolExecutor(
        max_workers=workers or os.cpu_count() or 1,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=ignore_sigint,
    )


def stop_executor(executor: cf.ProcessPoolExecutor) -> None:
    """Stop ``executor`` now: cancel its queued calls and terminate its workers (the calls they
    were running are lost), then wait until every worker has exited."""
    # Python 3.14 has ProcessPoolExecutor.terminate_workers(); before it, the pool's process map.
    processes = list((getattr(executor, "_processes", None) or {}).values())
    for process in processes:
        process.terminate()
    executor.shutdown(wait=True, cancel_futures=True)
    for process in processes:
        process.join()


# --- the worker -----------------------------------------------------------------------------


def run_point(scenario: str, frequency_hz: float, params: dict, cycles: int) -> dict:
    """Run one grid point and return its row (a dict of :data:`BASE_COLUMNS`, the parameters and
    :data:`RESULT_COLUMNS`). Runs in a worker: imports the simulator (and MuJoCo) there.

    A :class:`~bistable_robot.errors.SimulationError` becomes the row's ``error`` (one line);
    anything else propagates.
    """
    from bistable_robot import __version__
    from bistable_robot.errors import SimulationError
    from bistable_robot.simulator import simulate

    started = time.perf_counter()
    row = {"scenario": scenario, "frequency_hz": frequency_hz, **params}
    try:
        summary = simulate(scenario, frequency=frequency_hz, cycles=cycles, **params).summary
    except SimulationError as error:
        row |= {"cycles": cycles, "error": " ".join(str(error).split())}
    else:
        # A swept timestep or integrator keeps its own column, as requested (the key of the point).
        row |= {key: summary[key] for key in _SUMMARY_KEYS if key in summary and key not in params}
    row |= {"version": __version__, "wall_s": time.perf_counter() - started}
    return row


# --- cells and keys -------------------------------------------------------------------------


def _cell(value) -> str:
    """A CSV cell: floats by repr (round-trips exactly), bools as true/false, None empty."""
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


def _parse_value(text: str):
    """A parameter value from text: true/false as bool, a number as float, else the name."""
    if text.strip().lower() in ("true", "false"):
        return text.strip().lower() == "true"
    try:
        return float(text)
    except ValueError:
        return text.strip()


def _norm(value) -> str:
    """A value's identity in a point key: 0.004, "0.004" and np.float64(0.004) are one key."""
    if isinstance(value, str):
        value = _parse_value(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Real):
        return repr(float(value))
    return str(value)


def _key(scenario: str, frequency_hz, params: Mapping) -> tuple:
    """Which grid point a row is (its place in the grid; :func:`run_key` says if it is current)."""
    return (scenario, _norm(frequency_hz), tuple((name, _norm(params[name])) for name in sorted(params)))


@functools.cache
def _calibration_sha256() -> str:
    """sha256 (hex) of ``bistable_robot/data/calibration.json``: the design, until a design object exists."""
    from importlib.resources import files

    return hashlib.sha256(files("bistable_robot").joinpath("data/calibration.json").read_bytes()).hexdigest()


def run_key(scenario: str, frequency_hz, params: Mapping, cycles: int) -> str:
    """The identity of a point's result: 16 hex digits of the sha256 of a canonical JSON of every
    input that changes it (scenario, frequency in Hz, each parameter value, cycles, the package
    version and the calibration data). A row is reused only if its ``run_key`` is the point's;
    anything new that changes results (a ``RobotDesign``) is added here and nowhere else."""
    from bistable_robot import __version__

    inputs = {
        "scenario": scenario,
        "frequency_hz": _norm(frequency_hz),
        "params": {name: _norm(value) for name, value in params.items()},
        "cycles": int(cycles),
        "version": __version__,
        "calibration_sha256": _calibration_sha256(),
    }
    canonical = json.dumps(inputs, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:16]


def is_failed(row: Mapping) -> bool:
    """Whether a row is a failed point: its simulation diverged (``error``) or the robot fell."""
    return bool(row.get("error")) or row.get("fell") in (True, "true")


def _typed(column: str, text: str):
    """A cell of an existing CSV back as a value of its column's type (None if empty)."""
    if text == "":
        return None
    if column in _TEXT_COLUMNS:
        return text
    if column == "cycles":
        return int(text)
    if column in _BOOL_COLUMNS:
        return text == "true"
    if column in _FLOAT_COLUMNS:
        return float(text)
    return _parse_value(text)


# --- validation -----------------------------------------------------------------------------


def _plain(value):
    """Numpy scalars as Python ones, for clean pickling and cells."""
    return value.item() if hasattr(value, "item") and not isinstance(value, str) else value


def _check_point(scenario: str, frequency_hz: float, params: dict, scene_dt: float) -> None:
    """Raise the ValueError a point's simulate() would raise, without running it."""
    from bistable_robot.calibration import calibrated_mechanism, calibrated_pad
    from bistable_robot.gait import Gait
    from bistable_robot.simulator import INTEGRATORS

    Gait(frequency_hz=frequency_hz, **{k: v for k, v in params.items() if k in GAIT_OVERRIDES})
    if "bias_m" in params:
        calibrated_mechanism(params["bias_m"])
    lags = {k: params[f"pad_{k}"] for k in ("engage_time_s", "release_time_s") if f"pad_{k}" in params}
    if lags:
        dataclasses.replace(calibrated_pad(), **lags)
    dt = params.get("timestep", scene_dt)
    if isinstance(dt, bool) or not isinstance(dt, int | float) or not (math.isfinite(dt) and 0 < dt <= 0.01):
        raise ValueError(f"timestep={dt!r} is outside the allowed range (0, 0.01] s")
    if "integrator" in params and str(params["integrator"]).lower() not in INTEGRATORS:
        raise unknown_name("integrator", params["integrator"], INTEGRATORS)
    if 1.0 / frequency_hz < MIN_STEPS_PER_CYCLE * dt:
        raise ValueError(
            f"frequency={frequency_hz!r} Hz is too high for the timestep {dt:g} s: a cycle must span at "
            f"least {MIN_STEPS_PER_CYCLE} steps, so frequency <= {1 / (MIN_STEPS_PER_CYCLE * dt):g} Hz"
        )


def _grid(scenario, frequencies, params, cycles) -> tuple[list[str], list[tuple[float, dict, int]]]:
    """Validate the whole grid; return the parameter names and the points (frequency, params, cycles)."""
    if scenario not in SCENARIOS:
        raise unknown_name("scenario", scenario, SCENARIOS)
    if isinstance(frequencies, str | bytes) or not isinstance(frequencies, Iterable):
        raise ValueError(f"frequencies={frequencies!r} must be a list of numbers (Hz)")
    frequencies = [_plain(f) for f in frequencies]
    if not frequencies:
        raise ValueError("frequencies=[] is empty; give at least one frequency (Hz)")
    for f in frequencies:
        if isinstance(f, bool) or not isinstance(f, numbers.Real) or not (math.isfinite(f) and f > 0):
            raise ValueError(
                f"frequency={f!r} is not allowed; every frequency must be a finite number > 0 Hz"
            )
    params = {} if params is None else params
    if not isinstance(params, Mapping):
        raise ValueError(f"params={params!r} must be a dict of override name -> list of values")
    names, value_lists = list(params), {}
    for name in names:
        if name not in OVERRIDES:
            raise unknown_name("param", name, OVERRIDES)
        values = params[name]
        if isinstance(values, str | bytes) or not isinstance(values, Iterable):
            raise ValueError(f"param {name}={values!r} must be a non-empty list of values")
        value_lists[name] = [_plain(v) for v in values]
        if not value_lists[name]:
            raise ValueError(f"param {name}={values!r} must be a non-empty list of values")
    if cycles is not None and (isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 2):
        raise ValueError(f"cycles={cycles!r} must be an integer >= 2 (the first cycle is left out)")

    from bistable_robot import mjcb
    from bistable_robot.simulator import scene_path

    scene_dt = float(mjcb.load_model(scene_path(scenario)).opt.timestep)
    points, seen = [], set()
    for f in frequencies:
        for combo in itertools.product(*(value_lists[n] for n in names)):
            point = dict(zip(names, combo, strict=True))
            key = _key(scenario, f, point)
            if key in seen:
                continue
            seen.add(key)
            try:
                _check_point(scenario, float(f), point, scene_dt)
            except ValueError as error:
                where = ", ".join(f"{k}={v!r}" for k, v in point.items())
                raise ValueError(
                    f"sweep point frequency={f!r} Hz{', ' + where if where else ''}: {error}"
                ) from None
            points.append((float(f), point, cycles if cycles is not None else default_cycles(f)))
    return names, points


# --- the CSV --------------------------------------------------------------------------------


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
    if sorted(_param_columns(existing)) != sorted(_param_columns(header)) or set(existing) - set(header):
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


# --- the sweep ------------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepResult:
    """What a sweep did: ``rows`` of the whole grid (grid order), points ``ran`` now, ``skipped``
    (already in the CSV with their key), ``failed`` (rows of the grid that :func:`is_failed`),
    ``wall_s`` (s), paths."""

    rows: list[dict]
    ran: int
    skipped: int
    failed: int
    wall_s: float
    csv_path: Path
    png_path: Path | None


def sweep(
    scenario: str,
    frequencies,
    params: dict[str, list] | None = None,
    *,
    output,
    executor: cf.Executor | None = None,
    workers: int | None = None,
    cycles: int | None = None,
    progress: bool = True,
    plot: bool = True,
) -> SweepResult:
    """:func:`run_sweep`, returning a :class:`SweepResult` (counts and paths) instead of the rows."""
    from tqdm import tqdm

    started = time.perf_counter()
    output = Path(output)
    if output.suffix.lower() != ".csv":
        raise ValueError(f"output={str(output)!r} is not allowed; it must be a file name ending in .csv")
    check_writable(output, "output")
    if workers is not None:
        if executor is not None:
            raise ValueError("workers applies to the default executor only; size your executor instead")
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers={workers!r} must be an integer >= 1")
    names, points = _grid(scenario, frequencies, params, cycles)
    keys = [run_key(scenario, freq, point, n) for freq, point, n in points]
    # timestep and integrator are results too; swept, they are one column, among the parameters.
    header = [*BASE_COLUMNS, *names, *(c for c in RESULT_COLUMNS if c not in names)]
    columns, lines = _open_csv(output, header)
    in_file = [{c: _typed(c, v) for c, v in zip(columns, r, strict=True)} for r in lines]
    places = [_key(r["scenario"], r["frequency_hz"], {n: r[n] for n in names}) for r in in_file]
    wanted = set(keys)
    done = {r["run_key"]: r for r in in_file if r["run_key"] in wanted}
    todo = [(point, key) for point, key in zip(points, keys, strict=True) if key not in done]
    skipped = len(points) - len(todo)
    # Longest first (simulated time cycles / f): the slow low-frequency points do not end up
    # alone on one core at the end.
    todo.sort(key=lambda p: -p[0][2] / p[0][0])
    own = executor is None and bool(todo)
    if own:
        executor = default_executor(min(workers or os.cpu_count() or 1, len(todo)))
    bar = tqdm(total=len(todo), desc=f"sweep {scenario}", unit="point", disable=not progress)
    keys_of: dict[cf.Future, str] = {}
    pending: set[cf.Future] = set()

    def record(future: cf.Future) -> None:
        pending.discard(future)
        row = future.result() | {"run_key": keys_of[future]}  # a ValueError or a crashed worker stops here
        line = [_cell(row.get(c)) for c in columns]
        place = _key(scenario, row["frequency_hz"], {n: row[n] for n in names})
        if place in places:
            # Stale rows of this point go in the same atomic write that adds their replacement.
            kept = [i for i, p in enumerate(places) if p != place]
            lines[:] = [lines[i] for i in kept] + [line]
            places[:] = [places[i] for i in kept] + [place]
            atomic_write(output, _line(columns) + "".join(_line(r) for r in lines))
        else:
            with open(output, "a", newline="") as f:
                f.write(_line(line))
                f.flush()
                os.fsync(f.fileno())
            lines.append(line)
            places.append(place)
        done[row["run_key"]] = row
        bar.update()

    try:
        for (freq, point, n), key in todo:
            future = executor.submit(run_point, scenario, freq, point, n)
            keys_of[future] = key
            pending.add(future)
            # Rows of points already finished go out now: an executor that runs calls at
            # submit (SerialExecutor) would otherwise write nothing until the end.
            for finished in [p for p in pending if p.done()]:
                record(finished)
        for future in cf.as_completed(list(pending)):
            record(future)
    except BaseException:
        # Stopped (Ctrl-C, a crashed worker): points whose result is already here are kept too;
        # a second failure while keeping them must not hide the first.
        for future in [p for p in pending if p.done() and not p.cancelled() and p.exception() is None]:
            with contextlib.suppress(Exception):
                record(future)
        if own:
            stop_executor(executor)
            own = False
        raise
    finally:
        bar.close()
        for future in keys_of:
            future.cancel()
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
    rows = [done[key] for key in keys]
    png = plot_sweep(output) if plot else None
    return SweepResult(
        rows=rows,
        ran=len(todo),
        skipped=skipped,
        failed=sum(1 for r in rows if is_failed(r)),
        wall_s=time.perf_counter() - started,
        csv_path=output,
        png_path=png,
    )


def run_sweep(
    scenario: str,
    frequencies,
    params: dict[str, list] | None = None,
    *,
    output,
    executor: cf.Executor | None = None,
    workers: int | None = None,
    cycles: int | None = None,
    progress: bool = True,
) -> list[dict]:
    """Run ``simulate(scenario)`` over ``frequencies x product(params values)`` and write a CSV and a PNG.

    Args:
        scenario: A name of :data:`~bistable_robot.scenes.SCENARIOS`.
        frequencies: Gait frequencies (Hz), each finite and > 0.
        params: Override name (:data:`~bistable_robot.scenes.OVERRIDES`) -> list of values, e.g.
            ``{"bias_m": [0.004, 0.0045]}`` (m); None for frequency alone.
        output: Path of the ``.csv``, in an existing writable folder (checked first). Its rows
            are kept; a point whose :func:`run_key` is in it is skipped, one with a stale row runs
            again and its new row replaces the stale one. The PNG is written next to it (same stem).
        executor: Any :class:`concurrent.futures.Executor` (Dask ``client.get_executor()``, loky,
            :class:`SerialExecutor`); it is not shut down. Default :func:`default_executor`.
        workers: Processes of the default executor (default ``os.cpu_count()``).
        cycles: Cycles per point (>= 2, the first left out); default :func:`default_cycles`.
        progress: Show a tqdm progress bar (stderr).

    Returns:
        One dict per grid point, in grid order (frequency-major), with :data:`BASE_COLUMNS`, the
        parameters and :data:`RESULT_COLUMNS`; the points skipped come from the CSV.

    Raises:
        ValueError: Bad input or an unwritable ``output``, before any point runs; or the CSV has
            other columns.
        KeyboardInterrupt: Ctrl-C; queued points are cancelled and the default executor's workers
            ended, every row already written stays (a rerun resumes).
    """
    return sweep(
        scenario,
        frequencies,
        params,
        output=output,
        executor=executor,
        workers=workers,
        cycles=cycles,
        progress=progress,
    ).rows


# --- the figure -----------------------------------------------------------------------------


def plot_data(rows: list[dict], names: list[str]) -> tuple[dict[tuple, tuple[list, list]], list[float]]:
    """What :func:`plot_sweep` draws, from a sweep CSV's rows (dicts of cell text).

    Args:
        rows: The CSV's rows.
        names: Its parameter columns (:func:`_param_columns`).

    Returns:
        ``lines``: label -> (frequencies in Hz, ascending; speeds in mm/s, NaN at a failed point so
        the line breaks there), the label a tuple of (column, value) pairs (the scenario's column
        named ``""``, present when the rows hold several scenarios); and the sorted frequencies (Hz)
        of the failed points (:func:`is_failed`, or no speed).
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


def plot_sweep(csv_path, png_path=None, *, log_x: bool | None = None) -> Path:
    """Fig. 11-style plot of a sweep CSV: speed (mm/s) against frequency (Hz), one line with markers
    per scenario and combination of the other parameters; a failed point (:func:`plot_data`)
    breaks its line and is a red cross at the bottom of the axes, legend "failed".

    Args:
        csv_path: A CSV written by :func:`run_sweep`.
        png_path: Output PNG; default the CSV's path with ``.png``.
        log_x: Logarithmic frequency axis; default when the frequencies span a factor 5 or more.

    Returns:
        The PNG's path (written atomically).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    csv_path = Path(csv_path)
    png_path = csv_path.with_suffix(".png") if png_path is None else Path(png_path)
    with open(csv_path, newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    lines, failed_hz = plot_data(rows, _param_columns(reader.fieldnames or []))
    scenarios = sorted({r["scenario"] for r in rows})
    # Figure + Agg canvas rather than pyplot: no global backend state, safe in any process.
    figure = Figure(figsize=(5.0, 3.6), dpi=150, layout="constrained")
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    markers = "osD^v<>ph*"
    for i, (label, (x, y)) in enumerate(sorted(lines.items())):
        text = ", ".join(_label(n, v) for n, v in label) or "speed"
        ax.plot(x, y, marker=markers[i % len(markers)], label=text)
    if failed_hz:
        # x in data, y in axes units: on the bottom edge whatever the speeds' range.
        ax.plot(failed_hz, [0.0] * len(failed_hz), linestyle="", marker="x", color="red", markersize=8,
                clip_on=False, transform=ax.get_xaxis_transform(), label="failed")  # fmt: skip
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
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("speed (mm/s)")
    ax.set_title(", ".join(scenarios) or "no finished points", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    if lines:
        ax.legend(fontsize=8)
    atomic_write(png_path, lambda tmp: figure.savefig(tmp, format="png"))
    return png_path


def _param_columns(header: list[str]) -> list[str]:
    """The parameter columns of a sweep CSV's header: between ``frequency_hz`` and ``speed_mm_s``."""
    if "frequency_hz" not in header or "speed_mm_s" not in header:
        return []
    return header[header.index("frequency_hz") + 1 : header.index("speed_mm_s")]


def _label(name: str, text: str) -> str:
    """Legend text of one parameter value; the bias in mm, as the paper's h."""
    if name == "bias_m":
        return f"h = {float(text) * 1e3:g} mm"
    return f"{name} = {text}" if name else text


# --- CLI ------------------------------------------------------------------------------------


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
    """argparse type: comma-separated frequencies (Hz)."""
    parts = _elements(text, text)
    try:
        return [float(part) for part in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers (Hz)") from None


def _param_values(text: str) -> tuple[str, list]:
    """argparse type: ``key=v1,v2,...``; each value a float, true/false or a name (integrator)."""
    key, sep, values = text.partition("=")
    if not sep or not key.strip() or not values.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is not of the form key=v1,v2,...")
    return key.strip(), [_parse_value(part) for part in _elements(text, values)]


def _describe(row: dict, names: list[str]) -> str:
    """A failed point in a few words: its frequency and parameters, and fell or error."""
    where = " ".join([f"{row['frequency_hz']:g} Hz", *(f"{n}={row[n]}" for n in names)])
    if row.get("error"):
        return f"{where} (error)"
    at = row.get("fell_at_s")
    return f"{where} (fell{f' at {at:g} s' if at is not None else ''})"


def _cmd_sweep(args) -> int:
    from bistable_robot.cli import EXIT_FAILED

    check_writable(args.output, "-o")
    params: dict[str, list] = {}
    for key, values in args.param:
        if key in params:
            raise ValueError(f"--param {key} is given twice; list all its values in one: {key}=v1,v2")
        params[key] = values
    result = sweep(
        args.scenario,
        args.frequencies,
        params,
        output=args.output,
        workers=args.workers,
        cycles=args.cycles,
        progress=not args.no_progress,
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
    """Add the ``sweep`` subcommand to ``subparsers`` (of :func:`bistable_robot.cli.build_parser`).

    The handler is set as both ``run`` (what :func:`bistable_robot.cli.main` calls) and ``func``;
    it returns 0, or :data:`bistable_robot.cli.EXIT_FAILED` (3) after writing everything if a point
    failed (:func:`is_failed`) and ``--allow-failures`` is not given; bad input raises ValueError
    (one line and exit 2 in the CLI). ``-o``'s folder must exist.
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
        "--frequencies", required=True, type=_frequency_list, help="gait frequencies in Hz, e.g. 0.1,0.5,1"
    )
    command.add_argument(
        "--param",
        type=_param_values,
        action="append",
        default=[],
        metavar="KEY=V1,V2",
        help=f"an override and its values, repeatable; keys: {', '.join(OVERRIDES)}",
    )
    command.add_argument("--workers", type=int, help="worker processes (default: one per core)")
    command.add_argument("--cycles", type=int, help="cycles per point (default 3 below 0.5 Hz, else 4)")
    command.add_argument(
        "-o", "--output", required=True, help="output CSV file in an existing folder (PNG written next to it)"
    )
    command.add_argument("--no-progress", action="store_true", help="no progress bar")
    command.add_argument(
        "--allow-failures",
        action="store_true",
        help="exit 0 even if points failed (diverged or fell); default: exit 3",
    )
    command.set_defaults(
        run=_cmd_sweep, func=_cmd_sweep, interrupted="interrupted; rerun the same command to resume"
    )
    return command
