"""The stored calibration: fitted only to its data, and the calibrated model meets that data."""

import math

import pytest
from scipy.constants import epsilon_0

from bistable_robot.model import calibration_record
from bistable_robot.model.design import RobotDesign, calibrated_design
from bistable_robot.physics import pad
from bistable_robot.physics.elastomer import Elastomer
from bistable_robot.studies import calibration


@pytest.fixture(scope="module")
def record():
    return calibration_record.load()


def test_record_lists_exactly_the_calibration_data(record):
    stored = {d["key"]: d["value"] for d in record["data"]}
    assert stored == {key: d.value for key, d in calibration.DATA.items()}
    assert set(record["achieved"]) == set(calibration.DATA)


def test_calibrated_model_meets_every_datum(record):
    """Recomputed now from the calibrated design, not read back from the record."""
    achieved = calibration.achieved(calibrated_design())
    for key, datum in calibration.DATA.items():
        assert achieved[key] == pytest.approx(datum.value, rel=1e-3), key


def test_electrode_width_matches_the_blocked_force_formula():
    # F = w eps V^2 / t_p at u = 0 (both sectors at the pre-stretch), so w = F t_p / (eps V^2).
    material = Elastomer()
    eps = material.relative_permittivity * epsilon_0
    expected = 0.180 * material.prestretched_thickness_m / (eps * 4000.0**2)
    assert calibration.fit_electrode_width(material) == pytest.approx(expected, rel=1e-9)


def test_pad_fit_splits_the_product_by_the_acrylic_prior():
    ea_force, mu_paper = calibration.fit_pad()
    weight = pad.PadParams().mass_kg * 9.81
    mu_acrylic = RobotDesign().substrates.acrylic_friction_coefficient
    assert mu_acrylic * (ea_force + weight) == pytest.approx(0.490, rel=1e-12)
    assert mu_paper * (ea_force + weight) == pytest.approx(0.549, rel=1e-12)
    assert mu_paper > mu_acrylic  # the paper's explanation of the 549 / 490 difference


def test_calibrated_parameters_are_physical(record):
    fitted = record["fitted"]
    # Effective width between the shuttle (8 mm) and the frame (50 mm).
    assert 8e-3 < fitted["actuator.electrode_width_m"] < 50e-3
    # The links lose width to the cut: the paper's mechanism is weaker than its model. The loss
    # lies between a CO2 laser's kerf (about 0.2 mm) and that plus its tolerance (0.13 mm) and a bit.
    assert 0.2e-3 < fitted["mechanism.kerf_loss_m"] < 0.4e-3
    assert (
        math.isfinite(fitted["membrane.shear_modulus_a_pa"])
        and 5e3 < fitted["membrane.shear_modulus_a_pa"] < 100e3
    )


# That the stored file is what the code fits now is tested with the fit of the paper's table,
# tests/studies/test_calibrate_bench.py (one fit of it in the suite: about a dozen crawls).
