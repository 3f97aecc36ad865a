"""Tests of bistable_robot.physics.elastomer against closed forms and independent derivations."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from bistable_robot.physics.elastomer import (
    Elastomer,
    cauchy_stress,
    exponential_rate,
    field_v_per_m,
    free_energy_density_j_per_m3,
    internal_rates,
    maxwell_stress_pa,
)

# The single-branch closed forms hold for one branch (the paper's two-network law); the
# N-branch tests below check the spectrum against them.
MATERIAL = Elastomer(branch_count=1)
# Gent with J -> infinity is neo-Hookean; 1e12 leaves (I1 - 3)/J below 1e-10 here.
NEO_HOOKEAN = dataclasses.replace(MATERIAL, locking_a=1e12, locking_b=1e12)


# --- parameters ------------------------------------------------------------------------------


def test_derived_values_match_the_literature_check_numbers():
    # docs/sources.md, Elastomer (VHB 4910): tau about 0.6 s, t_p 49.4 um, 4 kV Maxwell stress 0.27 MPa.
    assert MATERIAL.branch_1_time_s == pytest.approx(0.607, rel=1e-12)  # Wang 2016's fastest
    assert MATERIAL.prestretched_thickness_m == pytest.approx(49.4e-6, rel=1e-3)
    assert MATERIAL.permittivity_f_per_m == pytest.approx(4.8 * 8.8541878128e-12, rel=1e-9)
    field = 4000.0 / MATERIAL.prestretched_thickness_m
    assert maxwell_stress_pa(field, MATERIAL) == pytest.approx(0.27e6, rel=0.05)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("shear_modulus_a_pa", -1.0),
        ("branch_1_modulus_pa", 0.0),
        ("locking_a", 0.0),
        ("locking_b", -5.0),
        ("branch_4_time_s", 0.0),
        ("branch_count", 0),
        ("branch_count", 7),
        ("branch_count", 2.5),
        ("relative_permittivity", 0.5),
        ("unstretched_thickness_m", 0.0),
        ("breakdown_field_v_per_m", -1.0),
        ("prestretch", 0.9),
        ("prestretch", math.nan),
        ("shear_modulus_a_pa", math.inf),
    ],
)
def test_bad_parameters_raise_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        Elastomer(**{field: value})


def test_prestretch_beyond_locking_is_refused():
    # 2 * 8^2 - 3 = 125 > J_A = 100: the frame could not hold that pre-stretch.
    with pytest.raises(ValueError, match="prestretch"):
        Elastomer(prestretch=8.0)
    Elastomer(prestretch=7.0)  # 2 * 49 - 3 = 95 < 100: fine


def test_state_beyond_locking_raises():
    with pytest.raises(ValueError, match="network A"):
        cauchy_stress(9.0, 9.0, 9.0, 9.0, 0.0, MATERIAL)


# --- stress ----------------------------------------------------------------------------------


@pytest.mark.parametrize("lam", [0.7, 1.0, 1.5, 3.0, 5.0])
def test_neo_hookean_uniaxial_tension(lam):
    # Incompressible neo-Hookean bar pulled along x, free laterally: lam_y = lam_z = lam^-1/2
    # and sigma_x = mu (lam^2 - 1/lam) (textbook result). Network B relaxed (xi = lam) adds
    # nothing; network B fresh (xi = 1) adds its own modulus.
    lam_y = lam**-0.5
    mu_a, mu_b = NEO_HOOKEAN.shear_modulus_a_pa, NEO_HOOKEAN.branch_1_modulus_pa
    sx, sy = cauchy_stress(lam, lam_y, lam, lam_y, 0.0, NEO_HOOKEAN)
    assert sx == pytest.approx(mu_a * (lam**2 - 1 / lam), rel=1e-6)
    assert abs(sy) < 1e-9 * mu_a
    sx, sy = cauchy_stress(lam, lam_y, 1.0, 1.0, 0.0, NEO_HOOKEAN)
    assert sx == pytest.approx((mu_a + mu_b) * (lam**2 - 1 / lam), rel=1e-6)
    assert abs(sy) < 1e-9 * mu_a


@pytest.mark.parametrize("lam", [1.05, 1.2, 2 ** (1 / 3), 1.5, 2.0])
def test_neo_hookean_free_membrane_under_voltage(lam):
    # Zhao & Suo (APL 91, 061921, 2007): a free equal-biaxial neo-Hookean membrane under
    # voltage V stands at lam where V / L_z = sqrt(mu / eps) sqrt(lam^-2 - lam^-8); the peak,
    # 0.687 L_z sqrt(mu/eps) at lam = 2^(1/3), is the classical pull-in.
    m = NEO_HOOKEAN
    mu, eps, lz = m.shear_modulus_a_pa, m.permittivity_f_per_m, m.unstretched_thickness_m
    voltage = lz * math.sqrt(mu / eps) * math.sqrt(lam**-2 - lam**-8)
    field = field_v_per_m(voltage, lam, lam, m)
    sx, sy = cauchy_stress(lam, lam, lam, lam, field, m)
    assert abs(sx) < 1e-6 * mu and abs(sy) < 1e-6 * mu
    peak = lz * math.sqrt(mu / eps) * math.sqrt(2 ** (-2 / 3) - 2 ** (-8 / 3))
    assert peak == pytest.approx(0.687 * lz * math.sqrt(mu / eps), rel=1e-3)


@settings(max_examples=100, deadline=None)
@given(
    lam_x=st.floats(0.6, 5.0),
    lam_y=st.floats(0.6, 5.0),
    ratio_x=st.floats(0.6, 1.6),
    ratio_y=st.floats(0.6, 1.6),
)
def test_stress_is_the_derivative_of_the_gent_energy(lam_x, lam_y, ratio_x, ratio_y):
    # Plane stress: sigma_i = lam_i dW/dlam_i with W(lam_x, lam_y) at fixed xi (Eq. 1 and its
    # x twin), checked by central differences of the energy, an independent route.
    xi_x, xi_y = lam_x / ratio_x, lam_y / ratio_y

    def energy(lx, ly):
        w_a, w_b = free_energy_density_j_per_m3(lx, ly, xi_x, xi_y, MATERIAL)
        return w_a + w_b

    h = 1e-6
    sx_fd = lam_x * (energy(lam_x * (1 + h), lam_y) - energy(lam_x * (1 - h), lam_y)) / (2 * h * lam_x)
    sy_fd = lam_y * (energy(lam_x, lam_y * (1 + h)) - energy(lam_x, lam_y * (1 - h))) / (2 * h * lam_y)
    sx, sy = cauchy_stress(lam_x, lam_y, xi_x, xi_y, 0.0, MATERIAL)
    scale = MATERIAL.shear_modulus_a_pa * (1 + lam_x**2 + lam_y**2)
    assert sx == pytest.approx(sx_fd, abs=1e-6 * scale)
    assert sy == pytest.approx(sy_fd, abs=1e-6 * scale)


def test_maxwell_stress_enters_both_components():
    field = 5e7
    sx0, sy0 = cauchy_stress(4.5, 5.0, 4.0, 4.8, 0.0, MATERIAL)
    sx, sy = cauchy_stress(4.5, 5.0, 4.0, 4.8, field, MATERIAL)
    expected = MATERIAL.permittivity_f_per_m * field**2
    assert sx0 - sx == pytest.approx(expected, rel=1e-12)
    assert sy0 - sy == pytest.approx(expected, rel=1e-12)


# --- flow rule -------------------------------------------------------------------------------


def _relax(lam_x, lam_y, xi0, t_end, material=MATERIAL):
    def rhs(_, xi):
        return np.array(internal_rates(lam_x, lam_y, xi[0], xi[1], material)).ravel()

    return solve_ivp(rhs, (0.0, t_end), xi0, method="LSODA", rtol=1e-10, atol=1e-12, dense_output=True)


@pytest.mark.parametrize("base", [1.0, 4.5])
def test_relaxation_at_fixed_stretch_is_exponential_in_the_linear_regime(base):
    # Small step (0.1 %) from a relaxed state, about the unstretched film and about the
    # pre-stretch: ln xi_i -> ln lam_i as 1 - exp(-t/tau), tau = eta/mu_B. Nonlinear
    # corrections are of the order of the strain, so 0.5 % of the step is the tolerance.
    lam = np.array([base * 1.001, base * 0.9995])
    tau = MATERIAL.branch_1_time_s
    sol = _relax(lam[0], lam[1], [base, base], 5 * tau)
    t = np.linspace(0.0, 5 * tau, 51)
    log_xi = np.log(sol.sol(t) / base)
    expected = np.log(lam / base)[:, None] * (1 - np.exp(-t / tau))
    step = np.abs(np.log(lam / base))[:, None]
    assert np.all(np.abs(log_xi - expected) <= 5e-3 * step)


def test_relaxation_at_large_stretch_ends_at_xi_equal_lam():
    # A 22 % sudden stretch in y from the relaxed pre-stretch: network B must relax fully,
    # monotonically, and network A alone then carries the stress.
    lam_x, lam_y = 4.5, 5.5
    tau = MATERIAL.branch_1_time_s
    sol = _relax(lam_x, lam_y, [4.5, 4.5], 40 * tau)
    assert sol.y[0, -1] == pytest.approx(lam_x, rel=1e-6)
    assert sol.y[1, -1] == pytest.approx(lam_y, rel=1e-6)
    assert np.all(np.diff(sol.y[1]) >= -1e-9)  # integrator noise near the end is ~1e-11
    sx, sy = cauchy_stress(lam_x, lam_y, *sol.y[:, -1], 0.0, MATERIAL)
    sx_a, sy_a = cauchy_stress(lam_x, lam_y, lam_x, lam_y, 0.0, MATERIAL)
    assert (sx, sy) == pytest.approx((sx_a, sy_a), rel=1e-5)


@settings(max_examples=50, deadline=None)
@given(lam_x=st.floats(0.5, 6.0), lam_y=st.floats(0.5, 6.0))
def test_linearised_relaxation_time_is_eta_over_mu_b(lam_x, lam_y):
    # Hand linearisation: d ln xi_i / dt = (mu_B / eta) (ln lam_i - ln xi_i) about xi = lam,
    # so the Jacobian of d ln xi/dt with respect to ln xi is -I / tau, at any stretch.
    h = 1e-6
    jac = np.empty((2, 2))
    for j in range(2):
        log_xi = np.log([lam_x, lam_y])
        plus, minus = log_xi.copy(), log_xi.copy()
        plus[j] += h
        minus[j] -= h
        rates = []
        for lx in (plus, minus):
            xi = np.exp(lx)
            rates.append(np.array(internal_rates(lam_x, lam_y, xi[0], xi[1], MATERIAL)).ravel() / xi)
        jac[:, j] = (rates[0] - rates[1]) / (2 * h)
    np.testing.assert_allclose(jac, -np.eye(2) / MATERIAL.branch_1_time_s, atol=1e-6)


@settings(max_examples=200, deadline=None)
@given(
    lam_x=st.floats(0.5, 6.0),
    lam_y=st.floats(0.5, 6.0),
    ratio_x=st.floats(0.5, 2.0),
    ratio_y=st.floats(0.5, 2.0),
)
def test_dissipation_is_eta_weighted_squares_and_never_negative(lam_x, lam_y, ratio_x, ratio_y):
    # Dissipation = -dW_B/dt at fixed lam along the flow, taken from the energy by a central
    # difference along xi(t); the flow rule d_i = (s_i - mean s)/(2 eta) makes it
    # 2 eta (d_x^2 + d_y^2 + d_z^2) with d_z = -(d_x + d_y).
    xi = np.array([lam_x / ratio_x, lam_y / ratio_y])
    rates = np.array(internal_rates(lam_x, lam_y, xi[0], xi[1], MATERIAL)).ravel()
    d = rates / xi
    h = 1e-7 / max(np.max(np.abs(d)), 1e-12)
    w_plus = free_energy_density_j_per_m3(lam_x, lam_y, *(xi * np.exp(d * h)), MATERIAL)[1]
    w_minus = free_energy_density_j_per_m3(lam_x, lam_y, *(xi * np.exp(-d * h)), MATERIAL)[1]
    dissipation = -(w_plus - w_minus) / (2 * h)
    squares = 2 * MATERIAL.branches[0].viscosity_pa_s * (d[0] ** 2 + d[1] ** 2 + (d[0] + d[1]) ** 2)
    assert dissipation == pytest.approx(squares, rel=1e-5, abs=1e-9 * MATERIAL.branch_1_modulus_pa)
    assert dissipation >= -1e-9 * MATERIAL.branch_1_modulus_pa


def _creep(load_pa, t_end, material=MATERIAL):
    """Uniaxial creep in x at fixed nominal stress: returns (t, lam_x(t)).

    Free in y and z, so lam_y = lam_z = lam_x^-1/2 and, by the same symmetry of the flow,
    xi_y = xi_x^-1/2; the true stress is load * lam_x.
    """

    def lam_of(xi_x):
        def residual(lam):
            return cauchy_stress(lam, lam**-0.5, xi_x, xi_x**-0.5, 0.0, material)[0] - load_pa * lam

        return brentq(residual, 0.9, 3.0, xtol=1e-15)

    def rhs(_, y):
        lam = lam_of(y[0])
        dxi_x, dxi_y = (float(r[0]) for r in internal_rates(lam, lam**-0.5, y[0], y[0] ** -0.5, material))
        # The symmetry xi_y = xi_x^-1/2 must be one the flow rule keeps.
        assert dxi_y == pytest.approx(-0.5 * y[0] ** -1.5 * dxi_x, rel=1e-9, abs=1e-15)
        return [dxi_x]

    sol = solve_ivp(rhs, (0.0, t_end), [1.0], method="LSODA", rtol=1e-10, atol=1e-13, dense_output=True)
    t = np.linspace(0.0, t_end, 41)
    return t, np.array([lam_of(x) for x in sol.sol(t)[0]])


def test_creep_at_small_load_follows_the_standard_linear_solid():
    # Small strain: spring A (3 mu_A) parallel to a Maxwell arm (3 mu_B, tau = eta/mu_B).
    # With e the arm's elastic strain, s = 3 mu_A eps + 3 mu_B e and d(eps - e)/dt = e/tau;
    # at fixed s, de/dt (1 + mu_B/mu_A) = -e/tau: the strain jumps to s/(3(mu_A+mu_B)) and
    # creeps to s/(3 mu_A) with the retardation time tau (mu_A + mu_B)/mu_A.
    # Tolerance: 1 % of the final strain (nonlinearity of the order of the strain, 1e-3).
    m = MATERIAL
    mu_a, mu_b = m.shear_modulus_a_pa, m.branch_1_modulus_pa
    load = 3e-3 * mu_a
    tau_c = m.branch_1_time_s * (mu_a + mu_b) / mu_a
    t, lam = _creep(load, 6 * tau_c)
    eps0, eps_inf = load / (3 * (mu_a + mu_b)), load / (3 * mu_a)
    expected = eps_inf - (eps_inf - eps0) * np.exp(-t / tau_c)
    assert np.all(np.abs(np.log(lam) - expected) <= 1e-2 * eps_inf)


def test_creep_at_large_load_runs_from_two_networks_to_network_a():
    # Large load: the instant response has both Gent networks (xi = 1, lam_e = lam), the
    # long-time one network A alone; both from the hand-derived uniaxial Gent law
    # s = mu (lam - lam^-2) / (1 - (lam^2 + 2/lam - 3)/J).
    m = MATERIAL
    load = 0.5 * m.shear_modulus_a_pa

    def gent(lam, mu, j):
        return mu * (lam - lam**-2) / (1 - (lam**2 + 2 / lam - 3) / j)

    lam_0 = brentq(
        lambda lam: (
            gent(lam, m.shear_modulus_a_pa, m.locking_a)
            + gent(lam, m.branch_1_modulus_pa, m.locking_b)
            - load
        ),
        1.0,
        3.0,
    )
    lam_inf = brentq(lambda lam: gent(lam, m.shear_modulus_a_pa, m.locking_a) - load, 1.0, 3.0)
    _, lam = _creep(load, 40 * m.branch_1_time_s)
    assert lam[0] == pytest.approx(lam_0, rel=1e-9)
    assert lam[-1] == pytest.approx(lam_inf, rel=1e-5)
    assert np.all(np.diff(lam) > 0)


# --- integrator helper -----------------------------------------------------------------------


@pytest.mark.parametrize("dt", [1e-4, 0.1, 5.0])
def test_exponential_rate_makes_an_euler_step_exact(dt):
    tau, current, target = 0.6, np.array([4.5, 4.0]), np.array([5.0, 4.5])
    rate = exponential_rate(current, target, tau, dt)
    np.testing.assert_allclose(
        current + dt * rate, target + (current - target) * math.exp(-dt / tau), rtol=1e-12
    )
    if dt < 1e-3 * tau:
        np.testing.assert_allclose(rate, (target - current) / tau, rtol=1e-3)


def test_exponential_rate_refuses_bad_times():
    with pytest.raises(ValueError, match="tau_s"):
        exponential_rate(1.0, 2.0, 0.0, 1e-3)
    with pytest.raises(ValueError, match="dt_s"):
        exponential_rate(1.0, 2.0, 0.6, -1e-3)


# --- the spectrum: N branches ------------------------------------------------------------------

SPECTRUM = Elastomer()  # the default: four branches, 1 ms to 0.607 s


def _split(material, parts):
    """``material``'s branch 1 cut into ``parts`` identical branches of 1/parts its modulus."""
    changes = {"branch_count": parts}
    for k in range(1, parts + 1):
        changes[f"branch_{k}_modulus_pa"] = material.branch_1_modulus_pa / parts
        changes[f"branch_{k}_time_s"] = material.branch_1_time_s
    return dataclasses.replace(material, **changes)


