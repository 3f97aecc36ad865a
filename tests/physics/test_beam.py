"""Tests of the elliptic-integral link against the paper's equations, analytic limits and
an independent discretised energy minimisation (tests/elastica_reference.py)."""

import math

import numpy as np
import pytest
from elastica_reference import minimise_rod
from scipy.special import ellipeinc, ellipkinc

from bistable_robot.physics import beam
from bistable_robot.util.errors import NoSolutionError

SPAN, BIAS = 21.0, 4.0  # mm, nominal geometry (h = 4 mm)
LENGTH = math.hypot(SPAN, BIAS)
THETA0 = math.atan2(BIAS, SPAN)


def target(d_over_h):
    """Guided end (units of L) for shuttle displacement d = d_over_h * h."""
    d = d_over_h * BIAS / LENGTH
    return 1.0 - d * math.sin(THETA0), -d * math.cos(THETA0)


def paper_end(k, psi, phi1, phi2):
    """Paper Eqs. 3-5 as printed, with scipy's ellipkinc / ellipeinc."""
    m = k * k
    d_f = ellipkinc(phi2, m) - ellipkinc(phi1, m)
    d_e = ellipeinc(phi2, m) - ellipeinc(phi1, m)
    y = -(2 * k * math.cos(psi) * (math.cos(phi1) - math.cos(phi2)) + math.sin(psi) * (2 * d_e - d_f)) / d_f
    x = -(2 * k * math.sin(psi) * (math.cos(phi2) - math.cos(phi1)) + math.cos(psi) * (2 * d_e - d_f)) / d_f
    return x, y, d_f**2


def continued(d_over_h_values, branch):
    """Follow one point-symmetric branch from d = h along the given displacements."""
    seeds = tuple(s for s in beam.link_equilibria(*target(1.0)) if s.branch == branch)
    out = []
    lead_in = np.linspace(1.0, d_over_h_values[0], 21)[1:-1]
    for value in [*lead_in, *d_over_h_values]:
        sol = beam.point_symmetric_solution(*target(value), branch, (seeds[0].v, seeds[0].w))
        assert sol is not None, value
        out.append(sol)
        seeds = (sol,)
    return out[len(lead_in) :]


