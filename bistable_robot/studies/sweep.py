"""Parameter sweeps of :func:`~bistable_robot.sim.rollout.simulate`: crawl speed against gait
frequency and any of its overrides, on any :class:`concurrent.futures.Executor`.

The grid is ``frequencies x product(params values)``. This process checks every point and
builds its run's inputs once (:class:`SweepPoint`: the
:class:`~bistable_robot.model.scenes.RunInputs` of
:func:`~bistable_robot.model.scenes.run_inputs`), and sends the point to a worker, which runs it
through :func:`run_point`, a top-level (picklable) function, so any Executor serves: the default
:class:`~concurrent.futures.ProcessPoolExecutor` (one process per core), :class:`SerialExecutor`
(in-process, for tests and debugging), Dask's ``Client.get_executor()`` or loky. Processes,
not threads: the actuator callbacks are Python, and MuJoCo with Python callbacks on threads
serialises on the GIL (docs/sources.md, Threads).

Results go to a CSV (:class:`~bistable_robot.studies.sweep_store.SweepStore`), one row per point,
written the moment the point finishes, so a sweep killed at any time keeps every finished point.
A rerun with the same output skips the points already in the file whose ``run_key``
(:func:`~bistable_robot.studies.sweep_store.run_key`: every input that changes a result) is the point's.
A row of the point with another key (other cycles, another package version or calibration; or
no key, from a CSV written before keys existed) is stale: the point runs again, and its new row
replaces the stale one. A Fig. 11-style PNG (:func:`~bistable_robot.studies.sweep_plot.plot_sweep`) is
written next to the CSV; the CSV's folder must exist.

Ctrl-C stops a sweep at once: queued points are cancelled, the workers (which ignore SIGINT,
so that only this process handles it) are terminated, and every row already written stays.

Bad input (unknown scenario or parameter, a frequency that is not finite and > 0, a value a
point's gait or simulator would refuse) raises ValueError before any point runs; a point
whose simulation diverges (:class:`~bistable_robot.util.errors.SimulationError`) gets a row with
the error message, so the sweep finishes.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import dataclasses
import itertools
import math
import multiprocessing
import numbers
import os
import signal
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from bistable_robot.model.design import RobotDesign
from bistable_robot.model.scenes import (
    SCENARIOS,
    RunInputs,
    override_names,
    run_inputs,
    unknown_name,
    unknown_override,
)
from bistable_robot.studies.sweep_plot import plot_sweep
from bistable_robot.studies.sweep_store import RESULT_COLUMNS, SweepStore, is_failed, point_key, run_key
from bistable_robot.util.atomic import check_writable

_SUMMARY_KEYS = RESULT_COLUMNS[: RESULT_COLUMNS.index("integrator") + 1]

LOW_FREQUENCY_HZ = 0.5
"""Below this frequency (Hz) a point runs at most 3 cycles by default, else at most 4 (the first
is dropped by simulate): a 0.1 Hz cycle is 10 s simulated."""


def default_cycles(frequency_hz: float) -> int:
    """The most cycles a point runs when ``cycles`` is not given (``"auto"``, which stops once two
    successive strides agree): 3 below :data:`LOW_FREQUENCY_HZ`, else 4."""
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


@dataclass(frozen=True)
class SweepPoint:
    """One point of the grid, as this process checked it and a worker runs it."""

    frequency_hz: float
    """Its gait frequency (Hz)."""
    params: dict
    """Its swept values, by override name (the row's parameter columns)."""
    cycles: int | str
    """Cycles to run (>= 2), or ``"auto"``."""
    inputs: RunInputs
    """Its run's inputs, checked (:func:`~bistable_robot.model.scenes.run_inputs` of the base
    design and ``params``)."""
    key: str
    """Its :func:`~bistable_robot.studies.sweep_store.run_key`."""

    @property
    def most_simulated_s(self) -> float:
        """The most simulated time (s) its run takes: its cycles (at most :func:`default_cycles`
        with ``"auto"``) over its frequency."""
        cycles = default_cycles(self.frequency_hz) if self.cycles == "auto" else self.cycles
        return cycles / self.frequency_hz


def run_point(scenario: str, point: SweepPoint) -> dict:
    """Run one grid point and return its row (a dict of
    :data:`~bistable_robot.studies.sweep_store.BASE_COLUMNS`, the parameters and
    :data:`~bistable_robot.studies.sweep_store.RESULT_COLUMNS`). Runs in a worker: imports the simulator
    (and MuJoCo) there.

    ``cycles="auto"`` runs until two successive strides agree, at most :func:`default_cycles`.
    The law is ``point.params["callback"]`` where swept, else
    :func:`~bistable_robot.model.scenes.study_callback`, chosen here, in the worker
    (:func:`_under_study_callback`; the compiled law unless the environment says otherwise; the
    same numbers either way). A :class:`~bistable_robot.util.errors.SimulationError` becomes the
    row's ``error`` (one line); anything else propagates.
    """
    from bistable_robot.sim.rollout import simulate
    from bistable_robot.util.errors import SimulationError
    from bistable_robot.util.provenance import package_version

    started = time.perf_counter()
    frequency_hz, params, cycles = point.frequency_hz, point.params, point.cycles
    row = {"scenario": scenario, "frequency_hz": frequency_hz, **params}
    auto = {"max_cycles": default_cycles(frequency_hz)} if cycles == "auto" else {}
    inputs = _under_study_callback(point.inputs)
    try:
        summary = simulate(scenario, frequency=frequency_hz, cycles=cycles, inputs=inputs, **auto).summary
    except SimulationError as error:
        row |= {"cycles": cycles, "error": " ".join(str(error).split())}
    else:
        # A swept timestep or integrator keeps its own column, as requested (the key of the point).
        row |= {key: summary[key] for key in _SUMMARY_KEYS if key in summary and key not in params}
    row |= {"version": package_version(), "wall_s": time.perf_counter() - started}
    return row


def _under_study_callback(inputs: RunInputs) -> RunInputs:
    """``inputs`` stepped by :func:`~bistable_robot.model.scenes.study_callback` (read in this
    process), unless their overrides set the callback: the run and its record as if
    ``{"callback": study_callback()} | overrides`` had been its overrides."""
    from bistable_robot.model.scenes import study_callback

    callback = study_callback()
    overrides = {"callback": callback} | dict(inputs.overrides)
    if "callback" in inputs.overrides:
        return dataclasses.replace(inputs, overrides=overrides)
    settings = dataclasses.replace(inputs.settings, callback=callback)
    return dataclasses.replace(inputs, settings=settings, overrides=overrides)


# --- validation -----------------------------------------------------------------------------


def _plain(value):
    """Numpy scalars as Python ones, for clean pickling and cells."""
    return value.item() if hasattr(value, "item") and not isinstance(value, str) else value


def _grid(scenario, frequencies, params, cycles, design) -> tuple[list[str], list[SweepPoint]]:
    """Validate the whole grid; return the parameter names and the points, each with its run's
    inputs (checked: the ValueError a point's run would raise comes now, naming the point) and
    its run key."""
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
        if name not in override_names():
            try:
                RobotDesign.resolve(name)  # a unique leaf name of the design (bias_m) is fine
            except ValueError:
                raise unknown_override("param", name) from None
        values = params[name]
        if isinstance(values, str | bytes) or not isinstance(values, Iterable):
            raise ValueError(f"param {name}={values!r} must be a non-empty list of values")
        value_lists[name] = [_plain(v) for v in values]
        if not value_lists[name]:
            raise ValueError(f"param {name}={values!r} must be a non-empty list of values")
    if (
        cycles is not None
        and cycles != "auto"
        and (isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 2)
    ):
        raise ValueError(f"cycles={cycles!r} must be an integer >= 2 or 'auto' (the first cycle is left out)")
    point_cycles = "auto" if cycles is None else cycles
    points, seen = [], set()
    for f in frequencies:
        for combo in itertools.product(*(value_lists[n] for n in names)):
            point = dict(zip(names, combo, strict=True))
            place = point_key(scenario, f, point)
            if place in seen:
                continue
            seen.add(place)
            try:
                inputs = run_inputs(scenario, frequency=float(f), design=design, overrides=point)
            except ValueError as error:
                where = ", ".join(f"{k}={v!r}" for k, v in point.items())
                raise ValueError(
                    f"sweep point frequency={f!r} Hz{', ' + where if where else ''}: {error}"
                ) from None
            key = run_key(scenario, float(f), point, point_cycles, design)
            points.append(SweepPoint(float(f), point, point_cycles, inputs, key))
    return names, points


# --- the sweep ------------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepResult:
    """What a sweep did: ``rows`` of the whole grid (grid order), points ``ran`` now, ``skipped``
    (already in the CSV with their key), ``failed`` (rows of the grid that
    :func:`~bistable_robot.studies.sweep_store.is_failed`), ``wall_s`` (s), paths."""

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
    design=None,
) -> SweepResult:
    """:func:`run_sweep`, returning a :class:`SweepResult` (counts and paths) instead of the rows."""
    from tqdm import tqdm

    started = time.perf_counter()
    output = _checked_output(output)
    _check_workers(workers, executor)
    names, points = _grid(scenario, frequencies, params, cycles, design)
    store = SweepStore(output, names)
    wanted = {p.key for p in points}
    done = {r["run_key"]: r for r in store.rows if r["run_key"] in wanted}
    # Longest first: the slow low-frequency points do not end up alone on one core at the end.
    todo = sorted((p for p in points if p.key not in done), key=lambda p: -p.most_simulated_s)
    own = executor is None and bool(todo)
    if own:
        executor = default_executor(min(workers or os.cpu_count() or 1, len(todo)))
    # disable=None: drawn on a terminal only, never into a log file.
    bar = tqdm(total=len(todo), desc=f"sweep {scenario}", unit="point", disable=None if progress else True)
    sent = _Sent(store, done, bar)
    try:
        for point in todo:
            sent.submit(executor, scenario, point)
        sent.record_the_rest()
    except BaseException:
        sent.keep_the_finished()
        if own:
            stop_executor(executor)
            own = False
        raise
    finally:
        bar.close()
        sent.cancel()
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
    rows = [done[p.key] for p in points]
    png = plot_sweep(output) if plot else None
    return SweepResult(
        rows=rows,
        ran=len(todo),
        skipped=len(points) - len(todo),
        failed=sum(1 for r in rows if is_failed(r)),
        wall_s=time.perf_counter() - started,
        csv_path=output,
        png_path=png,
    )