@settings(max_examples=50, deadline=None)
@given(lam_x=st.floats(0.6, 5.0), lam_y=st.floats(0.6, 5.0), ratio=st.floats(0.7, 1.4))
def test_one_branch_cut_in_identical_branches_is_the_same_law(lam_x, lam_y, ratio):
    # Three branches of mu_B / 3, same time and state: stress, energy and rates of one branch
    # of mu_B (so the single-branch closed forms above hold for the N-branch law), to round-off.
    split = _split(MATERIAL, 3)
    xi_x, xi_y = lam_x / ratio, lam_y * ratio
    one = cauchy_stress(lam_x, lam_y, xi_x, xi_y, 1e7, MATERIAL)
    three = cauchy_stress(lam_x, lam_y, xi_x, xi_y, 1e7, split)
    np.testing.assert_allclose(three, one, rtol=1e-12, atol=1e-9)
    w1 = free_energy_density_j_per_m3(lam_x, lam_y, xi_x, xi_y, MATERIAL)
    w3 = free_energy_density_j_per_m3(lam_x, lam_y, xi_x, xi_y, split)
    np.testing.assert_allclose(w3, w1, rtol=1e-12)
    r1 = np.array(internal_rates(lam_x, lam_y, xi_x, xi_y, MATERIAL))
    r3 = np.array(internal_rates(lam_x, lam_y, xi_x, xi_y, split))
    np.testing.assert_allclose(r3, np.repeat(r1, 3, axis=1), rtol=1e-12)


