"""A robot with every pad off on a floor: only friction can move its centre of mass.

Hand calculation. With no adhesion, gravity alone presses the robot on the floor, and the
internal forces (membrane, links) cannot move the centre of mass. The moving part (shuttle +
middle pad, mass m) travels s relative to the frame (mass M - m), so the frame moves
``-(m / M) * du`` relative to the centre of mass. Over a whole gait cycle the shuttle returns
(du = 0): the frame's net advance is the centre of mass's, which friction moves at most by the
inertial (stick-slip) step, about ``(m / M) * s`` per cycle, reached when friction is negligible
during one stroke and holds during the other.
"""

import numpy as np
import pytest

from bistable_robot.physics.gait import Gait
from bistable_robot.sim.simulator import Simulator

FREQUENCY_HZ = 0.5  # the frequency at which a pads-off drift was reported (-1.87 mm/s)
CYCLES = 4


def _masses(sim):
    """(m_moving, M) in kg from the compiled model: the shuttle's subtree and the robot's."""
    model = sim.model
    return (
        float(model.body_subtreemass[model.body("shuttle").id]),
        float(model.body_subtreemass[model.body("frame").id]),
    )


def test_frictionless_floor_keeps_the_centre_of_mass_and_moves_the_frame_against_the_shuttle():
    """Frictionless contacts (condim 1): frame displacement = -(m / M) * shuttle displacement.

    Tolerance 1 um, 0.5 % of the largest recoil (m / M) |du| = 0.22 mm of this run; measured
    0.2 nm. (A friction coefficient of 1e-6 instead, which MuJoCo raises to its 1e-5 floor,
    let the centre of mass creep 63 um over the two cycles: the shuttle now travels for a
    second each stroke, not milliseconds, so even that friction's impulse adds up.)
    """
    gait = Gait(frequency_hz=FREQUENCY_HZ, pad_voltage_v=0.0)
    with Simulator("horizontal-paper") as sim:
        model, data = sim.model, sim.data
        model.pair_dim[:] = 1  # pads on the substrate: normal force only
        model.geom_condim[:] = 1  # frame and shuttle geoms, should they touch it
        m, M = _masses(sim)
        design = sim.design  # the mass split the model was built with: shuttle and middle pad
        moving = design.bodies.shuttle_mass_kg + design.pads.mass_kg
        assert m / M == pytest.approx(moving / design.bodies.robot_mass_kg, rel=1e-12)
        frame = model.body("frame").id
        x0, u0, com0 = sim.frame_x_m, sim.shuttle_u_m, float(data.subtree_com[frame, 0])
        recoil, residual, com_shift = 0.0, 0.0, 0.0
        for _ in range(round(2 / FREQUENCY_HZ / model.opt.timestep)):  # two cycles
            sim.step(gait(data.time))
            du = sim.shuttle_u_m - u0
            recoil = max(recoil, abs(m / M * du))
            residual = max(residual, abs(sim.frame_x_m - x0 + m / M * du))
            com_shift = max(com_shift, abs(float(data.subtree_com[frame, 0]) - com0))
        assert sim.off_substrate() is None
    assert recoil > 0.15e-3  # the shuttle did snap both ways (a test that cannot pass idle)
    assert residual < 1e-6 and com_shift < 1e-6


@pytest.fixture(scope="module")
def pads_off():
    """The pads-off gait on paper: frame advance per cycle (m), the shuttle's peak-to-peak
    stroke (m), the masses (kg), and per step the shuttle velocity (m/s) and the friction."""
    gait = Gait(frequency_hz=FREQUENCY_HZ, pad_voltage_v=0.0)
    with Simulator("horizontal-paper") as sim:
        dt = sim.model.opt.timestep
        xs, us, dus, k = [sim.frame_x_m], [], [], 0
        for c in range(CYCLES):
            while k < round((c + 1) / FREQUENCY_HZ / dt):
                sim.step(gait(sim.data.time))
                us.append(sim.shuttle_u_m)
                dus.append(sim.shuttle_du_m_s)
                k += 1
            xs.append(sim.frame_x_m)
        mu = float(sim.model.pair_friction[0, 0])
        return {
            "advance": np.diff(xs),
            "stroke": max(us) - min(us),
            "masses": _masses(sim),
            "du": np.array(dus),
            "dt": dt,
            "mu": mu,
            "g": float(-sim.model.opt.gravity[2]),
        }