def _checked_output(output) -> Path:
    """``output`` as a path, once it is a writable ``.csv`` in an existing folder."""
    output = Path(output)
    if output.suffix.lower() != ".csv":
        raise ValueError(f"output={str(output)!r} is not allowed; it must be a file name ending in .csv")
    check_writable(output, "output")
    return output


def _check_workers(workers, executor) -> None:
    """``workers``: None, or a size (an integer >= 1) of the default executor."""
    if workers is not None:
        if executor is not None:
            raise ValueError("workers applies to the default executor only; size your executor instead")
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers={workers!r} must be an integer >= 1")


class _Sent:
    """The points sent to an executor: each one's row goes to ``store`` (and ``done``, by run
    key) the moment its result is here, and the bar moves."""

    def __init__(self, store: SweepStore, done: dict[str, dict], bar):
        self.store, self.done, self.bar = store, done, bar
        self.keys_of: dict[cf.Future, str] = {}
        self.pending: set[cf.Future] = set()

    def submit(self, executor: cf.Executor, scenario: str, point: SweepPoint) -> None:
        future = executor.submit(run_point, scenario, point)
        self.keys_of[future] = point.key
        self.pending.add(future)
        # Rows of points already finished go out now: an executor that runs calls at submit
        # (SerialExecutor) would otherwise write nothing until the end.
        for finished in [p for p in self.pending if p.done()]:
            self.record(finished)

    def record(self, future: cf.Future) -> None:
        self.pending.discard(future)
        row = future.result() | {
            "run_key": self.keys_of[future]
        }  # a ValueError or a crashed worker stops here
        self.store.add(row)
        self.done[row["run_key"]] = row
        self.bar.update()

    def record_the_rest(self) -> None:
        """Wait for every point still out, recording each as it finishes."""
        for future in cf.as_completed(list(self.pending)):
            self.record(future)

    def keep_the_finished(self) -> None:
        """Stopped (Ctrl-C, a crashed worker): the points whose result is already here are kept
        too; a second failure while keeping them must not hide the first."""
        for future in [p for p in self.pending if p.done() and not p.cancelled() and p.exception() is None]:
            with contextlib.suppress(Exception):
                self.record(future)

    def cancel(self) -> None:
        """Cancel every point not yet started."""
        for future in self.keys_of:
            future.cancel()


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
    design=None,
) -> list[dict]:
    """Run ``simulate(scenario)`` over ``frequencies x product(params values)`` and write a CSV and a PNG.

    Args:
        scenario: A name of :data:`~bistable_robot.model.scenes.SCENARIOS`.
        frequencies: Gait frequencies (Hz), each finite and > 0.
        params: Override name (a design field, dotted or a unique leaf name, a
            :class:`~bistable_robot.model.scenes.SimSettings` or gait field) -> list of values, e.g.
            ``{"mechanism.link_width_m": [3e-4, 4e-4]}`` or ``{"bias_m": [0.004, 0.0045]}``
            (m); None for frequency alone.
        output: Path of the ``.csv``, in an existing writable folder (checked first). Its rows
            are kept; a point whose :func:`~bistable_robot.studies.sweep_store.run_key` is in it is
            skipped, one with a stale row runs again and its new row replaces the stale one. The
            PNG is written next to it (same stem).
        executor: Any :class:`concurrent.futures.Executor` (Dask ``client.get_executor()``, loky,
            :class:`SerialExecutor`); it is not shut down. Default :func:`default_executor`.
        workers: Processes of the default executor (default ``os.cpu_count()``).
        cycles: Cycles per point (>= 2, the first left out), or ``"auto"`` (the default): until two
            successive strides agree, at most :func:`default_cycles`.
        progress: Show a tqdm progress bar (stderr).
        design: The base :class:`~bistable_robot.model.design.RobotDesign` of every point (the
            params change it); default the calibrated design. Part of every point's run key.

    Returns:
        One dict per grid point, in grid order (frequency-major), with
        :data:`~bistable_robot.studies.sweep_store.BASE_COLUMNS`, the parameters and
        :data:`~bistable_robot.studies.sweep_store.RESULT_COLUMNS`; the points skipped come from the CSV.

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
        design=design,
    ).rows