def test_stress_relaxation_is_the_prony_series_of_the_branches():
    # A 0.1 % step in y from the relaxed pre-stretch, held: in the linear regime each branch
    # relaxes on its own time, so sigma_y(t) - sigma_y(inf) = sum_k s_k exp(-t / tau_k), with
    # s_k the stress branch k alone carries just after the step (every other branch relaxed).
    # Integrated as one ODE in all branches (LSODA) over 1e-4 to 3 s; tolerance 0.5 % of the
    # initial overstress (nonlinearity of the order of the strain).
    m, base = SPECTRUM, 4.5
    lam_x, lam_y = base, base * 1.001
    n = m.branch_count

    def rhs(_, y):
        return np.concatenate(internal_rates(lam_x, lam_y, y[:n], y[n:], m))

    sol = solve_ivp(
        rhs, (0.0, 3.0), np.full(2 * n, base), method="LSODA", rtol=1e-11, atol=1e-13, dense_output=True
    )
    relaxed = cauchy_stress(lam_x, lam_y, lam_x, lam_y, 0.0, m)[1]
    alone = []
    for k in range(n):
        xi_x, xi_y = np.full(n, lam_x), np.full(n, lam_y)
        xi_x[k], xi_y[k] = base, base
        alone.append(cauchy_stress(lam_x, lam_y, xi_x, xi_y, 0.0, m)[1] - relaxed)
    t = np.geomspace(1e-4, 3.0, 40)
    expected = sum(s * np.exp(-t / tau) for s, tau in zip(alone, m.branch_times_s, strict=True))
    actual = (
        np.array([cauchy_stress(lam_x, lam_y, *np.split(sol.sol(ti), 2), 0.0, m)[1] for ti in t]) - relaxed
    )
    assert np.max(np.abs(actual - expected)) <= 5e-3 * sum(alone)


