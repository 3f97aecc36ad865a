"""Scenario names, their scene files and the settings a run accepts; no MuJoCo import.

Kept apart from :mod:`bistable_robot.simulator` so that the CLI can list scenarios and
overrides without importing MuJoCo, which must not happen before the renderer has chosen its
GL backend (FIELD_NOTES 3.10).
"""

from __future__ import annotations

import dataclasses
import difflib

from bistable_robot.gait import Gait

SCENARIOS = {
    "horizontal-paper": "scene-horizontal-paper.xml",
    "horizontal-acrylic": "scene-horizontal-acrylic.xml",
    "vertical-acrylic": "scene-vertical-acrylic.xml",
    "gap-acrylic": "scene-gap-acrylic.xml",
    "vertical-acrylic-payload": "scene-vertical-acrylic-payload.xml",
}
"""The crawling scenarios of the paper (Figs. 10-11) and their files in ``models/``."""

VERTICAL_SCENARIOS = ("vertical-acrylic", "vertical-acrylic-payload")

BENCHES = {
    "bench-mechanism": "scene-bench-mechanism.xml",
    "bench-actuator": "scene-bench-actuator.xml",
}
"""Test benches of Figs. 4b-6 (frame welded): the mechanism dragged by a servo, and the
actuator free or blocked. The Simulator accepts them; ``simulate`` does not (they do not crawl)."""

SIMULATOR_OVERRIDES = (
    "bias_m",
    "pad_engage_time_s",
    "pad_release_time_s",
    "timestep",
    "integrator",
    "cone",
    "impratio",
    "noslip_iterations",
    "lookup_points",
    "lookup_interpolation",
    "fidelity",
)

FIDELITIES = ("full", "axis")
"""``full``: the frame free in 3-D on its pads. ``axis``: the frame confined to its crawl axis
(one slide joint instead of the free joint; the pads keep their own vertical slides, so each
still loads the substrate on its own), for sweeps that need only the speed."""
GAIT_OVERRIDES = tuple(f.name for f in dataclasses.fields(Gait) if f.name != "frequency_hz")
OVERRIDES = SIMULATOR_OVERRIDES + GAIT_OVERRIDES
"""Keyword overrides ``simulate`` accepts: the simulator's settings and the gait's fields."""


def unknown_name(kind: str, value, allowed) -> ValueError:
    """A ValueError naming ``value``, the nearest allowed name and all of them."""
    near = difflib.get_close_matches(str(value), list(allowed), n=1)
    hint = f" (did you mean {near[0]!r}?)" if near else ""
    return ValueError(f"{kind}={value!r} is unknown{hint}; allowed: {sorted(allowed)}")
