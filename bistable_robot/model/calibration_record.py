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


def calibrated_changes() -> dict[str, float]:
    """``{design path: fitted value}`` of the stored calibration (its ``fitted`` record, by
    path: the fits of :data:`bistable_robot.studies.calibration.FITS`)."""
    return dict(load()["fitted"])
