"""What a design study varies and what it aims at: the fields' ranges and the objectives.

A study varies design fields (a dotted path or a unique leaf name, as ``--set`` takes them), gait
fields (:data:`~bistable_robot.model.scenes.GAIT_NAMES`) and the gait frequency
(:data:`FREQUENCY`), each between two bounds, on a linear or a log scale (:class:`Vary`,
:func:`checked_space`). A field whose value is an integer (``membrane.branch_count``) is
sampled as an integer; a switch or a name (``reverse``, ``bonded_state``) cannot be varied.

Bounds are checked before any trial runs: each end must be a value the run's own check
(:func:`~bistable_robot.model.scenes.run_inputs`) accepts with everything else at the base, and
a length whose bounds are a hundred times the base design's value or more is taken for
millimetres typed as metres and refused.

The objectives (:data:`OBJECTIVES`) are the crawl speed on the study's scene and two that a
Pareto front sets against it: the actuator voltage (lower is gentler on the membrane and the
drive) and the payload a climb carries.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from bistable_robot.model.design import RobotDesign, calibrated_design
from bistable_robot.model.scenes import (
    GAIT_NAMES,
    SCENES,
    RunInputs,
    run_inputs,
    unknown_name,
    unknown_override,
)
from bistable_robot.physics.gait import Gait
from bistable_robot.util import units

FREQUENCY = "frequency_hz"
"""The name of the gait frequency (Hz) among the varied fields."""

MM_SLIP_RATIO = 100.0
"""A length's bounds this many times the base value or more are millimetres typed as metres."""


@dataclass(frozen=True)
class Objective:
    """One thing a study maximises or minimises."""

    name: str
    direction: str
    """``"maximize"`` or ``"minimize"`` (optuna's words)."""
    unit: str
    description: str
    value: Callable[[RunInputs, float], float]
    """``value(inputs, speed_mm_s)``: the objective of a trial's run."""
    scenes: tuple[str, ...] = ()
    """The scenes it means something in (empty: all)."""


OBJECTIVES = {
    o.name: o
    for o in (
        Objective("speed", "maximize", "mm/s", "crawl speed on the scene", lambda inputs, speed: speed),
        Objective(
            "actuator_voltage",
            "minimize",
            "kV",
            "the gait's actuator voltage",
            lambda inputs, speed: inputs.gait.actuator_voltage_v / 1e3,
        ),
        Objective(
            "payload",
            "maximize",
            "g",
            "the mass the climber carries (scene.payload_mass_kg)",
            lambda inputs, speed: inputs.design.scene.payload_mass_kg * 1e3,
            scenes=tuple(n for n, s in SCENES.items() if s.payload),
        ),
    )
}
"""The objectives by name."""


def checked_objectives(names, scenario: str) -> tuple[Objective, ...]:
    """``names`` (a name, a comma-separated list or a sequence of one or two) as objectives.

    Raises:
        ValueError: An unknown name, none or more than two, one given twice, or one that means
            nothing in ``scenario`` (the payload on a scene without one).
    """
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",")]
    names = list(names)
    if not 1 <= len(names) <= 2 or len(set(names)) != len(names):
        raise ValueError(
            f"objective={','.join(map(str, names))!r}: give one objective, or two different ones"
        )
    chosen = []
    for name in names:
        if name not in OBJECTIVES:
            raise unknown_name("objective", name, OBJECTIVES)
        objective = OBJECTIVES[name]
        if objective.scenes and scenario not in objective.scenes:
            raise ValueError(
                f"objective={name!r} means nothing in scenario {scenario!r}: only in "
                f"{', '.join(objective.scenes)}"
            )
        chosen.append(objective)
    return tuple(chosen)


@dataclass(frozen=True)
class Vary:
    """One varied field and its range."""

    name: str
    """As given (a leaf name such as ``link_width_m`` stays so: it names the trial's parameter)."""
    key: str
    """What it sets: :data:`FREQUENCY`, a gait field or a design field's dotted path."""
    low: float
    high: float
    log: bool = False
    integer: bool = False

    def describe(self) -> str:
        """``name=low:high[:log]``, as ``--vary`` takes it."""
        return f"{self.name}={self.low!r}:{self.high!r}{':log' if self.log else ''}"


def _kind(name: str, design: RobotDesign) -> tuple[str, object]:
    """``(key, base value)`` of a field a study may vary."""
    if name == FREQUENCY:
        return FREQUENCY, 1.0
    if name in GAIT_NAMES:
        return name, next(f.default for f in dataclasses.fields(Gait) if f.name == name)
    try:
        path = RobotDesign.resolve(name)
    except ValueError:
        raise unknown_override("vary", name) from None
    return path, design.get(path)


