"""The validation table: one row per quantitative claim of the paper, simulated and compared.

Every number is measured on the MuJoCo model where the paper measured a device (the benches of
:mod:`bistable_robot.sim.benches` for Figs. 4b and 6, the crawl scenes for Figs. 10-11), and taken
from the pad law where the paper's datum is the pad's own drag test (Fig. 8: the contact
implements ``mu (N + F_EA)`` exactly, tested in ``tests/sim/test_models.py``).

A row's ``kind`` (:data:`KINDS`) says what its outcome is evidence of:

* ``calibration``: a parameter was fitted to its datum (:data:`bistable_robot.studies.calibration.DATA`);
  meeting it shows the fit worked, nothing more;
* ``prediction``: a number of the paper no parameter was fitted to;
* ``trend``: a qualitative claim, decided by the simulation;
* ``construction``: a claim whose outcome follows from fitted or prior values without the
  simulation deciding anything (the row says what fixes it, ``decided_by``); never counted as
  evidence;
* ``demonstration``: a scene that shows a capability and cannot fail by construction (the
  row says why, ``decided_by``).

The paper's numbers are read from :mod:`bistable_robot.studies.paper`. ``passed``: a calibration row
within :data:`CALIBRATION_TOLERANCE` of its datum (the fit is quasi-static; the bench adds
dynamics), a prediction within :data:`PREDICTION_TOLERANCE`, any other row if its claim holds.
:func:`summary` counts each kind apart. Nothing here is tuned.

The work is a set of independent runs (:data:`RUNS`), done in parallel by any
``concurrent.futures.Executor``; rows are then built from their results.
"""

from __future__ import annotations

import inspect
import itertools
import math
import os
from collections.abc import Callable, Iterable
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass

import numpy as np

from bistable_robot.model.design import calibrated_design
from bistable_robot.physics import pad
from bistable_robot.sim import benches
from bistable_robot.studies.bench import PAD_VOLTAGE_V
from bistable_robot.studies.calibration import DATA, crawl_cycles
from bistable_robot.studies.paper import number

CALIBRATION_TOLERANCE = 0.03
"""Largest relative error (-) of a calibration row that passes."""
PREDICTION_TOLERANCE = 0.25
"""Largest relative error (-) of a prediction row that passes: the paper's own spread (its
model over-predicts its mechanism, Fig. 4b) is of this order."""

DEAS = {"idea": None, "h4": 4e-3, "h4.5": 4.5e-3}
"""The three actuators of Fig. 6: I-DEA (no links) and the Bi-DEAs with h = 4 and 4.5 mm."""
STEP_VOLTAGES_V = (1000.0, 2000.0, 3000.0, 4000.0)
HELD_DISPLACEMENTS_M = tuple(np.round(np.arange(0.0, 4.01e-3, 0.5e-3), 6))
"""Load-cell positions (m) of the Fig. 6c held-force runs; the quasi-static curves of
:mod:`~bistable_robot.studies.fig6c_readings` are read at the same ones."""
WAVE_FREQUENCIES_HZ = (0.1, 0.5, 1.0, 2.0)
CRAWL_FREQUENCIES_HZ = (0.1, 0.5, 1.0, 2.0)
GAP_FREQUENCY_HZ, GAP_CYCLES = 0.5, 32
"""The gap run: the frequency at which this model crawls fastest on acrylic (about 3.8 mm a
cycle, with acrylic's own pad release time) and enough cycles for the 83 mm of travel that
take the whole robot through the section, with a margin of about 40 %."""
PAYLOAD_FREQUENCY_HZ = 0.5


def _crawl(
    scenario: str, frequency: float, cycles: int | None = None, design=None, settings: dict | None = None
) -> dict:
    from bistable_robot.model.scenes import study_callback
    from bistable_robot.sim.rollout import simulate
    from bistable_robot.util.errors import SimulationError

    cycles = cycles or crawl_cycles(frequency)
    overrides = {"callback": study_callback()} | (settings or {})
    summary = simulate(scenario, frequency=frequency, cycles=cycles, design=design, **overrides).summary
    if summary["fell"]:  # no speed to compare: the table must not go on without it
        raise SimulationError(
            f"{scenario} at {frequency:g} Hz: {summary['fell_reason']} at t={summary['fell_at_s']:.6g} s"
        )
    return summary


def _drag(bias_m: float, design=None) -> dict:
    d, force = benches.mechanism_drag(bias_m, design=design)
    return {"d_m": d.tolist(), "force_n": force.tolist()}


