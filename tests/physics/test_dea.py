"""Tests of bistable_robot.physics.dea against hand-derived and independent results."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from bistable_robot.physics import dea
from bistable_robot.physics.elastomer import Elastomer, cauchy_stress, field_v_per_m
from bistable_robot.util.errors import NoEquilibriumError

MATERIAL = Elastomer()
GEOMETRY = dea.DEAGeometry()
OFFSET = dataclasses.replace(GEOMETRY, bonded_offset_m=3e-3)
NEO_HOOKEAN = dataclasses.replace(MATERIAL, locking_a=1e12, locking_b=1e12)


def _solve(voltage, material=MATERIAL, geometry=GEOMETRY, **kwargs):
    return dea.step_displacement(voltage, material=material, geometry=geometry, **kwargs)


# --- geometry ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("frame_length_m", 0.0),
        ("shuttle_length_m", 50e-3),
        ("shuttle_length_m", -1e-3),
        ("electrode_width_m", 0.0),
        ("bonded_offset_m", 21e-3),
        ("bonded_offset_m", -30e-3),
    ],
)
def test_bad_geometry_raises_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        dea.DEAGeometry(**{field: value})


def test_sector_lengths_follow_the_offset():
    assert GEOMETRY.sector_length_i_m == pytest.approx(21e-3)
    assert OFFSET.sector_length_i_m == pytest.approx(18e-3)
    assert OFFSET.sector_length_ii_m == pytest.approx(24e-3)


# --- force ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("voltage", [500.0, 2000.0, 4000.0])
@pytest.mark.parametrize(
    "material",
    [MATERIAL, dataclasses.replace(MATERIAL, shear_modulus_a_pa=40e3, locking_a=50.0), NEO_HOOKEAN],
)
def test_blocked_force_is_w_eps_v2_over_tp_whatever_the_moduli(voltage, material):
    # At u = 0 both sectors have the same elastic tension, so only the Maxwell term of
    # Sector II is left: w t_p eps (V/t_p)^2. Network B relaxed at bonding adds nothing.
    expected = GEOMETRY.electrode_width_m * material.permittivity_f_per_m * voltage**2
    expected /= material.prestretched_thickness_m
    assert dea.dea_force_relaxed(0.0, 0.0, voltage, material, GEOMETRY) == pytest.approx(expected, rel=1e-12)
    xi = dea.bonded_state(material)
    assert dea.dea_force(0.0, 0.0, voltage, xi, material, GEOMETRY) == pytest.approx(expected, rel=1e-12)
    assert dea.output_force(0.0, voltage, material=material, geometry=GEOMETRY) == pytest.approx(
        expected, rel=1e-12
    )


def test_blocked_force_per_width_against_the_literature_estimate():
    # docs/sources.md, Elastomer (VHB 4910): about 13.5 mN per mm of electrode width at 4 kV.
    per_width = dea.dea_force_relaxed(0.0, 0.0, 4000.0, MATERIAL, GEOMETRY) / GEOMETRY.electrode_width_m
    assert per_width == pytest.approx(13.5, rel=0.03)


def test_actuating_a_sector_pushes_away_from_it():
    assert dea.dea_force_relaxed(0.0, 0.0, 3000.0, MATERIAL, GEOMETRY) > 0.0
    assert dea.dea_force_relaxed(0.0, 3000.0, 0.0, MATERIAL, GEOMETRY) < 0.0
    assert dea.dea_force_relaxed(0.0, 0.0, 0.0, MATERIAL, GEOMETRY) == 0.0
    # The membrane pulls a displaced shuttle back.
    assert dea.dea_force_relaxed(1e-3, 0.0, 0.0, MATERIAL, GEOMETRY) < 0.0
    assert dea.dea_force_relaxed(-1e-3, 0.0, 0.0, MATERIAL, GEOMETRY) > 0.0


def _hand_stiffness(voltage, material, geometry, instantaneous):
    """-dF_D/du at u = 0 from the hand-linearised sector tensions (N/m).

    Sector tension per width N = t sigma_y = (L_z mu_A / lam_x)(lam_y - lam_x^-2 lam_y^-3) / G_A
    (relaxed network A), so dN/dlam_y = (L_z mu_A / lam_x)[(1 + 3 lam_x^-2 lam_y^-4)/G_A
    + (lam_y - lam_x^-2 lam_y^-3)(2 lam_y - 2 lam_x^-2 lam_y^-3)/(J_A G_A^2)]. Network B
    relaxed at lam_p, when frozen, adds t_p * 4 mu_B / lam_p = 4 mu_B L_z / lam_p^3 per branch. The
    Maxwell term of Sector II, eps V^2 lam_x lam_y / L_z, adds -eps V^2 lam_x / L_z. With
    dlam_I/du = -lam_p / l_I0 and dlam_II/du = lam_p / l_II0:
    k = w lam_p [dN/dlam (1/l_I0 + 1/l_II0) - eps V^2 lam_x / (L_z l_II0)].
    """
    lam = material.prestretch
    lz, mu, j = material.unstretched_thickness_m, material.shear_modulus_a_pa, material.locking_a
    g = 1 - (2 * lam**2 + lam**-4 - 3) / j
    f = lam - lam**-5
    dn = (lz * mu / lam) * ((1 + 3 * lam**-6) / g + f * (2 * lam - 2 * lam**-5) / (j * g**2))
    if instantaneous:
        dn += 4 * float(np.sum(material.branch_moduli_pa)) * lz / lam**3
    dn_field = material.permittivity_f_per_m * voltage**2 * lam / lz
    l_i, l_ii = geometry.sector_length_i_m, geometry.sector_length_ii_m
    return geometry.electrode_width_m * lam * (dn * (1 / l_i + 1 / l_ii) - dn_field / l_ii)


@pytest.mark.parametrize("voltage", [0.0, 4000.0])
@pytest.mark.parametrize("geometry", [GEOMETRY, OFFSET])
@pytest.mark.parametrize("instantaneous", [False, True])
def test_small_strain_stiffness_matches_hand_linearisation(voltage, geometry, instantaneous, request):
    h = 1e-7
    if instantaneous:
        xi = dea.bonded_state(MATERIAL)

        def force(u):
            return dea.dea_force(u, 0.0, voltage, xi, MATERIAL, geometry)
    else:

        def force(u):
            return dea.dea_force_relaxed(u, 0.0, voltage, MATERIAL, geometry)

    k_fd = -(force(h) - force(-h)) / (2 * h)
    assert k_fd == pytest.approx(_hand_stiffness(voltage, MATERIAL, geometry, instantaneous), rel=1e-6)


@settings(max_examples=100, deadline=None)
@given(
    u=st.floats(-15e-3, 15e-3),
    v_i=st.floats(0.0, 4000.0),
    v_ii=st.floats(0.0, 4000.0),
    xi=st.lists(st.floats(4.0, 5.0), min_size=4 * MATERIAL.branch_count, max_size=4 * MATERIAL.branch_count),
)
def test_force_is_antisymmetric_under_swapping_the_sectors(u, v_i, v_ii, xi):
    # Centred shuttle: mirroring the device swaps the sectors, their voltages and states,
    # and reverses u and the force.
    xi = np.array(xi)
    swapped = xi.reshape(-1, 4)[:, [2, 3, 0, 1]].ravel()
    f = dea.dea_force(u, v_i, v_ii, xi, MATERIAL, GEOMETRY)
    f_mirror = dea.dea_force(-u, v_ii, v_i, swapped, MATERIAL, GEOMETRY)
    assert f == pytest.approx(-f_mirror, rel=1e-12, abs=1e-12)


def test_vectorised_force_matches_scalar_calls():
    u = np.linspace(-10e-3, 10e-3, 7)
    forces = dea.dea_force_relaxed(u, 1000.0, 3000.0, MATERIAL, GEOMETRY)
    assert forces.shape == u.shape
    for ui, fi in zip(u, forces, strict=True):
        assert fi == dea.dea_force_relaxed(ui, 1000.0, 3000.0, MATERIAL, GEOMETRY)


def test_wrinkled_sector_carries_no_tension():
    # Sector I shortened below lam_x^-1/2 of its stretch: network A is compressive there.
    lam_x = MATERIAL.prestretch
    u = GEOMETRY.sector_length_i_m * (1 - 0.9 * lam_x**-0.5 / lam_x)
    n_i, n_ii = dea.sector_tensions(u, 0.0, 0.0, dea.relaxed_state(u, MATERIAL, GEOMETRY), MATERIAL, GEOMETRY)
    assert n_i == 0.0 and n_ii > 0.0
    # Over-actuated Sector II at rest: Maxwell stress above the elastic stress.
    n_i, n_ii = dea.sector_tensions(0.0, 0.0, 8000.0, dea.bonded_state(MATERIAL), MATERIAL, GEOMETRY)
    assert n_ii == 0.0 and n_i > 0.0


# --- internal state ----------------------------------------------------------------------------


def test_states_and_rates():
    np.testing.assert_array_equal(dea.relaxed_state(0.0, MATERIAL, GEOMETRY), dea.bonded_state(MATERIAL))
    xi = dea.bonded_state(MATERIAL)
    np.testing.assert_allclose(dea.internal_rates(0.0, xi, MATERIAL, GEOMETRY), 0.0, atol=1e-15)
    rates = dea.internal_rates(2e-3, xi, MATERIAL, GEOMETRY)
    assert rates.shape == (dea.state_size(MATERIAL),)
    # Sector I shortened, Sector II lengthened along y: their dashpots follow.
    assert rates[1] < 0.0 < rates[3]
    relaxed = dea.relaxed_state(2e-3, MATERIAL, GEOMETRY)
    np.testing.assert_allclose(dea.internal_rates(2e-3, relaxed, MATERIAL, GEOMETRY), 0.0, atol=1e-12)


# --- quasi-static solvers ----------------------------------------------------------------------


@pytest.mark.parametrize("voltage", [1000.0, 2000.0, 3000.0])
@pytest.mark.parametrize("geometry", [GEOMETRY, OFFSET])
def test_neo_hookean_stroke_against_closed_form_tensions(voltage, geometry):
    # Independent: the neo-Hookean sector tensions written out by hand,
    # N = (L_z mu / lam_x)(lam_y - lam_x^-2 lam_y^-3), minus eps V^2 lam_x lam_y / L_z in
    # Sector II; the stroke is where they balance.
    m = NEO_HOOKEAN
    lam_x, lz, mu = m.prestretch, m.unstretched_thickness_m, m.shear_modulus_a_pa
    l_i, l_ii = geometry.sector_length_i_m, geometry.sector_length_ii_m

    def tension(lam_y):
        return (lz * mu / lam_x) * (lam_y - lam_x**-2 * lam_y**-3)

    def balance(u):
        lam_i, lam_ii = lam_x * (l_i - u) / l_i, lam_x * (l_ii + u) / l_ii
        return tension(lam_i) - tension(lam_ii) + m.permittivity_f_per_m * voltage**2 * lam_x * lam_ii / lz

    expected = brentq(balance, 1e-9, 0.5 * l_i, xtol=1e-15)
    assert _solve(voltage, m, geometry) == pytest.approx(expected, rel=1e-8)


def test_step_with_a_linear_spring_load():
    # F_D(u) = k u, with F_D from the library's own force law: checks the solver's root,
    # and that a load shortens the stroke.
    k = 30.0

    def spring(u):
        return k * u

    u_star = _solve(4000.0, resisting_force=spring)
    assert dea.dea_force_relaxed(u_star, 0.0, 4000.0, MATERIAL, GEOMETRY) == pytest.approx(
        k * u_star, rel=1e-9
    )
    assert u_star < _solve(4000.0)


def test_step_against_a_load_discontinuous_at_zero_that_refuses_u_below_zero():
    blocked = dea.dea_force_relaxed(0.0, 0.0, 4000.0, MATERIAL, GEOMETRY)

    def preload(value):
        def force(u):
            if u <= 0.0:
                raise ValueError(f"u={u!r} outside the mechanism's domain (0, ...]")
            return value

        return force

    assert _solve(4000.0, resisting_force=preload(1.01 * blocked)) == 0.0
    u_star = _solve(4000.0, resisting_force=preload(0.5 * blocked))
    assert dea.dea_force_relaxed(u_star, 0.0, 4000.0, MATERIAL, GEOMETRY) == pytest.approx(
        0.5 * blocked, rel=1e-9
    )


def test_step_crosses_a_resisting_hump_it_can_overcome():
    # A toy bi-stable load: a hump of height `peak` over 0 < u < 2 mm, then zero. Below the
    # membrane's force over the hump the shuttle passes it and stops at the I-DEA stroke;
    # above it, it stops on the hump's rising flank.
    def hump(peak):
        return lambda u: peak * math.sin(math.pi * u / 2e-3) if u < 2e-3 else 0.0

    free = _solve(4000.0)
    assert _solve(4000.0, resisting_force=hump(0.05)) == pytest.approx(free, rel=1e-9)
    stuck = _solve(4000.0, resisting_force=hump(0.5))
    assert 0.0 < stuck < 1e-3


def test_instantaneous_stroke_is_shorter_than_relaxed():
    xi = dea.bonded_state(MATERIAL)
    assert 0.0 < _solve(4000.0, xi=xi) < _solve(4000.0)


def test_output_force_vanishes_at_the_stroke_and_falls_with_u():
    u_star = _solve(3000.0)
    assert dea.output_force(u_star, 3000.0, material=MATERIAL, geometry=GEOMETRY) == pytest.approx(
        0.0, abs=1e-12
    )
    u = np.linspace(0.0, u_star, 20)
    forces = dea.output_force(u, 3000.0, material=MATERIAL, geometry=GEOMETRY)
    assert np.all(np.diff(forces) < 0.0)
    loaded = dea.output_force(
        u, 3000.0, resisting_force=lambda x: 10.0 * x, material=MATERIAL, geometry=GEOMETRY
    )
    np.testing.assert_allclose(forces - loaded, 10.0 * u, rtol=1e-12)


def test_sweep_gives_nan_where_the_step_fails():
    v_c = dea.pull_in_voltage(material=MATERIAL, geometry=GEOMETRY)
    voltages = [1000.0, 2000.0, 3000.0, 4000.0, 1.05 * v_c]
    u = dea.step_displacements(voltages, material=MATERIAL, geometry=GEOMETRY)
    assert np.all(np.diff(u[:4]) > 0.0)
    assert math.isnan(u[4])
    assert u[3] == _solve(4000.0)


def test_pull_in_is_raised_above_the_pull_in_voltage_and_not_below():
    v_c = dea.pull_in_voltage(material=MATERIAL, geometry=GEOMETRY)
    # Sector II loses its tension at rest at V_rest = t_p sqrt(sigma_A(lam_p) / eps): an
    # upper bound, reached only without any stroke.
    sigma_rest = cauchy_stress(4.5, 4.5, 4.5, 4.5, 0.0, MATERIAL)[1]
    v_rest = MATERIAL.prestretched_thickness_m * math.sqrt(sigma_rest / MATERIAL.permittivity_f_per_m)
    assert 4000.0 < v_c < v_rest
    below = _solve(0.999 * v_c)
    assert 0.0 < below < GEOMETRY.sector_length_i_m
    with pytest.raises(NoEquilibriumError) as info:
        _solve(1.001 * v_c)
    assert info.value.reason == "pull-in"
    # There Sector II has just lost its tension, so its smaller in-plane stress is zero.
    lam_x, _, lam_y = dea.sector_stretches(info.value.where, MATERIAL, GEOMETRY)
    field = field_v_per_m(1.001 * v_c, lam_x, lam_y, MATERIAL)
    assert min(cauchy_stress(lam_x, lam_y, lam_x, lam_y, field, MATERIAL)) == pytest.approx(0.0, abs=1e-3)
    with pytest.raises(NoEquilibriumError) as info:
        _solve(1.01 * v_rest)
    assert (info.value.reason, info.value.where) == ("pull-in", 0.0)


def test_loss_of_tension_comes_before_the_membrane_stiffness_turns_negative():
    # Just below the pull-in the equilibrium reached is still stiff: the scan does not need
    # to watch -dF_D/du.
    voltage = 0.999 * dea.pull_in_voltage(material=MATERIAL, geometry=GEOMETRY)
    u_star, h = _solve(voltage), 1e-7
    k = -(
        dea.dea_force_relaxed(u_star + h, 0.0, voltage, MATERIAL, GEOMETRY)
        - dea.dea_force_relaxed(u_star - h, 0.0, voltage, MATERIAL, GEOMETRY)
    ) / (2 * h)
    assert k > 0.1 * _hand_stiffness(0.0, MATERIAL, GEOMETRY, instantaneous=False)


def test_breakdown_on_the_way_and_at_rest():
    weak = dataclasses.replace(MATERIAL, breakdown_field_v_per_m=9e7)
    # E = (V / t_p)(1 + u / l_II0) reaches 90 MV/m at u = l_II0 (9e7 t_p / V - 1), before the
    # 4 kV stroke of about 4 mm.
    expected = GEOMETRY.sector_length_ii_m * (9e7 * MATERIAL.prestretched_thickness_m / 4000.0 - 1)
    with pytest.raises(NoEquilibriumError) as info:
        _solve(4000.0, weak)
    assert info.value.reason == "breakdown"
    assert info.value.where == pytest.approx(expected, rel=1e-12)
    with pytest.raises(NoEquilibriumError) as info:
        _solve(4500.0, weak)
    assert (info.value.reason, info.value.where) == ("breakdown", 0.0)


def test_travel_limit_is_the_frame_reason():
    with pytest.raises(NoEquilibriumError) as info:
        _solve(4000.0, u_max_m=1e-3)
    assert info.value.reason == "frame"
    assert info.value.where == pytest.approx(1e-3)
    with pytest.raises(ValueError, match="u_max_m"):
        _solve(4000.0, u_max_m=30e-3)
    with pytest.raises(ValueError, match="voltage_v"):
        _solve(-1.0)


def test_zero_voltage_does_not_move():
    assert _solve(0.0) == 0.0
