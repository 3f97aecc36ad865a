"""The high-voltage drive: each sector and each pad a capacitor on a current-limited converter.

The paper's controller (Sec. IV-A, Fig. 9a) switches the low-voltage input of a high-voltage
converter (XP-Power Q101-5) per channel. Such a converter is not a voltage source:

- **Rise.** It charges its load with at most ``current_limit_a``, so a capacitor ``C`` climbs
  toward the commanded voltage as a ramp ``dV/dt = I / C`` and then holds it. One sector is
  about 0.9 nF (``eps A / t``), so 4 kV takes ``C V / I`` = 36 ms at 100 uA
  (docs/sources.md, Drive).
- **Fall.** It cannot sink current: when the command drops, the load discharges only through
  the converter's internal bleed, ``dV/dt = -V / (R C)``, until it reaches the command.

Between those two modes the output is the commanded voltage. The electrode's own RC (carbon
electrodes under 100 kOhm/sq, under 0.1 ms) is neglected. The capacitance is held at its value
at bonding: a sector's capacitance changes with its stretch (about +-20 % over a 4 mm
stroke), which would change its charging time by as much.

:func:`voltage_after` advances a voltage exactly over a step with a constant command (the
ramp and the exponential have closed forms), so a MuJoCo activation that holds the voltage is
updated exactly for any timestep; :func:`voltage_response` is the closed form of one command
step, for tests and plots.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bistable_robot.util.checks import require_in_range, require_non_negative


def _source(text: str) -> dict:
    return {"source": text}


@dataclass(frozen=True)
class Drive:
    """The converters and the capacitive loads they charge.

    Attributes:
        current_limit_a: Largest current a converter delivers (A). The XP-Power Q101-5 of the
            paper is a 10 kV module of the Q series; such miniature modules are rated
            50-100 uA (docs/sources.md, Drive; check a datasheet): 71 uA is the band's geometric mean.
        bleed_resistance_ohm: Resistance through which a converter's output discharges when
            its command falls (Ohm); the fall time is ``R C`` of the load.
        sector_capacitance_f: Capacitance of one DEA sector (F): ``eps_r eps_0 A / t`` of a
            50 mm x 21 mm electrode on the 49.4 um pre-stretched film.
        max_output_voltage_v: The converter's rated output (V): the highest voltage a sector
            can be driven to (the membrane's breakdown may come first:
            :attr:`~bistable_robot.model.design.RobotDesign.max_sector_voltage_v`).
        pad_capacitance_f: Capacitance of one pad's interdigitated electrode and its leads (F)
            for a pad of the pads' reference diameter (the paper's 25 mm): a pad's capacitance
            scales with its electrode area (:meth:`pad_capacitance_for`), as its force does.
    """

    current_limit_a: float = field(
        default=71e-6, metadata=_source("literature prior: 50-100 uA, the rating of miniature HV modules")
    )
    bleed_resistance_ohm: float = field(
        default=1.1e8,
        metadata=_source(
            "assumption: a sector falls in R C = 0.1 s; HV converters' outputs fall 'from "
            "milliseconds to seconds' (Matsusada); no datum"
        ),
    )
    sector_capacitance_f: float = field(
        default=0.90e-9, metadata=_source("eps A / t, 50 x 21 mm sector at 4.5 x 4.5, eps_r 4.8 (Wang 2016)")
    )
    max_output_voltage_v: float = field(
        default=10e3, metadata=_source("paper, Sec. IV-A: XP-Power Q101-5, a 10 kV module")
    )
    pad_capacitance_f: float = field(
        default=50e-12,
        metadata=_source("estimate: a few pF of IDE fringe field on a 25 mm pad, plus its HV leads"),
    )

    def __post_init__(self):
        # Upper ends a converter or an electrode of this robot cannot reach: 1 A is already an
        # ideal source, 1 uF a thousand sectors; a value typed in uA or nF gets the hint.
        require_in_range("current_limit_a", self.current_limit_a, 0.0, 1.0, low_inclusive=False)
        require_in_range("bleed_resistance_ohm", self.bleed_resistance_ohm, 0.0, 1e13, low_inclusive=False)
        require_in_range("sector_capacitance_f", self.sector_capacitance_f, 0.0, 1e-6, low_inclusive=False)
        require_in_range("pad_capacitance_f", self.pad_capacitance_f, 0.0, 1e-6, low_inclusive=False)
        # Up to 30 kV: past any miniature module; a value typed in kV gets the hint.
        require_in_range("max_output_voltage_v", self.max_output_voltage_v, 100.0, 30e3)

    @property
    def sector_fall_time_s(self) -> float:
        """Bleed time constant ``R C`` of a sector (s)."""
        return self.bleed_resistance_ohm * self.sector_capacitance_f

    def pad_capacitance_for(self, area_ratio: float) -> float:
        """Capacitance (F) of a pad ``area_ratio`` times the reference pad's area
        (:attr:`~bistable_robot.physics.pad.PadParams.area_ratio`)."""
        return self.pad_capacitance_f * area_ratio

    def pad_fall_time_s(self, area_ratio: float = 1.0) -> float:
        """Bleed time constant ``R C`` (s) of a pad ``area_ratio`` times the reference's area."""
        return self.bleed_resistance_ohm * self.pad_capacitance_for(area_ratio)

    def sector_rise_time_s(self, voltage_v: float) -> float:
        """Time (s) to charge a sector from 0 to ``voltage_v`` (V) at the current limit."""
        return self.sector_capacitance_f * require_non_negative("voltage_v", voltage_v) / self.current_limit_a


def voltage_after(voltage_v, command_v, dt_s: float, ramp_v_per_s: float, fall_time_s: float):
    """Voltage (V) after ``dt_s`` under a constant ``command_v``, exactly.

    Below the command the voltage ramps up at ``ramp_v_per_s`` (``I / C``) and stops at the
    command; above it, it decays as ``exp(-t / fall_time_s)`` and stops at the command.

    Args:
        voltage_v: Present voltage (V), >= 0, any shape.
        command_v: Commanded voltage (V), broadcast with ``voltage_v``.
        dt_s: The step (s), >= 0.
        ramp_v_per_s: Charging slope ``I / C`` (V/s), > 0.
        fall_time_s: Bleed time constant ``R C`` (s), > 0.
    """
    v, c = np.asarray(voltage_v, float), np.asarray(command_v, float)
    rising = np.minimum(v + ramp_v_per_s * dt_s, c)
    falling = np.maximum(v * math.exp(-dt_s / fall_time_s), c)
    return np.where(v < c, rising, np.where(v > c, falling, v))[()]


def voltage_response(time_s, command_v: float, start_v: float, ramp_v_per_s: float, fall_time_s: float):
    """Closed form of the voltage (V) at ``time_s`` (s) after the command steps to ``command_v``
    from a voltage ``start_v``: a ramp up to it, or an exponential fall down to it."""
    t = np.asarray(time_s, float)
    if command_v >= start_v:
        return np.minimum(start_v + ramp_v_per_s * t, command_v)[()]
    return np.maximum(start_v * np.exp(-t / fall_time_s), command_v)[()]
