"""Self-checks of the loaded (follower line load) elastica reference.

The reference (:mod:`loaded_elastica_reference`) must not share code with the package's
solvers; the package appears here only as the unloaded comparison (stable_path) and
for the geometry (MechanismParams). Run with ``-s`` to see the measured numbers.
"""

import math
import time

import numpy as np
import pytest
from elastica_reference import follow, mechanism_reference_force, two_inflection_guess
from loaded_elastica_reference import loaded_path, reference_loaded_force, solve_loaded

from bistable_robot.physics.mechanism import MechanismParams, stable_path

SOFT_45 = MechanismParams(bias_m=4.5e-3, link_width_m=0.35e-3)


@pytest.mark.parametrize("axial_stretch", [False, True])
def test_unloaded_limit_matches_the_unloaded_reference_and_the_package(axial_stretch):
    params = MechanismParams(bias_m=4e-3)
    d = np.linspace(0.02, 1.8, 37) * params.bias_m
    start = time.perf_counter()
    info = loaded_path(params, d, 0.0, axial_stretch=axial_stretch)
    elapsed = time.perf_counter() - start
    ours = info["force_n"]
    peak = np.max(np.abs(ours))
    same_model = (
        np.max(np.abs(ours - mechanism_reference_force(params, d, axial_stretch=axial_stretch))) / peak
    )
    package = np.max(np.abs(ours - stable_path(d, params, axial_stretch=axial_stretch).force_n)) / peak
    print(
        f"\nq = 0, stretch={axial_stretch}: {info['solves']} solves in {elapsed:.2f} s "
        f"({1e3 * elapsed / info['solves']:.0f} ms each); max |ours - elastica_reference| / peak = "
        f"{same_model:.1e}, max |ours - stable_path| / peak = {package:.1e}"
    )
    assert same_model < 1e-6  # the same rod: measured 1e-9 (both stretch settings)
    # Inextensible: measured 4e-10. Stretch: the package's mean-strain surrogate against
    # the local strain N(s)/EA, measured 1.6e-4.
    assert package < (1e-3 if axial_stretch else 1e-6)


def test_one_solve_from_the_unloaded_reference():
    # solve_loaded takes an elastica_reference result as its guess. Its internal force
    # is n(s) = (fx, fy) + q (y_end - y, x - x_end) exactly (lam (sin, -cos) ds =
    # (dy, -dx)), also with stretch, which checks the force balance it integrates.
    params = MechanismParams(bias_m=4e-3, link_width_m=0.35e-3)
    length, th0, rho = params.link_length_m, params.as_cut_angle_rad, params.axial_compliance
    d_hat = 0.5 * params.bias_m / length
    x_end, y_end = 1 - d_hat * math.sin(th0), -d_hat * math.cos(th0)
    unloaded = follow([(x_end, y_end)], two_inflection_guess(x_end, y_end, amplitude=0.27), rho=rho)[0]
    q = 1.0
    start = time.perf_counter()
    res = solve_loaded(x_end, y_end, q, unloaded, rho=rho)
    elapsed = time.perf_counter() - start
    assert res["success"]
    s = np.linspace(0.0, 1.0, 501)
    _, _, x, y, nx, ny = res["sol"](s)
    closed = np.vstack([res["fx"] + q * (y_end - y), res["fy"] + q * (x - x_end)])
    error = np.max(np.abs(np.vstack([nx, ny]) - closed)) / math.hypot(res["fx"], res["fy"])
    print(
        f"\none solve from the unloaded shape, q_hat = {q}: {elapsed * 1e3:.0f} ms; "
        f"internal force against its closed form: {error:.1e} of |F|"
    )
    assert error < 1e-7  # measured 1e-15
    assert res["load_potential"] == pytest.approx(-q * res["area"])
    assert res["area"] < 0.0  # the two-inflection shape bulges toward +n, against the load