def _pad_capacity(surface: str, design=None) -> float:
    """The pad law's tangential capacity (N) at 2.5 kV under the pad's own weight, as the
    paper's drag test of Fig. 8 pressed it."""
    design = calibrated_design() if design is None else design
    weight = design.pads.mass_kg * 9.81
    surface = design.substrates.substrate(surface)
    return float(pad.tangential_capacity(PAD_VOLTAGE_V, surface, design.pads, weight))


def run_specs(design=None, settings: dict | None = None) -> dict[tuple, tuple[Callable, tuple, dict]]:
    """Every independent run for ``design`` (default the calibrated one): key -> (function,
    arguments, keyword arguments). ``settings``: numerical settings of the crawls
    (:class:`~bistable_robot.model.scenes.SimSettings` fields, e.g. ``coarse_timestep``)."""
    runs: dict[tuple, tuple[Callable, tuple, dict]] = {}
    kw = {"design": design}
    crawl_kw = kw | {"settings": dict(settings)} if settings else kw
    for (name, bias), volts in itertools.product(DEAS.items(), STEP_VOLTAGES_V):
        runs["stroke", name, volts] = (benches.free_stroke, (bias, volts), kw)
    for (name, bias), u in itertools.product(DEAS.items(), HELD_DISPLACEMENTS_M):
        runs["held", name, u] = (benches.held_force, (bias, u), kw)
    for (name, bias), f in itertools.product(DEAS.items(), WAVE_FREQUENCIES_HZ):
        runs["wave", name, f] = (benches.square_wave_amplitude, (bias, f), kw)
    for scenario, f in itertools.product(
        ("horizontal-paper", "horizontal-acrylic", "vertical-acrylic"), CRAWL_FREQUENCIES_HZ
    ):
        runs["crawl", scenario, f] = (_crawl, (scenario, f), crawl_kw)
    runs["crawl", "gap-acrylic", GAP_FREQUENCY_HZ] = (
        _crawl,
        ("gap-acrylic", GAP_FREQUENCY_HZ, GAP_CYCLES),
        crawl_kw,
    )
    runs["crawl", "vertical-acrylic-payload", PAYLOAD_FREQUENCY_HZ] = (
        _crawl,
        ("vertical-acrylic-payload", PAYLOAD_FREQUENCY_HZ),
        crawl_kw,
    )
    for name in ("h4", "h4.5"):
        runs["drag", name] = (_drag, (DEAS[name],), kw)
    for surface in ("paper", "acrylic"):
        runs["pad", surface] = (_pad_capacity, (surface,), kw)
    return runs


RUNS = run_specs()


def _default(function: Callable, name: str):
    """The default of ``function``'s argument ``name``: read, not copied, so it follows the bench."""
    return inspect.signature(function).parameters[name].default


def _simulated_s(key: tuple) -> float:
    """About how long (s) the run ``key`` of :func:`run_specs` simulates: the order in which
    :func:`run_all` sends the runs out, which changes no result."""
    kind = key[0]
    if kind == "crawl":
        cycles = GAP_CYCLES if key[1] == "gap-acrylic" else crawl_cycles(key[2])
        return cycles / key[2]
    if kind == "wave":
        return _default(benches.square_wave_amplitude, "cycles") / key[2]
    if kind == "drag":  # about 7 mm of the links' travel, at the bench's servo speed
        return 7e-3 / _default(benches.mechanism_drag, "speed_m_s")
    return 5.0 if kind in ("stroke", "held") else 0.0  # a few seconds to settle; the pad law none


def call_run(item: tuple[Callable, tuple, dict]):
    """Do one run of :func:`run_specs` (top level, so that a process pool can send it)."""
    function, args, kwargs = item
    return function(*args, **kwargs)


@dataclass(frozen=True)
class Row:
    """One claim of the paper: which runs it needs and how to read them into ``sim``."""

    id: str
    quantity: str
    unit: str
    paper: float | None
    needs: Callable[[], Iterable[tuple]]
    read: Callable[[dict], float | bool]
    scale: float = 1.0
    """``sim`` in the row's unit is ``read(...) * scale``."""
    decided_by: str = ""
    """For a ``construction`` or ``demonstration`` row: what fixes its outcome."""
    demonstration: bool = False

    @property
    def kind(self) -> str:
        if self.paper is not None:
            return "calibration" if self.id in CALIBRATION_ROWS else "prediction"
        if self.demonstration:
            return "demonstration"
        return "construction" if self.decided_by else "trend"