@pytest.mark.parametrize("v", [-2.0, 0.0, 1.5])
@pytest.mark.parametrize(
    ("branch", "w"), [("S+", 0.7), ("S+", 2.5), ("S+", 4.0), ("S-", 1.2), ("S-", 3.0), ("S-", 5.5)]
)
def test_point_symmetric_family_is_paper_eqs_3_to_8(branch, w, v):
    raw = beam.point_symmetric_end(v, w, 1.0 if branch == "S+" else -1.0)
    out = {key: float(val) for key, val in raw.items()}
    # Eq. 8 at both ends (theta1 = theta2 = 0).
    for phi in (out["phi1"], out["phi2"]):
        assert out["k"] * math.sin(phi) == pytest.approx(math.cos(0.5 * out["psi"]), abs=1e-14)
    x, y, alpha = paper_end(out["k"], out["psi"], out["phi1"], out["phi2"])
    assert (out["x"], out["y"], out["alpha"]) == pytest.approx((x, y, alpha), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("d_over_h", [0.01, 0.5, 1.0, 1.3])
def test_second_mode_closed_form_solves_paper_equations(d_over_h):
    x, y = target(d_over_h)
    sol = beam.two_inflection_solution(x, y)
    assert sol.phi2 - sol.phi1 == pytest.approx(2 * math.pi)  # the paper's second mode
    assert paper_end(sol.k, sol.psi, sol.phi1, sol.phi2)[:2] == pytest.approx((x, y), abs=1e-13)
    # The other root of Eq. 8, phi1 -> pi - phi1, is the mirror shape: same end, same force.
    mirror = paper_end(sol.k, sol.psi, math.pi - sol.phi1, 3 * math.pi - sol.phi1)
    assert mirror[:2] == pytest.approx((x, y), abs=1e-13)
    assert sol.force_x * y - sol.force_y * x == pytest.approx(0.0, abs=1e-12)  # force along the chord
    assert sol.n_inflections == 2


def test_second_mode_ends_where_it_merges_with_the_s_shape():
    # Past about 1.33 h the end tangents leave the swing of the two-inflection shape.
    assert beam.two_inflection_solution(*target(1.3)) is not None
    assert beam.two_inflection_solution(*target(1.4)) is None


@pytest.mark.parametrize("d_over_h", [0.5, 1.0, 1.5, 1.95])
def test_shapes_reproduce_clamps_end_and_energy(d_over_h):
    x, y = target(d_over_h)
    for sol in beam.link_equilibria(x, y):
        if sol.energy > 100:  # tight loops under huge tension: too thin to integrate here
            continue
        shape = beam.link_shape(sol, 40001)
        assert shape["theta"][0] == pytest.approx(0.0, abs=1e-9)
        assert shape["theta"][-1] == pytest.approx(0.0, abs=1e-9)
        assert (shape["x"][-1], shape["y"][-1]) == pytest.approx((x, y), abs=1e-7)
        curvature = np.gradient(shape["theta"], shape["s"])
        bending = 0.5 * np.trapezoid(curvature**2, shape["s"])
        assert bending == pytest.approx(sol.energy, rel=1e-5)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_small_sway_is_linear_fixed_guided_beam(sign):
    # Linear theory: a guided end offset by delta needs F = 12 EI delta / L**3 and, for the
    # cubic shape, shortens by 0.6 delta**2, so at that end position the axial force is 0.
    delta = 1e-3
    sol, margin = beam.select_stable(beam.link_equilibria(1.0 - 0.6 * delta**2, sign * delta))
    assert sol.force_y == pytest.approx(12.0 * sign * delta, rel=1e-4)
    assert abs(sol.force_x) < 1e-3 * abs(sol.force_y)
    assert sol.branch == ("S+" if sign > 0 else "S-")
    assert sol.n_inflections == 1
    assert margin > 0


def test_start_of_stroke_recovers_clamped_buckling_loads():
    # As d -> 0+ the chord shortens at first order, so the link buckles: the two-inflection
    # shape at the first clamped-clamped load 4 pi**2 and the point-symmetric one at the
    # second (antisymmetric mode, 80.763).
    assert beam.two_inflection_solution(*target(1e-10)).alpha == pytest.approx(4 * math.pi**2, rel=1e-8)
    # The S shape also couples to the transverse offset, so it converges as sqrt(d): one
    # Richardson step from d = 1e-5 h and 1e-7 h removes that term.
    path = continued([*np.geomspace(0.5, 1e-5, 25), *np.geomspace(1e-5, 1e-7, 9)[1:]], "S-")
    a5, a7 = path[24].alpha, path[-1].alpha
    assert a7 == pytest.approx(beam.SECOND_CLAMPED_BUCKLING_ALPHA, rel=1e-4)
    assert (10 * a7 - a5) / 9 == pytest.approx(beam.SECOND_CLAMPED_BUCKLING_ALPHA, rel=1e-6)
    assert path[-1].n_inflections == 3


def test_stability_of_the_branches():
    # Lowest energy per branch (also found: tight loops under huge tension, energy > 1000).
    at_centre = {s.branch: s for s in sorted(beam.link_equilibria(*target(1.0)), key=lambda s: -s.energy)}
    assert beam.stability_margin(at_centre["C"]) > 1.0
    assert beam.stability_margin(at_centre["S-"]) < -1.0
    assert beam.stability_margin(at_centre["S+"]) < -1.0
    assert beam.select_stable(list(at_centre.values()))[0].branch == "C"
    past = beam.link_equilibria(*target(1.5))
    chosen, margin = beam.select_stable(past)
    assert chosen.branch == "S-"
    assert margin > 1.0
    assert chosen.n_inflections == 1


@pytest.mark.parametrize(
    ("d_over_h", "branch", "falls_to"), [(1.0, "C", "C"), (1.0, "S-", "C"), (1.5, "S-", "S-")]
)
def test_stability_against_direct_energy_minimisation(d_over_h, branch, falls_to):
    # Start a discretised rod (100 pieces, SLSQP) next to the elliptic shape: a stable one
    # keeps it, an unstable one runs down to the lower-energy stable one.
    x, y = target(d_over_h)
    sols = {s.branch: s for s in sorted(beam.link_equilibria(x, y), key=lambda s: -s.energy)}
    shape = beam.link_shape(sols[branch], 2001)

    def start(s):
        # Both a point-symmetric and a symmetry-breaking perturbation.
        kick = 0.02 * np.sin(2 * np.pi * s) + 0.01 * np.sin(3 * np.pi * s)
        return np.interp(s, shape["s"], shape["theta"]) + kick

    found = minimise_rod(x, y, start)
    assert found["success"]
    end = sols[falls_to]
    assert found["energy"] == pytest.approx(end.energy, rel=1e-3)  # discretisation ~ 3e-4
    assert (found["fx"], found["fy"]) == pytest.approx((end.force_x, end.force_y), rel=2e-3, abs=0.02)
    if falls_to != branch:
        assert found["energy"] < sols[branch].energy - 0.05


def test_tension_boundary_layer_near_two_h():
    # d -> 2h: the link is pulled nearly straight, k -> 1, boundary layers at the clamps.
    # Here to 2h - 0.004 h (F_M ~ 2000 x peak); the solver reaches ~2h - 0.003 h, where
    # kc ~ 1e-147 (see the mechanism tests).
    values = 2.0 - 0.1 * 0.8 ** np.arange(1, 15)
    last = continued(values, "S-")[-1]
    assert last.kc < 1e-30
    assert last.force_x > 1e4  # tension along the link
    assert beam.stability_margin(last) > 0
    assert (last.x, last.y) == pytest.approx(target(values[-1]), abs=1e-12)
    shape = beam.link_shape(last, 50001)
    assert (shape["x"][-1], shape["y"][-1]) == pytest.approx(target(values[-1]), abs=1e-6)


def test_stretch_surrogate_is_consistent():
    rho = 6.5e-5
    x, y = target(1.5)
    sol, _ = beam.select_stable(beam.link_equilibria(x, y, rho=rho))
    mean_axial = (sol.force_x * x + sol.force_y * y) / (1.0 + sol.stretch)  # N = F.r_B / L_e
    assert sol.stretch == pytest.approx(rho * mean_axial, rel=1e-10)
    bending = beam.link_equilibria(x / (1 + sol.stretch), y / (1 + sol.stretch))
    same = min(bending, key=lambda s: abs(s.alpha - sol.alpha))
    assert sol.energy == pytest.approx(same.energy + sol.stretch**2 / (2 * rho), rel=1e-9)


def test_thin_stretched_link_in_strong_tension():
    # A 0.05 mm link (rho = 4.6e-7) at d = -h/2 is stretched 1.8 %: alpha ~ 5e4 and boundary
    # layers at the clamps with kc ~ exp(-sqrt(alpha)/2) ~ 1e-49, far below the multistart
    # grid (v >= -24): only the beam-column seed finds it (before, just a self-crossing loop
    # of energy ~3000 was found). Nearly a truss bar: strain = chord - 1, force along it.
    rho = 4.6e-7
    x, y = target(-0.5)
    sol, margin = beam.select_stable(beam.link_equilibria(x, y, rho=rho))
    assert (sol.branch, sol.n_inflections) == ("S+", 1)
    assert margin > 0 and sol.v < -100
    strain = math.hypot(x, y) - 1.0
    assert sol.stretch == pytest.approx(strain, rel=1e-2)
    assert sol.energy == pytest.approx(strain**2 / (2 * rho), rel=2e-2)
    assert math.atan2(sol.force_y, sol.force_x) == pytest.approx(math.atan2(y, x), rel=2e-2)


@pytest.mark.parametrize(
    ("n", "delta"), [(-70.0, 0.05), (-1e-4, 0.1), (0.0, 0.1), (2e-3, 0.02), (500.0, 0.01)]
)
def test_beam_column_seed_solves_the_linear_problem(n, delta):
    # The seed's closed forms (tau form, series near n = 0) against the solution of
    # w'''' = n w'' written out: fixed-end moment w''(0) and shortening int w'**2/2.
    s = np.linspace(0.0, 1.0, 20001)
    if n == 0.0:
        w, slope, curvature = delta * (3 * s**2 - 2 * s**3), 6 * delta * (s - s**2), 6 * delta * (1 - 2 * s)
    else:
        # delta/2 plus an odd function of u = s - 1/2: sinh/cosh in tension, sin/cos in compression.
        mu, u = math.sqrt(abs(n)), s - 0.5
        f, g, sign = (np.sinh, np.cosh, 1.0) if n > 0 else (np.sin, np.cos, -1.0)
        b = delta / (2 * f(mu / 2) - mu * g(mu / 2))
        w = delta / 2 - b * mu * g(mu / 2) * u + b * f(mu * u)
        slope = b * mu * (g(mu * u) - g(mu / 2))
        curvature = sign * b * mu**2 * f(mu * u)
    assert (w[0], w[-1], slope[0], slope[-1]) == pytest.approx((0.0, delta, 0.0, 0.0), abs=1e-12)
    moment, shortening = beam._beam_column(n, delta)
    assert moment == pytest.approx(curvature[0], rel=1e-9)
    assert shortening == pytest.approx(0.5 * np.trapezoid(slope**2, s), rel=1e-7)


def test_solve_link_in_si_units():
    length, ei = 21.4e-3, 3.6e-5
    x, y = target(1.5)
    state = beam.solve_link(x * length, y * length, length=length, bending_stiffness=ei)
    sol = state.solution
    assert state.force_x_n == pytest.approx(sol.force_x * ei / length**2)
    assert state.energy_j == pytest.approx(sol.energy * ei / length)
    assert state.moment_guided_n_m == pytest.approx(-state.moment_fixed_n_m)  # point symmetric
    assert state.stability_margin > 0


def test_solve_link_errors():
    with pytest.raises(NoSolutionError, match="chord"):
        beam.solve_link(21e-3, 1e-3, length=20e-3, bending_stiffness=1e-5)
    with pytest.raises(ValueError, match="length"):
        beam.solve_link(1e-3, 0.0, length=-1.0, bending_stiffness=1e-5)
    with pytest.raises(ValueError, match="bending_stiffness"):
        beam.solve_link(1e-3, 0.0, length=1.0, bending_stiffness=0.0)


def test_end_xy_is_point_symmetric_end_on_floats():
    """The root finders' float copy of the guided end against the function it copies: bit-equal
    to its float path (the same operations in the same order), and within 1e-14 L of its numpy
    path (numpy's sin, cos, hypot may round a last bit differently from math's), over both
    branches, moduli from near 0 to near 1 (v = log(kc/k) in [-12, 12] and the clamp at
    beam._V_MIN), half-widths on both sides of pi/2 (the complete integrals' term) and three
    axial compliances (inextensible, the calibrated link's ~1e-5, a stubby 1e-2)."""
    rng = np.random.default_rng(7)
    v = np.concatenate([rng.uniform(-12.0, 12.0, 400), [-400.0, beam._V_MIN, -1e-12, 0.0, 1e-12]])
    w = np.concatenate([rng.uniform(1e-6, 2.0 * math.pi - 1e-6, 400), [0.5, 1.0, math.pi / 2, 3.0, 5.0]])
    for sign in (1.0, -1.0):
        for rho in (0.0, 1.27e-5, 1e-2):
            points = [(float(a), float(b)) for a, b in zip(v, w, strict=True)]
            copy = np.array([beam._end_xy(a, b, sign, rho) for a, b in points])
            floats = [beam.point_symmetric_end(a, b, sign, rho) for a, b in points]
            np.testing.assert_array_equal(copy, [[r["x"], r["y"]] for r in floats])
            arrays = beam.point_symmetric_end(v, w, sign, rho)
            np.testing.assert_allclose(copy[:, 0], arrays["x"], rtol=0.0, atol=1e-14)
            np.testing.assert_allclose(copy[:, 1], arrays["y"], rtol=0.0, atol=1e-14)