@pytest.mark.parametrize("width", [0.35e-3, 0.6e-3])
def test_small_load_at_the_as_cut_state(width):
    # Straight clamped-clamped link under q: each end carries q L/2 across the link
    # (exactly, by the mirror symmetry), so F_M(0, q) = -2 q L cos(th0) to first order.
    # Second order: the membrane tension of the stretch, int(w'**2/2)/rho with
    # w = -q_hat s**2 (1-s)**2/24, less the follower load's pull along the link:
    # fx = q_hat**2 (1/(60480 rho) - 1/360) (EI/L**2), a relative change of F_M of
    # about q_hat tan(th0)/(30240 rho) (3e-4 at q_hat = 1e-3, w = 0.35 mm).
    params = MechanismParams(bias_m=4e-3, link_width_m=width)
    length, th0, rho = params.link_length_m, params.as_cut_angle_rad, params.axial_compliance
    per_q_hat = params.bending_stiffness_n_m2 / length**3  # N/m per unit q_hat
    for q_hat in (1e-3, 3e-2):
        q = q_hat * per_q_hat
        start = time.perf_counter()
        force = reference_loaded_force(params, np.array([0.0]), q, axial_stretch=True)[0]
        elapsed = time.perf_counter() - start
        first = -2.0 * q * length * math.cos(th0)
        fx = q_hat**2 * (1.0 / (60480.0 * rho) - 1.0 / 360.0)
        second = first - 4.0 * params.force_unit_n * fx * math.sin(th0)
        err1, err2 = force / first - 1.0, force / second - 1.0
        print(
            f"\nw = {width * 1e3} mm, q_hat = {q_hat:g} (q = {q:.2e} N/m): F_M(0) = {force:.6e} N; "
            f"relative to first order {err1:+.1e}, to second order {err2:+.1e} ({elapsed:.2f} s)"
        )
        if q_hat < 1e-2:
            # Measured err1 = -5e-7 at both widths: at this load the second-order fx
            # (7e-7 and 2.5e-7 EI/L**2) is under solve_bvp's tolerance, so the reference
            # misses it (3e-4 and 1e-4 of F_M here, about 1e-8 N); resolved at 0.03.
            assert abs(err1) < 1e-3
        else:
            assert abs(err2) < 1e-5  # measured 3e-7 and 1e-10: the tension is resolved here


@pytest.mark.parametrize("axial_stretch", [False, True])
def test_energy_derivatives(axial_stretch):
    # Pi = 4 (EI/L) (energy + load_potential), J; load_potential = -q_hat A with A in L**2.
    # Along d (m) at fixed q: dPi/dd = F_M + 2 q L cos(th0), not F_M: -q A misses the
    # triangle 1/2 r_end x dr_end the chord sweeps as the end moves, and along the
    # shuttle's line r_end x e_d = -cos(th0) (L). The work potential of the load,
    # -q (A + cos(th0) d/(2 L)) (nondimensional), gives F_M exactly.
    # At fixed d: dPi/dq = -4 A L**2 (m**2 = J per N/m), since Pi is stationary in shape.
    params = MechanismParams(bias_m=4e-3)
    h, length, th0 = params.bias_m, params.link_length_m, params.as_cut_angle_rad
    q, dd, dq = 1.0, 1e-5 * h, 1e-4
    d = np.array([v + k * dd for v in (0.5 * h, 1.5 * h) for k in (-1, 0, 1)])
    unit = 4.0 * params.bending_stiffness_n_m2 / length

    def pi(info):
        return np.array([unit * (r["energy"] + r["load_potential"]) for r in info["results"]])

    mid = loaded_path(params, d, q, axial_stretch=axial_stretch)
    below = pi(loaded_path(params, d[1::3], q - dq, axial_stretch=axial_stretch))
    above = pi(loaded_path(params, d[1::3], q + dq, axial_stretch=axial_stretch))
    for k in range(2):
        pis, force = pi(mid)[3 * k : 3 * k + 3], mid["force_n"][3 * k + 1]
        slope = (pis[2] - pis[0]) / (2 * dd)
        chord_term = 2.0 * q * length * math.cos(th0)
        area = mid["results"][3 * k + 1]["area"] * length**2  # m**2
        dpi_dq = (above[k] - below[k]) / (2 * dq)
        err_d = abs(slope - force - chord_term) / abs(force)
        err_q = abs(dpi_dq + 4.0 * area) / abs(4.0 * area)
        print(
            f"\nstretch={axial_stretch}, d = {d[3 * k + 1] / h:.1f} h: dPi/dd = {slope:.9f} N, "
            f"F_M = {force:.9f} N, F_M + 2qL cos(th0) = {force + chord_term:.9f} N (rel {err_d:.1e}); "
            f"dPi/dq = {dpi_dq:.6e} m^2 vs -4A = {-4 * area:.6e} m^2 (rel {err_q:.1e})"
        )
        assert err_d < 1e-6  # measured 1e-10 to 4e-9
        assert abs(slope - force) > 0.5 * chord_term  # the naive dPi/dd = F_M does not hold
        assert err_q < 1e-6  # measured 4e-11 to 2e-9