KINDS = ("calibration", "prediction", "trend", "construction", "demonstration")
"""Every row kind, in the order :func:`summary` counts them (see the module docstring)."""


CALIBRATION_ROWS = {
    "idea_stroke_4kv": "idea_stroke_4kv",
    "bidea_stroke_4kv_h4": "bidea_stroke_4kv_h4",
    "idea_max_force": "idea_max_force_4kv",
    "ea_force_paper_2.5kv": "ea_force_paper_2.5kv",
    "ea_force_acrylic_2.5kv": "ea_force_acrylic_2.5kv",
    "speed_horizontal_paper_1hz": "speed_horizontal_paper_1hz",
}
"""Row id -> the calibration datum fitted to it (calibration.DATA)."""


def _held_curve(r: dict, name: str) -> np.ndarray:
    return np.array([r["held", name, u] for u in HELD_DISPLACEMENTS_M])


def _held_needs(*names):
    return lambda: [("held", n, u) for n in names for u in HELD_DISPLACEMENTS_M]


def _wave(r: dict, name: str) -> np.ndarray:
    return np.array([r["wave", name, f] for f in WAVE_FREQUENCIES_HZ])


def _stroke_needs():
    return list(itertools.product(["stroke"], DEAS, STEP_VOLTAGES_V))


def _wave_needs():
    return [("wave", n, f) for n in DEAS for f in WAVE_FREQUENCIES_HZ]


def _speeds(r: dict, scenario: str) -> np.ndarray:
    return np.array([r["crawl", scenario, f]["speed_mm_s"] for f in CRAWL_FREQUENCIES_HZ])


def _crawl_needs(*scenarios):
    return lambda: [("crawl", s, f) for s in scenarios for f in CRAWL_FREQUENCIES_HZ]


def _amplitude_falls(r: dict) -> bool:
    return all(np.all(np.diff(_wave(r, n)) < 0.0) for n in DEAS)


def _largest_at(r: dict, name: str, frequencies: tuple[float, ...]) -> bool:
    return all(max(DEAS, key=lambda n: r["wave", n, f]) == name for f in frequencies)


def _linear(r: dict) -> bool:
    force = _held_curve(r, "idea")
    u = np.array(HELD_DISPLACEMENTS_M)
    keep = force > 0.0
    fit = np.polyfit(u[keep], force[keep], 1)
    residual = force[keep] - np.polyval(fit, u[keep])
    r2 = 1.0 - np.sum(residual**2) / np.sum((force[keep] - force[keep].mean()) ** 2)
    return bool(fit[0] < 0.0 and r2 >= 0.99)


def _rises_after_1mm(r: dict) -> bool:
    u = np.array(HELD_DISPLACEMENTS_M)
    return all(np.max(_held_curve(r, n)[u > 1e-3]) > _held_curve(r, n)[0] for n in ("h4", "h4.5"))


def _blocked_similar(r: dict) -> bool:
    blocked = np.array([r["held", n, 0.0] for n in DEAS])
    return bool(np.ptp(blocked) <= 0.10 * np.mean(blocked))


def _mechanism_peak_and_a5(r: dict, name: str) -> tuple[float, float]:
    d, force = np.array(r["drag", name]["d_m"]), np.array(r["drag", name]["force_n"])
    # a5: the zero crossing from negative to positive force after the negative peak.
    after = np.argmin(force)
    rising = np.nonzero((force[after:-1] < 0.0) & (force[after + 1 :] >= 0.0))[0]
    a5 = d[after + rising[0] + 1] if rising.size else math.nan
    return float(np.max(force)), float(a5)


def _bias_larger(r: dict) -> bool:
    (peak4, a5_4), (peak45, a5_45) = (_mechanism_peak_and_a5(r, n) for n in ("h4", "h4.5"))
    return peak45 > peak4 and a5_45 > a5_4


def _idea_ahead_below_3_5kv(r: dict) -> bool:
    below = [v for v in STEP_VOLTAGES_V if v < number("idea_ahead_below").si]
    ahead = all(r["stroke", "idea", v] > max(r["stroke", n, v] for n in ("h4", "h4.5")) for v in below)
    behind_at_4kv = all(r["stroke", n, 4000.0] > r["stroke", "idea", 4000.0] for n in ("h4", "h4.5"))
    return ahead and behind_at_4kv