def _coulomb_frame_advance(du, dt, m, M, mu, g, outer_share):
    """Frame position (m) after each step of an exact Coulomb model of the robot on a line.

    Independent of MuJoCo's contacts: two bodies, the frame (with the outer pads) and the moving
    part, whose relative velocity ``du`` (m/s, per step) is prescribed; constant normal loads
    ``outer_share * M g`` on the outer pads and the rest on the middle pad; Coulomb friction,
    set-valued at zero slip, solved implicitly each step. Momentum: M dv = -m d(du) + dt * F.
    """
    a_outer, a_middle = dt * mu * outer_share * g, dt * mu * (1.0 - outer_share) * g
    v, x, xs, du_before = 0.0, 0.0, np.empty(len(du)), 0.0
    for k, w in enumerate(du):
        free = v - m / M * (w - du_before)  # the frame's velocity if there were no friction
        # Solve v = free - a_outer Sgn(v) - a_middle Sgn(v + w): a monotone inclusion whose
        # breakpoints are v = 0 (outer pads stick) and v = -w (middle pad sticks).
        v = None
        edges = sorted({0.0, -w})
        for lo, hi in zip([-np.inf, *edges], [*edges, np.inf], strict=True):
            probe = (lo + hi) / 2 if np.isfinite(lo + hi) else (hi - 1.0 if np.isfinite(hi) else lo + 1.0)
            trial = free - a_outer * np.sign(probe) - a_middle * np.sign(probe + w)
            if lo < trial < hi:
                v = trial
                break
        if v is None:  # at a breakpoint: the one where the residual's range holds 0
            for p in edges:
                outer = (np.sign(p),) if p != 0.0 else (-1.0, 1.0)
                middle = (np.sign(p + w),) if p + w != 0.0 else (-1.0, 1.0)
                if (
                    p - free + a_outer * min(outer) + a_middle * min(middle)
                    <= 0.0
                    <= (p - free + a_outer * max(outer) + a_middle * max(middle))
                ):
                    v = p
                    break
        x += v * dt
        xs[k] = x
        du_before = w
    return xs


def test_an_exact_coulomb_robot_driven_by_the_simulated_shuttle_stays_within_the_bound(pads_off):
    """The bound holds for the very shuttle motion MuJoCo produced, ringing included, when the
    friction is Coulomb's and the loads are the resting ones (2/3 of the weight on the outer
    pads, 1/3 on the middle one, as the contacts carry at rest) or all on the outer pads.
    Same tolerance as below (+5 %)."""
    m, M = pads_off["masses"]
    bound = m / M * pads_off["stroke"]
    steps = len(pads_off["du"]) // CYCLES
    for outer_share in (2.0 / 3.0, 1.0):
        x = _coulomb_frame_advance(
            pads_off["du"], pads_off["dt"], m, M, pads_off["mu"], pads_off["g"], outer_share
        )
        advance = np.diff(np.r_[0.0, x[steps - 1 :: steps]])
        assert np.all(np.abs(advance[1:]) <= 1.05 * bound), (outer_share, advance, bound)


def test_pads_off_drift_per_cycle_is_within_the_inertial_bound(pads_off):
    """Every cycle after the first: |advance| <= (m / M) * stroke, +5 % for the frame's
    tilt and the sampling of the stroke (the bound itself is 0.25 mm here).

    This failed (an expected failure) while the shuttle rang undamped after each snap: the
    pads slid back and forth at 0.1-0.3 m/s and MuJoCo's soft convex contact rectified the
    slip reversals into 1-9 mm per cycle. With the membrane's fast branches the shuttle no
    longer rings (measured drift 0.006-0.017 mm per cycle)."""
    advance, stroke, (m, M) = pads_off["advance"], pads_off["stroke"], pads_off["masses"]
    bound = m / M * stroke
    assert 0.15e-3 < bound < 0.35e-3  # the shuttle travels a 4.5 mm stroke
    assert np.all(np.abs(advance[1:]) <= 1.05 * bound), (advance, bound)