@settings(max_examples=100, deadline=None)
@given(
    lam_x=st.floats(0.6, 5.0),
    lam_y=st.floats(0.6, 5.0),
    ratios=st.lists(st.floats(0.6, 1.6), min_size=8, max_size=8),
)
def test_dissipation_of_the_spectrum_is_never_negative(lam_x, lam_y, ratios):
    # Each branch dissipates 2 eta_k |d_k|^2 >= 0 (the single-branch test above); the
    # spectrum's total, -dW_B/dt along the flow from the energy, is their sum.
    m = SPECTRUM
    xi_x, xi_y = lam_x / np.array(ratios[:4]), lam_y / np.array(ratios[4:])
    rx, ry = internal_rates(lam_x, lam_y, xi_x, xi_y, m)
    dx, dy = rx / xi_x, ry / xi_y
    h = 1e-7 / max(np.max(np.abs(np.concatenate([dx, dy]))), 1e-12)
    w_plus = free_energy_density_j_per_m3(lam_x, lam_y, xi_x * np.exp(dx * h), xi_y * np.exp(dy * h), m)[1]
    w_minus = free_energy_density_j_per_m3(lam_x, lam_y, xi_x * np.exp(-dx * h), xi_y * np.exp(-dy * h), m)[1]
    dissipation = -(w_plus - w_minus) / (2 * h)
    eta = m.branch_moduli_pa * m.branch_times_s
    squares = np.sum(2 * eta * (dx**2 + dy**2 + (dx + dy) ** 2))
    assert dissipation == pytest.approx(squares, rel=1e-5, abs=1e-9 * m.branch_1_modulus_pa)
    assert dissipation >= -1e-9 * m.branch_1_modulus_pa


def test_a_state_with_the_wrong_number_of_branches_is_refused():
    with pytest.raises(ValueError, match="branches"):
        cauchy_stress(4.5, 4.5, np.full((3,), 4.5)[:, None] * np.ones((3, 2)), 4.5, 0.0, SPECTRUM)