def _speed_peak_1hz(r: dict) -> bool:
    v = dict(zip(CRAWL_FREQUENCIES_HZ, _speeds(r, "horizontal-paper"), strict=True))
    return v[0.1] < v[0.5] < v[1.0] and 0.7 * v[1.0] <= v[2.0] < v[1.0]


SPEED_RESOLUTION_MM_S = 1e-3
"""Speeds closer than this (mm/s, 1 um/s: contact creep) count as equal in trend comparisons."""


def _vertical_below_horizontal(r: dict) -> bool:
    # Never faster than horizontal, and slower wherever the horizontal robot moves at all.
    horizontal = _speeds(r, "horizontal-acrylic")
    gap = horizontal - _speeds(r, "vertical-acrylic")
    moving = horizontal > SPEED_RESOLUTION_MM_S
    return bool(np.all(gap > -SPEED_RESOLUTION_MM_S) and np.all(gap[moving] > SPEED_RESOLUTION_MM_S))


def _payload_climbs(r: dict) -> bool:
    run = r["crawl", "vertical-acrylic-payload", PAYLOAD_FREQUENCY_HZ]
    return run["stride_mm"] > 0.0 and not run["slid_back"]


def _gap(r: dict) -> bool:
    run = r["crawl", "gap-acrylic", GAP_FREQUENCY_HZ]
    return run["crossed"] and not run["touched_ceiling"]


PAPER = {
    key: number(key).in_unit(unit)
    for key, unit in (
        ("idea_stroke_4kv", "mm"),
        ("bidea_stroke_4kv_h4", "mm"),
        ("bidea_stroke_4kv_h4.5", "mm"),
        ("idea_max_force_4kv", "mN"),
        ("bidea_max_force_h4", "mN"),
        ("bidea_max_force_h4.5", "mN"),
        ("ea_force_paper_2.5kv", "mN"),
        ("ea_force_acrylic_2.5kv", "mN"),
        ("speed_horizontal_paper_1hz", "mm/s"),
        ("speed_vertical_acrylic_max", "mm/s"),
    )
}
"""The paper's numbers the rows compare against, in the rows' units (:mod:`bistable_robot.studies.paper`)."""

