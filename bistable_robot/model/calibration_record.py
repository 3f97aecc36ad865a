"""The stored calibration: the record ``bistable_robot/data/calibration.json`` that
``scripts/calibrate.py`` writes from the fits of :mod:`bistable_robot.studies.calibration`, and
the design fields it sets. The default robot (:func:`~bistable_robot.model.design.calibrated_design`)
needs only this record, never the fitting study."""

from __future__ import annotations

import functools
import json
from importlib import resources

CALIBRATION_FILE = "calibration.json"


@functools.lru_cache(maxsize=1)
def load() -> dict:
    """The stored calibration record (``bistable_robot/data/calibration.json``)."""
    text = resources.files("bistable_robot").joinpath("data", CALIBRATION_FILE).read_text()
    return json.loads(text)


FITTED_FIELDS = {
    "electrode_width_m": "actuator.electrode_width_m",
    "shear_modulus_a_pa": "membrane.shear_modulus_a_pa",
    "ea_force_at_reference_n": "pads.ea_force_at_reference_n",
    "paper_friction_coefficient": "substrates.paper_friction_coefficient",
    "kerf_loss_m": "mechanism.kerf_loss_m",
    "release_time_s": "pads.release_time_s",
}
"""Key of each fitted value in ``calibration.json`` -> the design field it sets."""


def calibrated_changes() -> dict[str, float]:
    """``{design path: fitted value}`` of the stored calibration."""
    return {FITTED_FIELDS[key]: value for key, value in load()["fitted"].items()}
