"""The Bi-DEA: the pre-stretched membrane of :mod:`bistable_robot.dea` bonded on the mechanism.

Assembly. The paper cuts the mechanism as-cut in its stable state a1 (d = 0), switches the
shuttle by hand to the other stable state a5 and bonds it onto the pre-stretched membrane
(Section III-A, Fig. 3d). So by default (``bonded_state="a5"``) the membrane is neutral, both
sectors at the pre-stretch and network B relaxed, with the shuttle at ``d = a5`` of the
mechanism; ``bonded_state="a1"`` bonds it in the as-cut state instead, for comparison.

Coordinates. ``u`` is the actuator coordinate of :mod:`bistable_robot.dea`: shuttle
displacement from the bonded position, positive the way Sector II pushes. Sector II is the
sector that drives the shuttle out of the bonded state toward the other stable state, so

    bonded at a5:  d = a5 - u   (Sector II pushes back toward the as-cut state a1)
    bonded at a1:  d = u

and the links resist ``+u`` with ``s F_M(d)``, ``s = -1`` bonded at a5 and ``+1`` at a1
(``F_M`` resists motion toward a5). The shuttle centre sits at ``p(d) = d - h`` from the frame
centre along the ``d`` axis (it is cut ``h`` off centre), which sets the sector lengths.

Where the links leave the lookup's range (an inextensible link cannot lengthen its chord
past the as-cut length; with axial stretch the table ends at ``-h/2`` and ``5h/2``) the
mechanism acts as a rigid stop: the resisting force is :data:`STOP_FORCE_N`.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import brentq

from bistable_robot import dea
from bistable_robot._checks import require_positive
from bistable_robot.dea import DEAGeometry
from bistable_robot.elastomer import Elastomer
from bistable_robot.mechanism import MechanismLookup, MechanismParams, bias_too_small_message, equilibria

STOP_FORCE_N = 1e3
"""Force (N) the mechanism resists with where its links run out of travel: a rigid stop."""

BONDED_STATES = ("a1", "a5")


@dataclass(frozen=True)
class BiDEA:
    """A Bi-DEA: mechanism, membrane and how they were assembled.

    Attributes:
        mechanism: The bi-stable mechanism.
        material: The elastomer.
        geometry: The actuator geometry; its ``bonded_offset_m`` is replaced by the offset the
            mechanism's bonded state implies (see :attr:`membrane_geometry`).
        bonded_state: ``"a5"`` (the paper's fabrication) or ``"a1"``.
        axial_stretch: Links with axial stiffness (continuous force at a1; default) or
            inextensible.
        lookup_points: Nodes of the links' force table (:class:`MechanismLookup`).
        lookup_interpolation: How the table joins its nodes, ``"cubic"`` or ``"linear"``.
    """

    mechanism: MechanismParams
    material: Elastomer = field(default_factory=Elastomer)
    geometry: DEAGeometry = field(default_factory=DEAGeometry)
    bonded_state: str = "a5"
    axial_stretch: bool = True
    lookup_points: int = 100
    lookup_interpolation: str = "cubic"

    def __post_init__(self):
        if isinstance(self.lookup_points, bool) or int(self.lookup_points) != self.lookup_points:
            raise ValueError(f"lookup_points={self.lookup_points!r} must be an integer >= 10")
        if self.lookup_points < 10:
            raise ValueError(f"lookup_points={self.lookup_points!r} must be an integer >= 10")
        if self.bonded_state not in BONDED_STATES:
            raise ValueError(f"bonded_state={self.bonded_state!r} is unknown; allowed: {list(BONDED_STATES)}")

    # Cached on the instance: the quasi-static solvers ask for these at every grid point.
    @functools.cached_property
    def lookup(self) -> MechanismLookup:
        """The mechanism's force table (built once per parameter set)."""
        return MechanismLookup.build(
            self.mechanism,
            points=self.lookup_points,
            axial_stretch=self.axial_stretch,
            interpolation=self.lookup_interpolation,
        )

    @functools.cached_property
    def equilibria(self) -> dict:
        """Stable and unstable states of the mechanism alone (see ``mechanism.equilibria``)."""
        return _equilibria(self.mechanism, self.axial_stretch)

    @property
    def bonded_displacement_m(self) -> float:
        """Mechanism displacement ``d`` (m) at which the membrane is neutral."""
        return self.equilibria["a5_m" if self.bonded_state == "a5" else "a1_m"]

    @property
    def direction(self) -> float:
        """``dd/du``: -1 bonded at a5, +1 bonded at a1."""
        return -1.0 if self.bonded_state == "a5" else 1.0

    @property
    def membrane_geometry(self) -> DEAGeometry:
        """The actuator geometry with the shuttle where the bonded state puts it.

        The ``+u`` direction is ``direction`` times the ``d`` axis; the offset toward Sector I
        (the ``+u`` side) is therefore ``direction * p(d_bonded)`` with ``p(d) = d - h``.
        """
        offset = self.direction * (self.bonded_displacement_m - self.mechanism.bias_m)
        return replace(self.geometry, bonded_offset_m=offset)

    def mechanism_displacement(self, u):
        """Mechanism displacement ``d`` (m, from a1 toward a5) at actuator displacement ``u`` (m)."""
        return self.bonded_displacement_m + self.direction * np.asarray(u, dtype=float)

    def resisting_force(self, u: float) -> float:
        """Force (N) with which the links resist ``+u`` at actuator displacement ``u`` (m)."""
        d = self.bonded_displacement_m + self.direction * u
        low, high = self.lookup.displacement_range
        if d < low or d > high:
            return STOP_FORCE_N if u > 0 else -STOP_FORCE_N
        return self.direction * self.lookup.force(d)

    @property
    def travel_m(self) -> tuple[float, float]:
        """Actuator displacements (m) at which the links reach their stops, ``(backward, forward)``."""
        low, high = self.lookup.displacement_range
        ends = sorted(
            (
                (low - self.bonded_displacement_m) * self.direction,
                (high - self.bonded_displacement_m) * self.direction,
            )
        )
        return ends[0], ends[1]

    def travel_to_force_m(self, force_n: float) -> tuple[float, float]:
        """Actuator displacements (m), ``(backward, forward)``, at which the links, driven past
        their two outer stable states (the as-cut a1 and a5), resist with ``force_n`` (N).

        Past a1 the links are pulled in tension and past a5 they run taut; both regions are
        several kN/m stiff, so the simulator replaces them beyond this point by joint limits.
        """
        force = require_positive("force_n", force_n)
        low, high = self.lookup.displacement_range
        a5 = self.equilibria["a5_m"]
        # F_M(d) < 0 pulls the shuttle back toward a1 for d < 0; F_M > 0 past a5 resists it.
        if not (self.lookup.force(low) <= -force and self.lookup.force(high) >= force):
            raise ValueError(
                bias_too_small_message(
                    self.mechanism,
                    self.axial_stretch,
                    f"never resists with {force:g} N past its stable states within [{low:g}, {high:g}] m, "
                    "where the simulator puts its joint stops",
                    force,
                )
            )
        d_low = brentq(lambda d: self.lookup.force(d) + force, low, 0.0)
        d_high = brentq(lambda d: self.lookup.force(d) - force, a5, high)
        ends = sorted(
            (
                (d_low - self.bonded_displacement_m) * self.direction,
                (d_high - self.bonded_displacement_m) * self.direction,
            )
        )
        return ends[0], ends[1]


@functools.lru_cache(maxsize=16)
def _equilibria(mechanism: MechanismParams, axial_stretch: bool) -> dict:
    return equilibria(mechanism, axial_stretch=axial_stretch)


def _solver_kwargs(actuator: BiDEA) -> dict:
    return {"material": actuator.material, "geometry": actuator.membrane_geometry}


def step_stroke(actuator: BiDEA, voltage_v: float) -> float:
    """Shuttle travel (m) after a step of ``voltage_v`` (V) on Sector II from the bonded rest state.

    Overdamped quasi-static motion with the membrane relaxed (the long-time stroke of
    Fig. 6a); the shuttle stops at the first stable equilibrium ahead, or at the links' stop.

    Raises:
        NoEquilibriumError: pull-in or breakdown of the membrane before a stop.
    """
    return dea.step_displacement(
        voltage_v, resisting_force=actuator.resisting_force, **_solver_kwargs(actuator)
    )


def output_force(actuator: BiDEA, voltage_v: float, u):
    """Force (N) a load cell holding the shuttle at ``u`` (m) reads with Sector II at ``voltage_v`` (V).

    ``F_D(u) - F_res(u)`` with the membrane relaxed (Fig. 6c).
    """
    return dea.output_force(
        u, voltage_v, resisting_force=actuator.resisting_force, **_solver_kwargs(actuator)
    )


def max_output_force(actuator: BiDEA, voltage_v: float, *, points: int = 801) -> tuple[float, float]:
    """Largest output force (N) over the free stroke at ``voltage_v`` (V), and where (m).

    The load cell is placed at ``points`` positions from the bonded state (u = 0) to the
    free stroke ``step_stroke``: the range over which the actuator can deliver work.
    """
    stroke = step_stroke(actuator, voltage_v)
    u = np.linspace(0.0, stroke, points)
    force = output_force(actuator, voltage_v, u)
    best = int(np.argmax(force))
    return float(force[best]), float(u[best])


def settle(
    actuator: BiDEA, u_start: float, voltage_i: float, voltage_ii: float, *, points: int = 4000
) -> float:
    """Where the shuttle comes to rest (m) from ``u_start`` with the given sector voltages (V).

    Overdamped quasi-static motion with the membrane relaxed: the shuttle moves the way the
    net force pushes it until the net force changes sign (a stable equilibrium) or the links
    stop it. Used for the voltage-off state after a stroke.
    """
    kwargs = _solver_kwargs(actuator)

    def net(u):
        return float(dea.dea_force_relaxed(u, voltage_i, voltage_ii, **kwargs)) - actuator.resisting_force(u)

    start_force = net(u_start)
    if start_force == 0.0:
        return u_start
    back, forward = actuator.travel_m
    end = forward if start_force > 0 else back
    geometry = kwargs["geometry"]
    # Stay inside the membrane's travel (a sector of zero length at either end).
    end = float(np.clip(end, -0.999 * geometry.sector_length_ii_m, 0.999 * geometry.sector_length_i_m))
    grid = np.linspace(u_start, end, points)
    sign = np.sign(start_force)
    for a, b in itertools.pairwise(grid):
        if np.sign(net(b)) != sign:
            return float(brentq(net, a, b, xtol=1e-12))
    return float(end)


def snap_through_voltage(actuator: BiDEA, *, scan_step_v: float = 100.0, rtol: float = 1e-5) -> float:
    """Lowest Sector II step voltage (V) that drives the shuttle past the mechanism's centre.

    Below it, the quasi-static equilibrium nearest the bonded state survives and the shuttle
    stops before the unstable centre; at it, that equilibrium and the barrier's unstable one
    merge (a fold: the net force touches zero) and the shuttle snaps through. Bracketed by a
    scan in steps of ``scan_step_v``, then bisected on :func:`step_stroke`.

    Raises:
        NoEquilibriumError: ``reason="pull-in"`` (or ``"breakdown"``) if the membrane loses
            its equilibrium before it drives the shuttle past the centre: this design has no
            snap-through.
    """
    u_centre = (actuator.equilibria["unstable_m"] - actuator.bonded_displacement_m) * actuator.direction

    def passes(voltage: float) -> bool:
        return step_stroke(actuator, voltage) > u_centre

    v_low = 0.0
    while not passes(v_low + scan_step_v):  # NoEquilibriumError ends the scan: no snap-through
        v_low += scan_step_v
    v_high = v_low + scan_step_v
    while v_high - v_low > rtol * v_high:
        middle = 0.5 * (v_low + v_high)
        if passes(middle):
            v_high = middle
        else:
            v_low = middle
    return v_high