ROWS = (
    Row("idea_stroke_4kv", "I-DEA step displacement at 4 kV (Fig. 6a)", "mm", PAPER["idea_stroke_4kv"],
        lambda: [("stroke", "idea", 4000.0)], lambda r: r["stroke", "idea", 4000.0], 1e3),
    Row("bidea_stroke_4kv_h4", "Bi-DEA h = 4 mm step displacement at 4 kV (Fig. 6a)", "mm",
        PAPER["bidea_stroke_4kv_h4"],
        lambda: [("stroke", "h4", 4000.0)], lambda r: r["stroke", "h4", 4000.0], 1e3),
    Row("bidea_stroke_4kv_h4.5", "Bi-DEA h = 4.5 mm step displacement at 4 kV (Fig. 6a)", "mm",
        PAPER["bidea_stroke_4kv_h4.5"],
        lambda: [("stroke", "h4.5", 4000.0)], lambda r: r["stroke", "h4.5", 4000.0], 1e3),
    Row("idea_max_force", "I-DEA maximum output force at 4 kV (Fig. 6c)", "mN", PAPER["idea_max_force_4kv"],
        _held_needs("idea"), lambda r: np.max(_held_curve(r, "idea")), 1e3),
    Row("bidea_max_force_h4", "Bi-DEA h = 4 mm maximum output force at 4 kV (Fig. 6c)", "mN",
        PAPER["bidea_max_force_h4"],
        _held_needs("h4"), lambda r: np.max(_held_curve(r, "h4")), 1e3),
    Row("bidea_max_force_h4.5", "Bi-DEA h = 4.5 mm maximum output force at 4 kV (Fig. 6c)", "mN",
        PAPER["bidea_max_force_h4.5"],
        _held_needs("h4.5"), lambda r: np.max(_held_curve(r, "h4.5")), 1e3),
    Row("ea_force_paper_2.5kv", "EA-pad tangential force on paper at 2.5 kV (Fig. 8)", "mN",
        PAPER["ea_force_paper_2.5kv"],
        lambda: [("pad", "paper")], lambda r: r["pad", "paper"], 1e3),
    Row("ea_force_acrylic_2.5kv", "EA-pad tangential force on acrylic at 2.5 kV (Fig. 8)", "mN",
        PAPER["ea_force_acrylic_2.5kv"],
        lambda: [("pad", "acrylic")], lambda r: r["pad", "acrylic"], 1e3),
    Row("speed_horizontal_paper_1hz", "crawl speed, horizontal, paper, 1 Hz (Fig. 11)", "mm/s",
        PAPER["speed_horizontal_paper_1hz"],
        lambda: [("crawl", "horizontal-paper", 1.0)],
        lambda r: r["crawl", "horizontal-paper", 1.0]["speed_mm_s"]),
    Row("speed_vertical_acrylic_max", "largest climbing speed, vertical acrylic, 0.1-2 Hz (Sec. IV-C)",
        "mm/s", PAPER["speed_vertical_acrylic_max"], _crawl_needs("vertical-acrylic"),
        lambda r: np.max(_speeds(r, "vertical-acrylic"))),
    Row("trend_idea_ahead_below_3.5kv", "I-DEA ahead of both Bi-DEAs below 3.5 kV, behind at 4 kV (Fig. 6a)",
        "-", None, _stroke_needs, _idea_ahead_below_3_5kv),
    Row("trend_bias_larger_stroke_and_force", "h = 4.5 mm mechanism: larger peak force and a5 (Fig. 4b)",
        "-", None, lambda: [("drag", "h4"), ("drag", "h4.5")], _bias_larger),
    Row("trend_amplitude_falls_with_frequency", "amplitude falls with frequency, all three DEAs (Fig. 6b)",
        "-", None, _wave_needs, _amplitude_falls),
    Row("trend_h4_ahead_1_2hz", "h = 4 mm has the largest amplitude at 1-2 Hz (Fig. 6b)", "-", None,
        _wave_needs, lambda r: _largest_at(r, "h4", (1.0, 2.0))),
    Row("trend_h4.5_ahead_below_0.5hz", "h = 4.5 mm has the largest amplitude at 0.1-0.5 Hz (Fig. 6b)", "-",
        None, _wave_needs, lambda r: _largest_at(r, "h4.5", (0.1, 0.5))),
    Row("trend_blocked_force_similar", "blocked forces (zero displacement) within 10 % (Fig. 6c)", "-",
        None, _held_needs(*DEAS), _blocked_similar),
    Row("trend_idea_force_linear", "I-DEA force falls linearly with displacement, R^2 >= 0.99 (Fig. 6c)",
        "-", None, _held_needs("idea"), _linear),
    Row("trend_bidea_force_rises_after_1mm", "Bi-DEA force beyond 1 mm exceeds its blocked force (Fig. 6c)",
        "-", None, _held_needs("h4", "h4.5"), _rises_after_1mm),
    Row("trend_ea_paper_above_acrylic", "EA-pad holds more on paper than on acrylic (Fig. 8)", "-", None,
        lambda: [("pad", "paper"), ("pad", "acrylic")], lambda r: r["pad", "paper"] > r["pad", "acrylic"],
        decided_by="the two pad forces are calibration data: the fitted paper friction puts them in "
        "the data's order"),
    Row("trend_speed_peak_1hz", "speed rises 0.1 -> 1 Hz, 2 Hz 0-30 % lower (Fig. 11, paper)", "-", None,
        _crawl_needs("horizontal-paper"), _speed_peak_1hz),
    Row("trend_vertical_below_horizontal", "climbing slower than horizontal crawling on acrylic, 0.1-2 Hz",
        "-", None, _crawl_needs("vertical-acrylic", "horizontal-acrylic"), _vertical_below_horizontal),
    Row("gap_4mm_crossed", "crosses a 4 mm clearance without touching it (Fig. 10b)", "-", None,
        lambda: [("crawl", "gap-acrylic", GAP_FREQUENCY_HZ)], _gap, demonstration=True,
        decided_by="the ceiling is 2.8 mm above the 1.2 mm robot, which crawls flat on its pads (a fall "
        "raises before the robot could reach it); the row shows the scene runs through the section"),
    Row("payload_10g_climbs", "climbs with a 10 g payload without sliding back (Fig. 10d)", "-", None,
        lambda: [("crawl", "vertical-acrylic-payload", PAYLOAD_FREQUENCY_HZ)], _payload_climbs),
)  # fmt: skip


def row_ids() -> list[str]:
    """The ids of every row, in table order."""
    return [row.id for row in ROWS]


