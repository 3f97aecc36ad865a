"""The scalar kernel is the vectorised DEA model, to round-off, including its edge cases."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bistable_robot.model.design import calibrated_design
from bistable_robot.physics import dea
from bistable_robot.physics.dea import DEAGeometry
from bistable_robot.physics.dea_kernel import ScalarDEA
from bistable_robot.physics.elastomer import Elastomer

MATERIAL = Elastomer(shear_modulus_a_pa=21.2e3)
GEOMETRY = DEAGeometry(electrode_width_m=13.07e-3, bonded_offset_m=-2.18e-3)
KERNEL = ScalarDEA(MATERIAL, GEOMETRY)


def _both(u, v_i, v_ii, xi):
    force, rates = KERNEL.force(u, v_i, v_ii, xi), KERNEL.rates(u, xi)
    ref_force = float(dea.dea_force(u, v_i, v_ii, np.array(xi), MATERIAL, GEOMETRY))
    ref_rates = dea.internal_rates(u, np.array(xi), MATERIAL, GEOMETRY)
    return force, rates, ref_force, ref_rates


@settings(max_examples=300, deadline=None)
@given(
    u=st.floats(-18e-3, 18e-3),
    v_i=st.floats(0.0, 5000.0),
    v_ii=st.floats(0.0, 5000.0),
    factors=st.lists(
        st.floats(0.7, 1.4), min_size=dea.state_size(MATERIAL), max_size=dea.state_size(MATERIAL)
    ),
)
def test_kernel_equals_vectorised_model(u, v_i, v_ii, factors):
    xi = [MATERIAL.prestretch * f for f in factors]
    try:
        force, rates, ref_force, ref_rates = _both(u, v_i, v_ii, xi)
    except ValueError as error:  # locking: both must refuse the state
        with pytest.raises(ValueError, match="locking"):
            KERNEL.force(u, v_i, v_ii, xi)
            KERNEL.rates(u, xi)
        assert "locking" in str(error)
        return
    assert force == pytest.approx(ref_force, rel=1e-12, abs=1e-15)
    np.testing.assert_allclose(rates, ref_rates, rtol=1e-12, atol=1e-15)


def test_wrinkled_sector_and_blocked_force_agree():
    lp = MATERIAL.prestretch
    # Sector II over-actuated at rest: its tension would go negative, it wrinkles (N = 0).
    force, _, ref_force, _ = _both(0.0, 0.0, 9000.0, [lp] * dea.state_size(MATERIAL))
    assert force == pytest.approx(ref_force, rel=1e-12)
    # Blocked force at u = 0 is w eps V^2 / t_p, independent of the moduli.
    force = KERNEL.force(0.0, 0.0, 4000.0, [lp] * dea.state_size(MATERIAL))
    expected = (
        GEOMETRY.electrode_width_m
        * MATERIAL.permittivity_f_per_m
        * 4000.0**2
        / MATERIAL.prestretched_thickness_m
    )
    assert force == pytest.approx(expected, rel=1e-12)


CALIBRATED = calibrated_design().membrane
GRID_VOLTAGES_V = list(itertools.product((0.0, 2500.0, 6000.0), repeat=2))
"""Sector I and II voltages (V): off, mid-range, and past the pull-in (tension clipped to 0)."""


def _grid_states(geometry):
    """(u, xi) over the travel and around the relaxed state: every sector stretched and
    shortened (wrinkled), each branch ahead of and behind its spring, some past a Gent locking.
    Branch k takes the grid's four factors rolled by k places, so the branches differ."""
    lp = CALIBRATED.prestretch
    us = np.linspace(-0.9 * geometry.sector_length_ii_m, 0.9 * geometry.sector_length_i_m, 9)
    combos = itertools.product(*[[lp * f for f in (0.8, 1.0, 1.25)]] * 4)
    xis = [
        [x for k in range(CALIBRATED.branch_count) for x in np.roll(combo, k).tolist()] for combo in combos
    ]
    return list(itertools.product(us, xis))


@pytest.mark.parametrize(
    "geometry",
    [calibrated_design().bidea().membrane_geometry, calibrated_design().actuator],
    ids=["bidea", "idea"],
)
def test_kernel_equals_vectorised_model_on_a_grid_of_states(geometry):
    """The simulator's two kernels (calibrated membrane, on the Bi-DEA and on the bare frame)
    against dea.dea_force / dea.internal_rates at every point of a grid, relative 1e-11 (the
    stress is a sum over network A and the N branches, added in another order by numpy).

    F_D = w (N_I - N_II) and each rate are differences of larger terms that may cancel (equal
    sectors, the branches at rest), so "relative" is to those terms: w max(N_I, N_II) for the
    force, and for a rate its own size or the material's rate unit 1 / (6 tau), whichever
    is larger (the fastest branch's)."""
    kernel = ScalarDEA(CALIBRATED, geometry)
    rate_unit = 1.0 / (6.0 * float(np.min(CALIBRATED.branch_times_s)))
    compared = wrinkled = refused = 0
    for u, xi in _grid_states(geometry):
        state = np.array(xi)
        for v_i, v_ii in GRID_VOLTAGES_V:
            try:
                ref_rates = dea.internal_rates(u, state, CALIBRATED, geometry)
                ref_force = float(dea.dea_force(u, v_i, v_ii, state, CALIBRATED, geometry))
                n_i, n_ii = dea.sector_tensions(u, v_i, v_ii, state, CALIBRATED, geometry)
            except ValueError as error:  # a locked network: the kernel must refuse the state too
                assert "locking" in str(error)
                with pytest.raises(ValueError, match="locking"):
                    kernel.force_and_rates(u, v_i, v_ii, xi)
                refused += 1
                continue
            force, rates = kernel.force_and_rates(u, v_i, v_ii, xi)
            where = (u, xi, v_i, v_ii)
            force_scale = max(abs(ref_force), geometry.electrode_width_m * max(n_i, n_ii))
            assert abs(force - ref_force) <= 1e-11 * force_scale, where
            rate_scale = np.maximum(np.abs(ref_rates), rate_unit)
            assert np.all(np.abs(np.array(rates) - ref_rates) <= 1e-12 * rate_scale), where
            compared += 1
            wrinkled += (n_i == 0.0) + (n_ii == 0.0)
    # The grid reaches every branch: taut and wrinkled sectors, and locked states.
    assert compared > 5000 and wrinkled > 1000 and refused > 0
