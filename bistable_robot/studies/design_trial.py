"""One trial of a design study: its run (or runs, over the cut's tolerance), its checks, its
objectives, bounded in time.

:func:`evaluate` takes the varied values of one trial, builds its run's inputs with
:func:`~bistable_robot.model.scenes.run_inputs` (the one check), runs it as a sweep runs a point
(:func:`~bistable_robot.studies.sweep.run_point`: the compiled law, ``cycles`` as asked) and
checks it (:mod:`bistable_robot.studies.design_checks`). A robust trial runs the design at
several link widths across the cut's tolerance (``limits.cut_tolerance_m`` either way) and
takes the mean or the worst speed, and the worst of every check: a design that only works at
its nominal width is not one to cut.

:func:`time_limit` bounds a trial's wall time: a trial that hangs is stopped and recorded as
failed, with the reason, and the study goes on.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from bistable_robot.model.design import RobotDesign
from bistable_robot.model.scenes import run_inputs
from bistable_robot.studies.design_checks import CHECKS, Margin, run_margin, snap_margin, static_margins
from bistable_robot.studies.design_space import OBJECTIVES, Vary, trial_overrides
from bistable_robot.studies.sweep import SweepPoint, run_point
from bistable_robot.studies.sweep_store import run_key
from bistable_robot.util.errors import NoEquilibriumError, NoSolutionError

ROBUST_MODES = ("mean", "worst")
LINK_WIDTH = "mechanism.link_width_m"


@dataclass(frozen=True)
class TrialSpec:
    """What every trial of a study shares (picklable: worker processes get it)."""

    scenario: str
    objectives: tuple[str, ...]
    space: tuple[Vary, ...]
    fixed: Mapping[str, object]
    design: RobotDesign
    frequency_hz: float = 1.0
    """The gait frequency (Hz) where the study does not vary it."""
    cycles: int | str = "auto"
    robust: str | None = None
    """None (the nominal width only), ``"mean"`` or ``"worst"`` over the cut's tolerance."""
    robust_samples: int = 3
    timeout_s: float | None = 120.0
    """A trial's most wall time (s); None: no limit."""
    skip_checks: tuple[str, ...] = ()
    """Checks (:data:`~bistable_robot.studies.design_checks.CHECKS`) left out of what is
    feasible; their margins are still kept."""


@dataclass
class Evaluation:
    """What one trial gave."""

    objectives: dict[str, float | None]
    speed_mm_s: float | None
    """The speed the objective used: the nominal run's, or the mean or worst over the widths."""
    margins: dict[str, Margin]
    run_key: str
    speeds_mm_s: list[float | None] = field(default_factory=list)
    """Each width's speed (mm/s), in :func:`width_offsets` order (one without ``robust``)."""
    switched: bool | None = None
    """The shuttle switched in every summarised cycle of every run."""
    wall_s: float = 0.0
    skipped: tuple[str, ...] = ()
    """Checks left out of :attr:`feasible` (:attr:`TrialSpec.skip_checks`)."""

    def counts(self, check: str) -> bool:
        return check not in self.skipped

    @property
    def feasible(self) -> bool:
        return all(m.met for name, m in self.margins.items() if self.counts(name))

    @property
    def reason(self) -> str:
        """The failed checks that count, ``; `` between them (empty: feasible)."""
        return "; ".join(m.reason for name, m in self.margins.items() if not m.met and self.counts(name))


def width_offsets(spec: TrialSpec, design: RobotDesign) -> np.ndarray:
    """The link-width offsets (m) a trial runs at: 0 alone, or ``robust_samples`` evenly across
    +- ``limits.cut_tolerance_m``."""
    if spec.robust is None:
        return np.zeros(1)
    tolerance = design.limits.cut_tolerance_m
    return np.linspace(-tolerance, tolerance, spec.robust_samples)