def check_ids(ids: Iterable[str] | None) -> list[str]:
    """``ids`` as a list (all rows if None); a ValueError names any unknown id."""
    wanted = row_ids() if ids is None else list(ids)
    unknown = sorted(set(wanted) - set(row_ids()))
    if unknown:
        raise ValueError(f"ids={unknown!r} are unknown; allowed: {row_ids()}")
    return wanted


def run_all(
    keys: Iterable[tuple], executor: Executor | None = None, progress=None, design=None, settings=None
) -> dict:
    """Results of the runs ``keys`` (see :data:`RUNS`) of ``design`` (default the calibrated
    one) under the crawls' ``settings`` (:func:`run_specs`), in parallel on ``executor``
    (default: one process per core). ``progress(done, total)`` is called as runs finish."""
    runs = RUNS if design is None and not settings else run_specs(design, settings)
    keys = list(dict.fromkeys(keys))
    owned = executor is None
    if owned:
        executor = ProcessPoolExecutor(max_workers=min(os.cpu_count() or 1, max(1, len(keys))))
    try:
        # Longest first, so that no long run starts last beside an idle worker.
        longest_first = sorted(keys, key=_simulated_s, reverse=True)
        futures = {key: executor.submit(call_run, runs[key]) for key in longest_first}
        for done, future in enumerate(as_completed(futures.values()), start=1):
            future.result()  # a failed run stops the table here
            if progress:
                progress(done, len(keys))
        return {key: futures[key].result() for key in keys}
    finally:
        if owned:
            executor.shutdown()


def validate(
    ids: Iterable[str] | None = None,
    executor: Executor | None = None,
    progress=None,
    results=None,
    design=None,
    settings: dict | None = None,
) -> list[dict]:
    """The table: one dict per row with ``id``, ``quantity``, ``unit``, ``paper``, ``sim``,
    ``kind``, ``rel_error`` (None for trends), ``passed`` and, for numeric rows, ``tolerance``.

    ``results``: the outcome of :func:`run_all` if already computed (then nothing is run).
    ``design``: the robot (default the calibrated design); a row's ``kind`` still says what the
    package's calibration fitted, whatever design is run. ``settings``: the crawls' numerical
    settings (:func:`run_specs`)."""
    wanted = check_ids(ids)
    rows = [row for row in ROWS if row.id in wanted]
    if results is None:
        needs = itertools.chain.from_iterable(row.needs() for row in rows)
        results = run_all(needs, executor, progress, design=design, settings=settings)
    table = []
    for row in rows:
        value = row.read(results)
        entry = {"id": row.id, "quantity": row.quantity, "unit": row.unit, "paper": row.paper}
        if row.paper is None:
            entry |= {"sim": bool(value), "kind": row.kind, "rel_error": None, "passed": bool(value)}
            if row.decided_by:
                entry["decided_by"] = row.decided_by
        else:
            sim = float(value) * row.scale
            rel = (sim - row.paper) / row.paper
            tolerance = CALIBRATION_TOLERANCE if row.kind == "calibration" else PREDICTION_TOLERANCE
            entry |= {
                "sim": sim,
                "kind": row.kind,
                "rel_error": rel,
                "passed": abs(rel) <= tolerance,
                "tolerance": tolerance,
            }
            if row.kind == "calibration":
                entry["datum"] = DATA[CALIBRATION_ROWS[row.id]].source
        table.append(entry)
    return table


def summary(table: list[dict]) -> str:
    """One line counting each kind apart: how many rows of it passed, of how many."""
    parts = []
    for kind in KINDS:
        rows = [r for r in table if r["kind"] == kind]
        if rows:
            passed = sum(r["passed"] for r in rows)
            note = " (not evidence)" if kind in ("construction", "demonstration") else ""
            parts.append(f"{kind} {passed}/{len(rows)} passed{note}")
    return "; ".join(parts)


def format_table(table: list[dict]) -> str:
    """The table as aligned text, one row per line, and the :func:`summary` line last."""
    lines = [f"{'id':38} {'kind':13} {'paper':>9} {'sim':>9} {'unit':5} {'error':>8}  passed"]
    for r in table:
        paper = "" if r["paper"] is None else f"{r['paper']:.4g}"
        sim = str(r["sim"]) if isinstance(r["sim"], bool) else f"{r['sim']:.4g}"
        error = "" if r["rel_error"] is None else f"{100 * r['rel_error']:+.1f}%"
        lines.append(
            f"{r['id']:38} {r['kind']:13} {paper:>9} {sim:>9} {r['unit']:5} {error:>8}  {r['passed']}"
        )
    return "\n".join([*lines, summary(table)])
