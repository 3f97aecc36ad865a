"""The checks a robot to be cut must pass, each with its margin: the optimiser's constraints.

Each check (:data:`CHECKS`) gives a :class:`Margin`: how far inside its limit the design is, in
SI units (negative: outside), and a dimensionless violation for the sampler (optuna's
convention: at most 0 is met), ``demand / capacity - 1`` or its like, so that every check
weighs alike. The quasi-static ones come from the design and the gait alone
(:func:`static_margins`); whether the run fell or diverged comes from the run
(:func:`run_margin`).

- ``kerf``: the drawn link width is at least the cutter's narrowest
  (``limits.min_link_width_m``).
- ``breakdown``: the actuator voltage is at most the design's
  :attr:`~bistable_robot.model.design.RobotDesign.max_sector_voltage_v` (the membrane's
  breakdown at rest, the drive's rating).
- ``bistable``: the links have two stable states, a1 and a5; the margin is the distance from
  the unstable state to a5.
- ``switches``: a Sector II step of the gait's actuator voltage drives the shuttle past the
  unstable state (:func:`~bistable_robot.physics.bidea.snap_through_voltage`, the quasi-static
  step of Fig. 6a): the margin is the voltage above the snap-through voltage. Whether it also
  switches in the run, at the gait's frequency, is ``snaps``.
- ``yield``: the links' largest edge strain over the travel
  (:func:`~bistable_robot.physics.link_strain.largest_link_strain`) is below PETG's yield
  strain (``limits.petg_yield_strain``).
- ``anchor``: the one pad that anchors the second step of the gait, the middle pad, holds the
  actuator's largest output force (:func:`~bistable_robot.physics.bidea.max_output_force` at
  the gait's voltage) plus, on a wall, the weight of the robot and its payload, by adhesion
  alone (:func:`~bistable_robot.physics.pad.tangential_capacity` with no normal load): the
  first step has the two outer pads, twice the hold, against the same force.
- ``runs``: the run neither fell nor diverged.
- ``snaps``: the shuttle snapped through the links' unstable state and back in every summarised
  cycle of the run (its ``switched``): the robot walks as a bi-stable robot, not on the
  membrane's half-stroke, which a fast gait or stiff links can leave it to.

A study may leave checks out of what is feasible (``skip_checks``); their margins are still kept.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from bistable_robot.model.design import RobotDesign
from bistable_robot.model.scenes import SCENES, RunInputs, scene_substrate
from bistable_robot.physics import bidea, pad
from bistable_robot.physics.link_strain import largest_link_strain
from bistable_robot.physics.mechanism_states import equilibria
from bistable_robot.util.errors import NoEquilibriumError, NoSolutionError

STANDARD_GRAVITY_M_S2 = 9.80665

CHECKS = {
    "kerf": ("drawn link width above the cutter's narrowest", "m"),
    "breakdown": ("actuator voltage below max_sector_voltage_v", "V"),
    "bistable": ("links bi-stable: a5 beyond the unstable state", "m"),
    "switches": ("actuator voltage above the Bi-DEA's snap-through voltage", "V"),
    "yield": ("links' largest edge strain below PETG's yield strain", "-"),
    "anchor": ("middle pad's hold above the actuator's force (and the weight on a wall)", "N"),
    "runs": ("the run neither fell nor diverged", ""),
    "snaps": ("the shuttle snapped through in every summarised cycle of the run", ""),
}
"""Check name -> (what it asks, the unit of its margin)."""


@dataclass(frozen=True)
class Margin:
    """One check of one design and gait."""

    name: str
    margin: float | None
    """How far inside the limit (SI, :data:`CHECKS` gives the unit); None where it has none."""
    violation: float
    """Dimensionless, at most 0 where the check is met (the sampler's constraint value)."""
    reason: str = ""
    """Empty where met; else one line: what failed, with the numbers."""

    @property
    def met(self) -> bool:
        return self.violation <= 0.0


def _ratio(name: str, demand: float, capacity: float, unit: str, what: str) -> Margin:
    """``capacity - demand`` as the margin and ``demand / capacity - 1`` as the violation."""
    violation = demand / capacity - 1.0
    reason = "" if violation <= 0 else f"{name}: {what} {demand:.4g} {unit} exceeds {capacity:.4g} {unit}"
    return Margin(name, capacity - demand, violation, reason)


def static_margins(scenario: str, inputs: RunInputs) -> list[Margin]:
    """Every check but ``runs``, for the design and gait of ``inputs`` in ``scenario``."""
    design, gait = inputs.design, inputs.gait
    mechanism, limits, volts = design.mechanism, design.limits, gait.actuator_voltage_v
    out = [
        _ratio("kerf", limits.min_link_width_m, mechanism.link_width_m, "m", "the cutter's narrowest link"),
        _ratio("breakdown", volts, design.max_sector_voltage_v, "V", "the actuator voltage"),
    ]
    stretch = design.assembly.axial_stretch
    try:
        states = equilibria(mechanism, axial_stretch=stretch)
    except (ValueError, NoSolutionError) as error:
        why = f"the links are not bi-stable: {' '.join(str(error).split())}"
        out += [Margin(n, None, 1.0, f"{n}: {why}") for n in ("bistable", "switches", "yield", "anchor")]
        return out
    out.append(Margin("bistable", states["a5_m"] - states["unstable_m"], -1.0))
    out.append(_switch(design, volts))
    strain = largest_link_strain(mechanism, axial_stretch=stretch, states=states).strain
    out.append(_ratio("yield", strain, limits.petg_yield_strain, "", "the links' largest edge strain"))
    out.append(_anchor(scenario, inputs))
    return out


# What the quasi-static solvers raise for a design they cannot solve: the check fails, with it.
_UNSOLVED = (ValueError, NoSolutionError, NoEquilibriumError)


@functools.lru_cache(maxsize=64)
def _snap_through_voltage(design: RobotDesign) -> float:
    """The design's snap-through voltage (V), once per design: a study that varies the gait
    alone asks it of one design every trial."""
    return bidea.snap_through_voltage(design.bidea())


def _switch(design, volts: float) -> Margin:
    try:
        snap = _snap_through_voltage(design)
    except _UNSOLVED as error:
        return Margin("switches", None, 1.0, f"switches: the Bi-DEA never snaps through: {_line(error)}")
    reason = (
        "" if snap <= volts else f"switches: the Bi-DEA snaps through at {snap:.4g} V, above {volts:.4g} V"
    )
    return Margin("switches", volts - snap, snap / volts - 1.0, reason)


def _line(error: Exception) -> str:
    return " ".join(str(error).split())


def _anchor(scenario: str, inputs: RunInputs) -> Margin:
    design, gait = inputs.design, inputs.gait
    substrate = scene_substrate(scenario)
    hold = float(
        pad.tangential_capacity(
            gait.pad_voltage_v, design.substrates.substrate(substrate), design.pads_on(substrate)
        )
    )
    try:
        force = bidea.max_output_force(design.bidea(), gait.actuator_voltage_v)[0]
    except _UNSOLVED as error:  # the membrane cannot hold the voltage: breakdown says so too
        return Margin("anchor", None, 1.0, f"anchor: no output force at this voltage: {_line(error)}")
    scene = SCENES[scenario]
    if scene.vertical:
        mass = design.bodies.robot_mass_kg + (design.scene.payload_mass_kg if scene.payload else 0.0)
        force += mass * STANDARD_GRAVITY_M_S2
    return _ratio("anchor", force, hold, "N", "the force on the middle pad")


def snap_margin(row: dict) -> Margin:
    """``snaps`` from a run's row: its ``switched`` (no margin, met or not)."""
    if row.get("switched"):
        return Margin("snaps", None, -1.0)
    if row.get("switched") is None:
        return Margin("snaps", None, 1.0, "snaps: no summarised cycle to tell")
    return Margin("snaps", None, 1.0, "snaps: the shuttle did not snap through in every summarised cycle")


def run_margin(row: dict) -> Margin:
    """``runs`` from a run's row (:func:`~bistable_robot.studies.sweep.run_point`'s)."""
    if row.get("error"):
        return Margin("runs", None, 1.0, f"runs: the simulation diverged: {row['error']}")
    if row.get("fell"):
        at = row.get("fell_at_s")
        return Margin("runs", None, 1.0, f"runs: the robot fell{f' at {at:g} s' if at is not None else ''}")
    return Margin("runs", None, -1.0)