def checked_space(
    scenario: str,
    vary: Mapping[str, tuple],
    *,
    design: RobotDesign | None = None,
    fixed: Mapping[str, object] | None = None,
    frequency_hz: float = 1.0,
) -> tuple[Vary, ...]:
    """The varied fields, each range checked (see the module docstring).

    Args:
        scenario: The study's scene.
        vary: ``{name: (low, high)}`` or ``(low, high, "log")`` (SI units).
        design: The base design (default the calibrated one).
        fixed: The overrides every trial shares (``--set``).
        frequency_hz: The gait frequency (Hz) where it is not varied.

    Raises:
        ValueError: One line naming the field: unknown, a switch or a name, ``low >= high``, a
            log range that is not positive, integer bounds that are not integers, an end the
            run's check refuses, or millimetres typed as metres.
    """
    design = calibrated_design() if design is None else design
    fixed = dict(fixed or {})
    if not vary:
        raise ValueError("vary={}: give at least one field to vary (--vary FIELD=LOW:HIGH)")
    space, seen = [], {}
    for name, spec in vary.items():
        key, base = _kind(name, design)
        if key in seen or any(_same_field(key, other) for other in fixed):
            raise ValueError(
                f"vary {name}: {key} is given twice (varied as {seen.get(key, name)!r} or fixed)"
            )
        seen[key] = name
        item = _one_range(name, key, base, spec)
        for end in (item.low, item.high):
            _check_end(scenario, item, end, design, fixed, frequency_hz)
        space.append(item)
    return tuple(space)


def _same_field(key: str, override: str) -> bool:
    if override == key:
        return True
    try:
        return RobotDesign.resolve(override) == key
    except ValueError:
        return False


def _one_range(name: str, key: str, base, spec) -> Vary:
    """A :class:`Vary` from ``spec`` = ``(low, high[, "log"])``, checked on its own."""
    if isinstance(spec, str | bytes) or not isinstance(spec, tuple | list) or len(spec) not in (2, 3):
        raise ValueError(f"vary {name}={spec!r} must be (low, high) or (low, high, 'log')")
    shown = f"vary {name}={':'.join(str(part) for part in spec)}"
    if isinstance(base, bool) or not isinstance(base, numbers.Real):
        raise ValueError(
            f"vary {name}: {key} is a switch or a name ({base!r}), not a number; fix it with --set"
        )
    low, high, *scale = spec
    if scale and scale[0] != "log":
        raise ValueError(f"{shown}: the third element may only be 'log'")
    for end in (low, high):
        if isinstance(end, bool) or not isinstance(end, numbers.Real) or not math.isfinite(end):
            raise ValueError(f"{shown}: the bounds must be finite numbers")
    if low >= high:
        raise ValueError(f"{shown}: LOW={low!r} must be below HIGH={high!r}")
    log, integer = bool(scale), type(base) is int
    if log and low <= 0:
        raise ValueError(f"{shown}: a log range needs LOW > 0")
    if integer and (float(low) != int(low) or float(high) != int(high)):
        raise ValueError(f"{shown}: {key} is an integer; give integer bounds")
    if units.suffix_unit(key) == "m" and base and float(low) >= MM_SLIP_RATIO * abs(base):
        raise ValueError(
            f"{shown} looks like millimetres: {key} is in m (the base design's is {base:g} m); write "
            f"{name}={low:g}mm:{high:g}mm or in metres ({low * 1e-3:g}:{high * 1e-3:g})"
        )
    cast = int if integer else float
    return Vary(name=name, key=key, low=cast(low), high=cast(high), log=log, integer=integer)


def _check_end(scenario: str, item: Vary, end, design: RobotDesign, fixed: dict, frequency_hz: float) -> None:
    """Raise, naming the field, if a run with ``item`` at ``end`` (the rest at the base) is refused."""
    try:
        if item.key == FREQUENCY:
            run_inputs(scenario, frequency=float(end), design=design, overrides=fixed)
        else:
            run_inputs(scenario, frequency=frequency_hz, design=design, overrides=fixed | {item.key: end})
    except ValueError as error:
        raise ValueError(f"vary {item.describe()}: at {end!r}: {error}") from None


def trial_overrides(space: tuple[Vary, ...], values: Mapping[str, object], fixed: Mapping[str, object]):
    """``(frequency_hz or None, overrides)`` of a trial whose varied values are ``values`` (by
    :attr:`Vary.name`): the fixed overrides with the varied ones added, the frequency apart."""
    overrides = dict(fixed)
    frequency = None
    for item in space:
        if item.key == FREQUENCY:
            frequency = float(values[item.name])
        else:
            overrides[item.key] = values[item.name]
    return frequency, overrides