def test_held_and_along_d_paths_find_the_same_folds():
    # Along d at fixed q the branch is lost where the snap load of the held shuttle falls
    # to q: both continuations see the same fold curve in (d, q).
    params = MechanismParams(bias_m=4e-3, link_width_m=0.35e-3)
    h, q = params.bias_m, 2.0
    start = time.perf_counter()
    along = loaded_path(params, np.array([0.02 * h, 1.8 * h]), q, axial_stretch=True, path="along_d")
    elapsed = time.perf_counter() - start
    up, down = along["lost_above_m"], along["lost_below_m"]
    print(
        f"\nw = 0.35 mm, h = 4 mm, q = {q} N/m, along d from h: lost above {up / h:.4f} h, "
        f"below {down / h:.4f} h ({along['solves']} solves, {elapsed:.1f} s)"
    )
    assert up is not None and down is not None  # measured 1.0476 h and 0.0546 h
    probes = np.array([down - 0.01 * h, down + 0.01 * h, up - 0.01 * h, up + 0.01 * h])
    held = loaded_path(params, probes, q, axial_stretch=True)
    print(f"held at fold -/+ 0.01 h: snap load reached {np.round(held['load_reached_n_per_m'], 3)} N/m")
    assert np.isnan(held["force_n"]).tolist() == [True, False, False, True]


def lost_map(params, grid_over_h, q):
    """(grid d/h, lost flags, load reached N/m), printed."""
    start = time.perf_counter()
    info = loaded_path(params, np.array(grid_over_h) * params.bias_m, q, axial_stretch=True)
    lost = np.isnan(info["force_n"])
    print(
        f"\nw = {params.link_width_m * 1e3} mm, h = {params.bias_m * 1e3} mm, q = {q} N/m "
        f"(q_hat {info['q_hat']:.2f}), {info['solves']} solves, {time.perf_counter() - start:.1f} s:\n"
        + "\n".join(
            f"  d = {v:.2f} h: {'LOST' if bad else 'kept'}, load reached {r:.2f} N/m"
            for v, bad, r in zip(grid_over_h, lost, info["load_reached_n_per_m"], strict=True)
        )
    )
    return lost


def test_soft_link_snaps_over_much_of_the_stroke():
    # Refined fold edges (lost_edges, 0.002 h, 37-point grid from 0.02 h to 1.8 h):
    # 7 N/m lost on [0.023, 0.164] h and [0.595, 1.313] h; 13.8 N/m on [0.023, 1.329] h.
    grid = [0.1, 0.3, 0.8, 1.2, 1.4, 1.8]
    seven = lost_map(SOFT_45, grid, 7.0)
    assert seven.tolist() == [True, False, True, True, False, False]
    high = lost_map(SOFT_45, grid, 13.8)
    assert high.tolist() == [True] * 4 + [False] * 2


@pytest.mark.parametrize("width", [0.35e-3, 0.6e-3])
@pytest.mark.parametrize("bias", [4e-3, 4.5e-3])
def test_light_load_is_lost_only_next_to_the_pitchfork(width, bias):
    # At 2 N/m the snap load is above q in mid-stroke, but it falls to zero at the
    # unloaded pitchfork near 1.3 h: lost on [1.05-1.19, 1.25-1.31] h (measured). It is
    # lost too on a strip just above the sway buckling near pi**2 w**2/(3h), narrower
    # than this grid (lost_edges, 0.0013 h): [0.027, 0.054] h and [0.021, 0.043] h at
    # w = 0.35 mm, h = 4 and 4.5 mm; [0.082, 0.099] h and [0.062, 0.077] h at 0.6 mm.
    # So "nothing lost over [0.02 h, 1.8 h] at 2 N/m" does not hold: any q > 0 breaks
    # both pitchforks, and the followed shape (bulging against the load) folds at each.
    grid = [0.15, 0.3, 0.5, 0.7, 0.9, 1.0, 1.2, 1.4, 1.6, 1.8]
    lost = lost_map(MechanismParams(bias_m=bias, link_width_m=width), grid, 2.0)
    assert lost.tolist() == [False] * 6 + [True] + [False] * 3
