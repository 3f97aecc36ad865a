"""The crawling gait of the paper's Fig. 9c as a controller: time -> the four voltages.

One cycle of period ``T = 1 / frequency_hz`` has two steps (paper Section IV-A):

=============  ==========  ==========  ============  ==========
step           ``V_A1``    ``V_A2``    ``V_P1,3``    ``V_P2``
=============  ==========  ==========  ============  ==========
0 .. s T       0           high        high          0
s T .. T       high        0           0             high
=============  ==========  ==========  ============  ==========

with ``s = phase_split`` (0.5 in the paper). In the first step the outer pads hold the
frame while Sector II pushes the shuttle and the middle pad forward; in the second the
middle pad holds while Sector I pulls the shuttle back, which carries the frame forward.
The reverse gait swaps which pads hold in each step, so the same shuttle motion walks the
robot backward.

These are the *commanded* voltages: the converters of :mod:`bistable_robot.physics.drive` charge the
sectors and pads toward them at their current limit and bleed them off, so the voltages the
robot feels lag behind.

Any callable ``controller(time_s, state) -> Voltages`` can replace :class:`Gait`; the
simulator passes its state so that feedback controllers fit the same slot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from bistable_robot.physics.pad import PadParams
from bistable_robot.util.checks import require_bool, require_in_range, require_non_negative

PAPER_ACTUATOR_VOLTAGE_V = 4000.0
"""The paper's sector voltage (V): the gait's default and the simulator's control 1. A design's
highest is :attr:`~bistable_robot.model.design.RobotDesign.max_sector_voltage_v` (its drive's rating,
its membrane's breakdown), checked where a run is set up (``scenes.run_inputs``)."""


EDGE_TOLERANCE = 1e-9
"""Cycles (1 ns at 1 Hz) by which the gait's edges come early. A simulation's clock is a sum of
timesteps and drifts by round-off (4000 steps of 0.25 ms end at 0.9999999999999176 s), which
would put an edge a whole step, or a controller's whole control period, late."""


class Voltages(NamedTuple):
    """The four control voltages (V)."""

    sector_i: float
    """``V_A1``, Sector I of the DEA."""
    sector_ii: float
    """``V_A2``, Sector II of the DEA."""
    outer_pads: float
    """``V_P1,3``, front and rear pads."""
    middle_pad: float
    """``V_P2``, the pad on the shuttle."""


@dataclass(frozen=True)
class Gait:
    """The square-wave gait of Fig. 9c.

    Attributes:
        frequency_hz: Cycle frequency (Hz); the paper sweeps 0.1-2 Hz.
        actuator_voltage_v: ``V_A^High`` (V); 4 kV, the voltage of the paper's actuator tests.
            Up to the design's :attr:`~bistable_robot.model.design.RobotDesign.max_sector_voltage_v`.
        pad_voltage_v: ``V_P^High`` (V); 2.5 kV, the highest voltage of the pad tests (Fig. 8).
        phase_split: Fraction of the cycle spent in the first step (0.5 in the paper).
        reverse: Walk backward (the pads' roles swapped).
        actuator_delay_s: Delay (s) of the sector commands behind the pad commands; before it
            has passed, both sectors are off. Default 0: Fig. 9c as drawn, pads and sectors
            switched at the same instant. (An earlier model needed a delay to walk at all: its
            ideal voltage step snapped the shuttle within milliseconds, before a pad switched at
            the same instant had engaged. With the drive's current-limited rise and bleed fall,
            :mod:`bistable_robot.physics.drive`, the paper's gait walks forward.)
    """

    frequency_hz: float
    actuator_voltage_v: float = PAPER_ACTUATOR_VOLTAGE_V
    pad_voltage_v: float = 2500.0
    phase_split: float = 0.5
    reverse: bool = False
    actuator_delay_s: float = 0.0

    def __post_init__(self):
        require_in_range("frequency_hz", self.frequency_hz, 0.0, 1000.0, low_inclusive=False)
        object.__setattr__(self, "reverse", require_bool("reverse", self.reverse))
        require_non_negative("actuator_voltage_v", self.actuator_voltage_v)  # the design sets the top
        require_in_range("pad_voltage_v", self.pad_voltage_v, 0.0, PadParams.max_voltage_v)
        require_in_range("phase_split", self.phase_split, 0.0, 1.0, low_inclusive=False, high_inclusive=False)
        shorter_step_s = min(self.phase_split, 1.0 - self.phase_split) * self.period_s
        require_non_negative("actuator_delay_s", self.actuator_delay_s)
        if self.actuator_delay_s >= shorter_step_s:
            raise ValueError(
                f"actuator_delay_s={self.actuator_delay_s!r} must be shorter than the shorter gait "
                f"step, {shorter_step_s:g} s at frequency_hz={self.frequency_hz:g} and "
                f"phase_split={self.phase_split:g}"
            )

    @property
    def period_s(self) -> float:
        """Cycle period ``T`` (s)."""
        return 1.0 / self.frequency_hz

    def phase(self, time_s: float) -> float:
        """Gait phase in [0, 1) at ``time_s`` (s), an edge counted as passed from
        :data:`EDGE_TOLERANCE` cycles before it."""
        if not (type(time_s) is float and time_s >= 0.0):  # the check only off the hot path
            time_s = require_non_negative("time_s", time_s)
        fraction = time_s * self.frequency_hz + EDGE_TOLERANCE
        return fraction - math.floor(fraction)

    def __call__(self, time_s: float, state=None) -> Voltages:
        """Voltages at ``time_s`` (s); ``state`` is ignored (open loop)."""
        first_step = self.phase(time_s) < self.phase_split
        high_a, high_p = self.actuator_voltage_v, self.pad_voltage_v
        outer_hold = first_step != self.reverse
        actuator_time = time_s - self.actuator_delay_s
        if actuator_time < 0.0:
            sector_i = sector_ii = 0.0
        else:
            actuator_first = self.phase(actuator_time) < self.phase_split
            sector_i, sector_ii = (0.0, high_a) if actuator_first else (high_a, 0.0)
        return Voltages(
            sector_i=sector_i,
            sector_ii=sector_ii,
            outer_pads=high_p if outer_hold else 0.0,
            middle_pad=0.0 if outer_hold else high_p,
        )
