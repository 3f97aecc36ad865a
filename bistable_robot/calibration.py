"""The few fitted parameters: what they were fitted to, how, and the calibrated model.

Free parameters and the one datum each is fitted to (FIELD_NOTES section 1; nothing else of
the paper is used, so every other comparison with the paper is a prediction):

=============================  ==========================================================
parameter                      datum
=============================  ==========================================================
``electrode_width_m``          I-DEA blocked (maximum) force 180 mN at 4 kV (Conclusion)
``shear_modulus_a_pa``         I-DEA step displacement 2.89 mm at 4 kV (Fig. 6a)
``ea_force_at_reference_n``    EA-pad tangential force on acrylic, 490 mN at 2.5 kV (Fig. 8)
paper friction coefficient     EA-pad tangential force on paper, 549 mN at 2.5 kV (Fig. 8)
``link_width_m`` (effective)   Bi-DEA (h = 4 mm) step displacement 4.35 mm at 4 kV (Fig. 6a)
=============================  ==========================================================

The blocked force does not depend on the moduli (at u = 0 both sectors sit at the
pre-stretch), and the relaxed stroke does not depend on the width (the membrane force is
proportional to it), so the first two fits are independent one-dimensional roots. The
pad datum is a product ``mu (N + F_EA)``: the acrylic friction coefficient is the literature
prior of :data:`bistable_robot.pad.SUBSTRATES`, the EA force follows from the acrylic datum,
and the paper's friction coefficient from the paper datum. The link width is fitted last,
with the calibrated membrane, because the Bi-DEA stroke depends on both.

``scripts/calibrate.py`` runs :func:`calibrate` and writes ``data/calibration.json``;
:func:`load` reads it, and the ``calibrated_*`` functions build the calibrated model.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass, replace
from importlib import resources

import numpy as np
from scipy.optimize import brentq

from bistable_robot import bidea, dea, pad
from bistable_robot.bidea import BiDEA
from bistable_robot.dea import DEAGeometry
from bistable_robot.elastomer import Elastomer
from bistable_robot.errors import NoEquilibriumError
from bistable_robot.mechanism import MechanismParams

CALIBRATION_FILE = "calibration.json"


@dataclass(frozen=True)
class Datum:
    """One measured number of the paper used for calibration."""

    key: str
    value: float
    unit: str
    source: str


DATA = {
    d.key: d
    for d in (
        Datum(
            "idea_max_force_4kv",
            0.180,
            "N",
            "paper, Conclusion: I-DEA maximum output force 180 mN (4 kV, Fig. 6c)",
        ),
        Datum("idea_stroke_4kv", 2.89e-3, "m", "paper, Fig. 6a / Sec. III-B: I-DEA 2.89 mm at a 4 kV step"),
        Datum(
            "ea_force_acrylic_2.5kv", 0.490, "N", "paper, Fig. 8: EA-pad tangential force on acrylic, 2.5 kV"
        ),
        Datum("ea_force_paper_2.5kv", 0.549, "N", "paper, Fig. 8: EA-pad tangential force on paper, 2.5 kV"),
        Datum(
            "bidea_stroke_4kv_h4",
            4.35e-3,
            "m",
            "paper, Fig. 6a / Sec. III-B: Bi-DEA (h = 4 mm) 4.35 mm at 4 kV",
        ),
    )
}

CALIBRATION_VOLTAGE_V = 4000.0
PAD_VOLTAGE_V = 2500.0
CALIBRATION_BIAS_M = 4e-3
IDEA_GEOMETRY = DEAGeometry(bonded_offset_m=0.0)
"""The I-DEA: same frame and membrane as the Bi-DEA, no links, shuttle centred (assumed)."""


def fit_electrode_width(material: Elastomer, geometry: DEAGeometry = IDEA_GEOMETRY) -> float:
    """Effective electrode width (m) that gives the I-DEA blocked force datum at 4 kV.

    The blocked force is proportional to the width, so one evaluation scales it exactly.
    """
    target = DATA["idea_max_force_4kv"].value
    per_width = dea.output_force(0.0, CALIBRATION_VOLTAGE_V, material=material, geometry=geometry)
    return geometry.electrode_width_m * target / float(per_width)


def fit_shear_modulus_a(material: Elastomer, geometry: DEAGeometry = IDEA_GEOMETRY) -> float:
    """Network-A shear modulus (Pa) that gives the I-DEA step displacement datum at 4 kV."""
    target = DATA["idea_stroke_4kv"].value

    def miss(mu_a: float) -> float:
        candidate = replace(material, shear_modulus_a_pa=mu_a)
        try:
            return (
                dea.step_displacement(CALIBRATION_VOLTAGE_V, material=candidate, geometry=geometry) - target
            )
        except NoEquilibriumError:
            return np.inf  # too soft: pulls in before any stop, i.e. a stroke "beyond" the target

    return float(brentq(miss, 12e3, 200e3, xtol=1e-3))


def fit_pad(pad_params: pad.PadParams | None = None) -> tuple[float, float]:
    """EA force at 2.5 kV (N) and the paper's friction coefficient from the two pad data.

    The drag test of Fig. 8 pressed the pad only with its own weight (``N = m g``).
    """
    pad_params = pad_params or pad.PadParams()
    normal_load = pad_params.mass_kg * 9.81
    mu_acrylic = pad.SUBSTRATES["acrylic"].friction_coefficient
    ea_force = DATA["ea_force_acrylic_2.5kv"].value / mu_acrylic - normal_load
    mu_paper = DATA["ea_force_paper_2.5kv"].value / (ea_force + normal_load)
    return ea_force, mu_paper


def fit_link_width(actuator: BiDEA, *, low_m: float = 0.1e-3, high_m: float = 0.6e-3) -> float:
    """Effective link width (m) that gives the Bi-DEA (h = 4 mm) stroke datum at 4 kV.

    The stroke jumps where the links become too stiff for the membrane to snap them; the
    root is searched on the snapping side, found by scanning the width.
    """
    target = DATA["bidea_stroke_4kv_h4"].value

    def miss(width: float) -> float:
        trial = replace(actuator, mechanism=replace(actuator.mechanism, link_width_m=width))
        return bidea.step_stroke(trial, CALIBRATION_VOLTAGE_V) - target

    widths = np.linspace(low_m, high_m, 12)
    misses = [miss(w) for w in widths]
    for w0, w1, m0, m1 in zip(widths[:-1], widths[1:], misses[:-1], misses[1:], strict=True):
        if np.sign(m0) != np.sign(m1):
            root = float(brentq(miss, w0, w1, xtol=1e-10))
            # A sign change can also be the jump at the snap threshold: keep only true roots.
            if abs(miss(root)) < 1e-3 * target:
                return root
    raise ValueError(
        f"no link width in [{low_m:g}, {high_m:g}] m gives the Bi-DEA stroke {target:g} m; "
        f"strokes found: {np.round(np.array(misses) + target, 6).tolist()}"
    )


def calibrate() -> dict:
    """Fit every free parameter to its datum; returns the record ``data/calibration.json`` holds.

    The record has the fitted values, the data used (with sources), what the calibrated
    model gives for each datum, and the assumptions the fit rests on.
    """
    material = Elastomer()
    width = fit_electrode_width(material)
    geometry = replace(IDEA_GEOMETRY, electrode_width_m=width)
    material = replace(material, shear_modulus_a_pa=fit_shear_modulus_a(material, geometry))
    ea_force, mu_paper = fit_pad()
    actuator = BiDEA(MechanismParams(bias_m=CALIBRATION_BIAS_M), material, geometry)
    link_width = fit_link_width(actuator)
    fitted = {
        "electrode_width_m": width,
        "shear_modulus_a_pa": material.shear_modulus_a_pa,
        "ea_force_at_reference_n": ea_force,
        "paper_friction_coefficient": mu_paper,
        "link_width_m": link_width,
    }
    return {
        "fitted": fitted,
        "data": [d.__dict__ for d in DATA.values()],
        "achieved": achieved(fitted),
        "assumptions": {
            "bonded_state": actuator.bonded_state,
            "axial_stretch": actuator.axial_stretch,
            "idea_bonded_offset_m": IDEA_GEOMETRY.bonded_offset_m,
            "acrylic_friction_coefficient": pad.SUBSTRATES["acrylic"].friction_coefficient,
            "calibration_voltage_v": CALIBRATION_VOLTAGE_V,
            "pad_voltage_v": PAD_VOLTAGE_V,
            "membrane": "relaxed (long-time) quasi-static",
        },
    }


def achieved(fitted: dict) -> dict:
    """What the model built from ``fitted`` gives for each calibration datum (SI units)."""
    model = _model(fitted)
    material, geometry = model["material"], model["geometry"]
    pad_params = model["pad"]
    normal_load = pad_params.mass_kg * 9.81
    return {
        "idea_max_force_4kv": float(
            dea.output_force(0.0, CALIBRATION_VOLTAGE_V, material=material, geometry=geometry)
        ),
        "idea_stroke_4kv": dea.step_displacement(CALIBRATION_VOLTAGE_V, material=material, geometry=geometry),
        "ea_force_acrylic_2.5kv": float(
            pad.tangential_capacity(PAD_VOLTAGE_V, model["substrates"]["acrylic"], pad_params, normal_load)
        ),
        "ea_force_paper_2.5kv": float(
            pad.tangential_capacity(PAD_VOLTAGE_V, model["substrates"]["paper"], pad_params, normal_load)
        ),
        "bidea_stroke_4kv_h4": bidea.step_stroke(
            BiDEA(
                MechanismParams(bias_m=CALIBRATION_BIAS_M, link_width_m=fitted["link_width_m"]),
                material,
                geometry,
            ),
            CALIBRATION_VOLTAGE_V,
        ),
    }


def _model(fitted: dict) -> dict:
    material = replace(Elastomer(), shear_modulus_a_pa=fitted["shear_modulus_a_pa"])
    geometry = replace(DEAGeometry(), electrode_width_m=fitted["electrode_width_m"])
    pad_params = replace(pad.PadParams(), ea_force_at_reference_n=fitted["ea_force_at_reference_n"])
    substrates = dict(pad.SUBSTRATES)
    substrates["paper"] = pad.Substrate(
        "paper", fitted["paper_friction_coefficient"], "calibrated to 549 mN at 2.5 kV"
    )
    return {"material": material, "geometry": geometry, "pad": pad_params, "substrates": substrates}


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
    "link_width_m": "mechanism.link_width_m",
}
"""Key of each fitted value in ``calibration.json`` -> the design field it sets."""


def calibrated_changes() -> dict[str, float]:
    """``{design path: fitted value}`` of the stored calibration."""
    return {FITTED_FIELDS[key]: value for key, value in load()["fitted"].items()}


def calibrated_elastomer() -> Elastomer:
    """The elastomer with its calibrated network-A modulus."""
    return _model(load()["fitted"])["material"]


def calibrated_geometry() -> DEAGeometry:
    """The actuator geometry with the calibrated electrode width (shuttle centred)."""
    return _model(load()["fitted"])["geometry"]


def calibrated_pad() -> pad.PadParams:
    """The EA-pad with its calibrated EA force."""
    return _model(load()["fitted"])["pad"]


def calibrated_substrate(name: str) -> pad.Substrate:
    """A substrate with its friction coefficient (acrylic: literature prior; paper: calibrated)."""
    substrates = _model(load()["fitted"])["substrates"]
    if name not in substrates:
        raise ValueError(f"substrate={name!r} is unknown; allowed: {sorted(substrates)}")
    return substrates[name]


def calibrated_mechanism(bias_m: float) -> MechanismParams:
    """The mechanism of bias ``bias_m`` (m) with the calibrated effective link width."""
    return MechanismParams(bias_m=bias_m, link_width_m=load()["fitted"]["link_width_m"])


def calibrated_bidea(bias_m: float, **overrides) -> BiDEA:
    """The calibrated Bi-DEA of bias ``bias_m`` (m); ``overrides`` replace BiDEA fields."""
    return replace(
        BiDEA(calibrated_mechanism(bias_m), calibrated_elastomer(), calibrated_geometry()), **overrides
    )