def evaluate(spec: TrialSpec, values: Mapping[str, object]) -> Evaluation:
    """Run and check the trial whose varied values are ``values`` (by :attr:`Vary.name`)."""
    started = time.perf_counter()
    frequency, overrides = trial_overrides(spec.space, values, spec.fixed)
    frequency = spec.frequency_hz if frequency is None else frequency
    key = run_key(spec.scenario, frequency, overrides, spec.cycles, spec.design)
    try:
        nominal = run_inputs(spec.scenario, frequency=frequency, design=spec.design, overrides=overrides)
    except ValueError as error:  # a combination of values each end of whose range passed
        refused = {n: Margin(n, None, 1.0, f"{n}: inputs refused: {error}") for n in CHECKS}
        empty = dict.fromkeys(spec.objectives)
        return Evaluation(
            empty, None, refused, key, [None], None, time.perf_counter() - started, spec.skip_checks
        )
    width = nominal.design.mechanism.link_width_m
    samples = []
    for offset in width_offsets(spec, nominal.design):
        changed = overrides if offset == 0 else overrides | {LINK_WIDTH: width + float(offset)}
        samples.append(_sample(spec, frequency, changed))
    speeds = [speed for speed, _, _ in samples]
    known = [s for s in speeds if s is not None]
    if len(known) < len(speeds):
        speed = None
    elif spec.robust == "worst":
        speed = min(known)
    else:
        speed = float(np.mean(known))
    objectives = {name: OBJECTIVES[name].value(nominal, speed) for name in spec.objectives}
    switched = [s for _, s, _ in samples]
    return Evaluation(
        objectives=objectives,
        speed_mm_s=speed,
        margins=_worst([m for _, _, m in samples]),
        run_key=key,
        speeds_mm_s=speeds,
        switched=None if None in switched else all(switched),
        wall_s=time.perf_counter() - started,
        skipped=spec.skip_checks,
    )


def _sample(spec: TrialSpec, frequency: float, overrides: dict) -> tuple[float | None, bool | None, list]:
    """``(speed, switched, margins)`` of one run of the trial; a design the run's check or the
    simulator refuses gets the reason as its ``runs`` check."""
    try:
        inputs = run_inputs(spec.scenario, frequency=frequency, design=spec.design, overrides=overrides)
    except ValueError as error:
        return None, None, [Margin(n, None, 1.0, f"{n}: inputs refused: {error}") for n in CHECKS]
    margins = static_margins(spec.scenario, inputs)
    key = run_key(spec.scenario, frequency, overrides, spec.cycles, spec.design)
    point = SweepPoint(frequency, {}, spec.cycles, inputs, key)
    try:
        row = run_point(spec.scenario, point)
    except (ValueError, NoSolutionError, NoEquilibriumError) as error:
        refused = [Margin(n, None, 1.0, f"{n}: the simulator refused it: {error}") for n in ("runs", "snaps")]
        return None, None, [*margins, *refused]
    check = run_margin(row)
    speed = row.get("speed_mm_s") if check.met else None
    return speed, row.get("switched"), [*margins, check, snap_margin(row)]


def _worst(per_sample: list[list[Margin]]) -> dict[str, Margin]:
    """Each check's worst over the samples (the largest violation)."""
    worst: dict[str, Margin] = {}
    for margins in per_sample:
        for m in margins:
            if m.name not in worst or m.violation > worst[m.name].violation:
                worst[m.name] = m
    return {name: worst[name] for name in CHECKS if name in worst}


class TrialTimeout(BaseException):
    """A trial ran past its time limit. A BaseException, as KeyboardInterrupt is: code that falls
    back on any error (the compiled law's build, for one) must not take it for one and go on."""


TIMER_REPEAT_S = 0.05
"""After the limit, the timer fires again this often (s) until the trial stops."""


@contextlib.contextmanager
def time_limit(seconds: float | None):
    """Raise :class:`TrialTimeout` in this thread once ``seconds`` of wall time have passed.

    A real-time interval timer (SIGALRM): it interrupts Python between two bytecodes, so a
    trial stuck in the simulator's loop or a root finder stops within a step. An exception
    raised inside a callback that C code made (ctypes, MuJoCo's) can be swallowed there, so the
    timer fires again every :data:`TIMER_REPEAT_S` until one lands, and a body that ends after
    the limit all the same raises too. Only the main thread can take signals; elsewhere, and
    with ``seconds=None``, there is no limit.
    """
    if seconds is None or threading.current_thread() is not threading.main_thread():
        yield
        return
    fired = []

    def expire(signum, frame):
        fired.append(True)
        raise TrialTimeout(f"timed out after {seconds:g} s")

    def unraisable(info):  # a swallowed expiry is no news: the next one stops the trial
        if not isinstance(info.exc_value, TrialTimeout):
            hook(info)

    previous, hook = signal.signal(signal.SIGALRM, expire), sys.unraisablehook
    sys.unraisablehook = unraisable
    signal.setitimer(signal.ITIMER_REAL, seconds, TIMER_REPEAT_S)
    try:
        yield
    finally:
        while True:  # a signal may land while the timer is disarmed: disarm until it is
            try:
                signal.setitimer(signal.ITIMER_REAL, 0.0)
                break
            except TrialTimeout:
                pass
        signal.signal(signal.SIGALRM, previous)
        sys.unraisablehook = hook
    if fired:
        raise TrialTimeout(f"timed out after {seconds:g} s")
