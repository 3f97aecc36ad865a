"""The links' largest edge strain: the elastica's largest moment against its shape's own
curvature, and the strain over the travel against a direct scan of every sampled shape."""

import numpy as np
import pytest

from bistable_robot.model.design import calibrated_design
from bistable_robot.physics import beam
from bistable_robot.physics.link_strain import largest_link_strain
from bistable_robot.physics.mechanism import _samples
from bistable_robot.physics.mechanism_states import equilibria


def _curvature_max(solution) -> float:
    """max |theta'| of the shape, by differences on 40001 points (independent of Eq. 7)."""
    shape = beam.link_shape(solution, n=40001)
    return float(np.abs(np.gradient(shape["theta"], shape["s"])).max())


@pytest.mark.parametrize("axial_stretch", [False, True])
def test_the_largest_moment_is_the_shapes_largest_curvature(axial_stretch):
    """Along the stable path the shapes include interior curvature peaks (C: a multiple of pi
    inside [phi1, phi2]) and peaks at the clamps (S-); within 0.1 % of the differenced shape
    (the differences lose most at the clamps, where the moment is largest in tension)."""
    path = _samples(calibrated_design().mechanism, axial_stretch)[0]
    interior = 0
    for solution in path.solutions[::8]:
        if solution is None:
            continue
        ends = max(abs(solution.moment_fixed_end), abs(solution.moment_guided_end))
        interior += solution.largest_moment > 1.01 * ends
        assert solution.largest_moment == pytest.approx(_curvature_max(solution), rel=1e-3)
    assert interior >= 3  # the interior peak case is exercised


def test_the_largest_strain_is_the_worst_sampled_shape_between_the_stable_states():
    mechanism = calibrated_design().mechanism
    found = largest_link_strain(mechanism, axial_stretch=True)
    states = equilibria(mechanism, axial_stretch=True)
    path = _samples(mechanism, True)[0]
    half = 0.5 * mechanism.effective_link_width_m / mechanism.link_length_m
    scanned = [
        _curvature_max(s) * half + abs(s.stretch)
        for d, s in zip(path.displacement_m, path.solutions, strict=True)
        if s is not None and states["a1_m"] <= d <= states["a5_m"]
    ]
    assert found.strain == pytest.approx(max(scanned), rel=2e-3)
    assert found.strain == pytest.approx(found.bending + abs(found.axial), rel=1e-12)
    assert states["a1_m"] <= found.displacement_m <= states["a5_m"]


def test_the_strain_grows_with_the_effective_width():
    """Bending strain goes as w (M w / 2EI with M ~ EI: the modulus drops out)."""
    base = calibrated_design()
    narrow = largest_link_strain(base.mechanism).strain
    wide = largest_link_strain(base.replace({"mechanism.link_width_m": 0.8e-3}).mechanism).strain
    stiff = largest_link_strain(base.replace({"mechanism.youngs_modulus_pa": 2.1e9}).mechanism).strain
    assert wide > 1.5 * narrow
    assert stiff == pytest.approx(narrow, rel=1e-6)
