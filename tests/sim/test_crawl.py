"""Gait runs of the full model (Bi-DEA and pad callbacks): crawling, climbing, the gap, benches.

These are the behaviours the paper demonstrates, run at the scenes' default settings, with the paper's
gait as drawn (Fig. 9c). The speeds are predictions and are not asserted against the paper here.
"""

import json
import math

import mujoco
import numpy as np
import pytest

from bistable_robot.cli import main
from bistable_robot.model.design import calibrated_design
from bistable_robot.model.scenes import BENCHES, SCENARIOS, VERTICAL_SCENARIOS
from bistable_robot.physics import bidea, dea
from bistable_robot.physics.gait import Voltages
from bistable_robot.sim.rollout import simulate
from bistable_robot.sim.simulator import Simulator

ALL_PADS_HOLD = Voltages(sector_i=0.0, sector_ii=0.0, outer_pads=2500.0, middle_pad=2500.0)


@pytest.mark.parametrize("scenario", sorted(SCENARIOS | BENCHES))
def test_every_scene_steps_the_gait_without_warnings(scenario):
    # Bench scenes weld the frame, so the gait only works the actuator there.
    from bistable_robot.physics.gait import Gait

    gait = Gait(frequency_hz=0.5)  # first half cycle: the middle pad never engaged, the shuttle free
    with Simulator(scenario) as sim:
        for _ in range(round(0.5 / sim.model.opt.timestep)):
            sim.step(gait(sim.data.time))
        sim.check_warnings()
        assert np.all(np.isfinite(sim.data.qpos)) and np.all(np.isfinite(sim.data.act))
        if scenario != "bench-mechanism":  # there the drag servo holds the shuttle at 0
            assert abs(sim.shuttle_u_m) > 1e-4  # the actuator really moved the shuttle


def test_forward_gait_walks_its_stroke_and_reverse_gait_walks_back():
    forward = simulate("horizontal-paper", frequency=0.5, cycles=3).summary
    backward = simulate("horizontal-paper", frequency=0.5, cycles=3, reverse=True).summary
    # On paper the held pads do not slip: the stride is the shuttle's stroke within 2 %.
    assert forward["stride_mm"] > 2.0
    assert forward["stride_mm"] == pytest.approx(forward["shuttle_stroke_mm"], rel=0.02)
    assert forward["speed_mm_s"] == pytest.approx(forward["stride_mm"] * 0.5, rel=1e-12)
    assert backward["stride_mm"] < -0.5


@pytest.mark.parametrize("frequency", [0.5, 1.0])
@pytest.mark.parametrize("scenario", ["horizontal-paper", "horizontal-acrylic"])
def test_the_paper_gait_as_drawn_walks_forward(scenario, frequency):
    """Fig. 9c with pads and sectors switched at the same instant (the default gait, no delay):
    the drive's current-limited rise lets the new anchor pad engage while the shuttle is still
    on its way, so the robot walks forward, at least 0.5 mm a cycle."""
    run = simulate(scenario, frequency=frequency, cycles=3).summary
    assert run["stride_mm"] > 0.5


def test_an_ideal_voltage_step_walks_backward():
    """The reason for the drive model: with an ideal source (1 A limit, a 1 kOhm bleed: the
    sectors charge and discharge within a step) the shuttle snaps within milliseconds, before
    the pad switched at the same instant has engaged, and each snap drags the robot back."""
    run = simulate(
        "horizontal-paper", frequency=0.5, cycles=3, current_limit_a=1.0, bleed_resistance_ohm=1e3
    ).summary
    assert run["stride_mm"] < -0.5


@pytest.mark.parametrize("frequency", [0.5, 1.0])
@pytest.mark.parametrize("scenario", VERTICAL_SCENARIOS)
def test_vertical_scenes_climb_without_sliding_back(scenario, frequency):
    run = simulate(scenario, frequency=frequency, cycles=3).summary
    assert run["stride_mm"] > 1.0  # climbs against gravity (-x), the payload too
    assert run["slid_back"] is False
    # Within a cycle the frame may dip while the shuttle's pad takes over: less than 5 % of a stride.
    assert run["max_slip_mm"] < 0.05 * run["stride_mm"]


@pytest.mark.parametrize("scenario", VERTICAL_SCENARIOS)
def test_vertical_robot_with_all_pads_on_does_not_slide(scenario):
    with Simulator(scenario) as sim:
        steps = round(0.25 / sim.model.opt.timestep)  # pads engage (4 engage times)
        for _ in range(steps):
            sim.step(ALL_PADS_HOLD)
        held_at = sim.frame_x_m
        for _ in range(4 * steps):  # one more second under gravity
            sim.step(ALL_PADS_HOLD)
        assert abs(sim.frame_x_m - held_at) < 1e-6  # < 1 um/s of creep: 0.1 % of a stride per cycle


@pytest.mark.slow
def test_robot_crosses_the_gap_without_touching_the_ceiling():
    # 83 mm of travel (the robot's length through the 10 mm section) at about 2 mm a cycle.
    run = simulate("gap-acrylic", frequency=0.625, cycles=46).summary
    assert run["crossed"] is True
    assert run["touched_ceiling"] is False


def test_gap_run_that_stops_short_has_not_crossed():
    run = simulate("gap-acrylic", frequency=0.625, cycles=4).summary
    assert run["stride_mm"] > 1.0 and run["crossed"] is False


def test_pad_lag_is_the_exact_first_order_response_in_the_activations():
    # A pad of negligible capacitance (1 fF: charged and bled within one step) isolates the
    # lag: the level reads the voltage at the start of each step, so it starts one step late.
    with Simulator("horizontal-paper", pad_capacitance_f=1e-15) as sim:
        dt, engage = sim.model.opt.timestep, sim.pad.engage_time_s
        n = round(0.1 / dt)
        for _ in range(n):
            sim.step(Voltages(0.0, 0.0, 2500.0, 0.0))
        front, middle, rear = sim.pad_levels
        assert front == pytest.approx(-math.expm1(-(n - 1) * dt / engage), rel=1e-9)
        assert rear == front and middle == 0.0
        for _ in range(n):
            sim.step(Voltages(0.0, 0.0, 0.0, 0.0))
        # The first step off still reads the voltage on: one more step of engaging.
        release = sim.pad.release_time_s
        start = front + (1.0 - front) * -math.expm1(-dt / engage)
        assert sim.pad_levels[0] == pytest.approx(start * math.exp(-(n - 1) * dt / release), rel=1e-9)


def test_saved_state_restores_membrane_and_pads_bit_for_bit():
    from bistable_robot.physics.gait import Gait

    gait = Gait(frequency_hz=1.0)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    with Simulator("horizontal-acrylic") as sim:
        dt = sim.model.opt.timestep
        for _ in range(round(0.5 / dt)):  # saved at the pads' switch
            sim.step(gait(sim.data.time))
        state = np.empty(mujoco.mj_stateSize(sim.model, spec))
        mujoco.mj_getState(sim.model, sim.data, state, spec)

        def continue_run():
            out = []
            for _ in range(round(0.375 / dt)):
                sim.step(gait(sim.data.time))
                out.append(np.concatenate([sim.data.qpos, sim.data.act]))
            return np.array(out)

        first = continue_run()
        mujoco.mj_setState(sim.model, sim.data, state, spec)
        np.testing.assert_array_equal(continue_run(), first)
        assert np.ptp(first[:, -1]) > 0.1  # the rear pad's level did change over the replay


def test_mechanism_bench_drag_reads_the_lookup_force():
    """Fig. 4b bench: the mechanism alone dragged from a5 toward the as-cut state a1 at
    2 mm/s (the servo's kv of 1 N s/m then adds 2 mN, about 1 % of the peak). The load cell
    (servo force) reads the lookup's link force within 2 % of its peak."""
    with Simulator("bench-mechanism", membrane=False) as sim:
        model, data = sim.model, sim.data
        drag = model.actuator("drag").id
        a5 = sim.actuator.bonded_displacement_m
        dt, speed = model.opt.timestep, 2e-3
        readings = []
        for k in range(round(0.9 * a5 / speed / dt)):
            data.ctrl[drag] = k * dt * speed
            sim.step(Voltages(0.0, 0.0, 0.0, 0.0))
            if k % 500 == 0:
                readings.append((sim.shuttle_u_m, data.sensor("drag_force").data[0]))
        sim.check_warnings()
    u, servo = np.array(readings).T
    links = np.array([sim.actuator.lookup.force(a5 - x) for x in u])
    peak = np.max(np.abs(links))
    assert peak > 0.05
    # Equilibrium of the shuttle: servo force + bias (= -direction * F_M = +F_M) = 0.
    np.testing.assert_allclose(servo, -links, atol=0.02 * peak)


def test_actuator_bench_free_stroke_of_the_idea_is_the_quasi_static_one():
    """Fig. 6a bench with the links removed (I-DEA): a 4 kV step on Sector II, frame welded,
    settles within 3 % on the quasi-static stroke after 5 s (8 relaxation times of the slowest branch)."""
    with Simulator("bench-actuator", links=False) as sim:
        for _ in range(round(5.0 / sim.model.opt.timestep)):
            sim.step(Voltages(0.0, 4000.0, 0.0, 0.0))
        material = sim.actuator.material
        expected = dea.step_displacement(4000.0, material=material, geometry=calibrated_design().actuator)
        assert expected == pytest.approx(2.89e-3, rel=1e-3)  # the calibration datum
        assert expected > 1e-3
        assert sim.shuttle_u_m == pytest.approx(expected, rel=0.03)
        bidea_stroke = bidea.step_stroke(sim.actuator, 4000.0)
        assert abs(bidea_stroke - expected) > 0.05 * expected  # the links do matter


def test_crawl_cli_prints_one_json_object(capsys):
    assert (
        main(["crawl", "--scenario", "vertical-acrylic", "--frequency", "0.5", "--cycles", "2", "--json"])
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    for key in ("scenario", "frequency_hz", "speed_mm_s", "stride_mm", "shuttle_stroke_mm", "slid_back"):
        assert key in summary
    assert summary["timestep"] == 1e-4 and summary["integrator"] == "implicitfast"
    assert summary["overrides"] == {}


def test_crawl_cli_reports_the_overrides_it_ran_with(capsys):
    argv = ["crawl", "--scenario", "horizontal-paper", "--frequency", "1", "--cycles", "2", "--json"]
    assert main([*argv, "--timestep", "2e-4", "--set", "pads.release_time_s=0.1"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["timestep"] == 2e-4
    assert summary["overrides"] == {"pads.release_time_s": 0.1, "timestep": 2e-4}


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--set", "pads.relase_time_s=0.1"], "did you mean 'pads.release_time_s'"),
        (["--integrator", "leapfrog"], "integrator"),
        (["--frequency", "500"], "frequency"),
        (["--cycles", "1"], "cycles"),
    ],
)
def test_crawl_cli_bad_input_is_one_line_and_exit_2(argv, message, capsys):
    base = {"--frequency": "1", "--cycles": "2"}
    args = ["crawl", "--scenario", "horizontal-paper"]
    for key, value in base.items():
        if key not in argv:
            args += [key, value]
    assert main(args + argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


def test_a_diverging_crawl_exits_3_with_one_line(capsys):
    argv = ["crawl", "--scenario", "horizontal-paper", "--frequency", "1", "--cycles", "2"]
    assert main([*argv, "--timestep", "0.002", "--integrator", "euler"]) == 3
    err = capsys.readouterr().err.strip()
    assert "t=" in err and "timestep 0.002" in err and "\n" not in err


def test_any_function_of_time_and_state_replaces_the_gait():
    # A state-feedback controller: outer pads on, Sector II on only once the front pad's
    # adhesion level (read from the simulator) passes 0.9, i.e. after -tau ln(0.1) = 0.145 s.
    def controller(time_s, sim):
        push = 4000.0 if sim.pad_levels[0] > 0.9 else 0.0
        return Voltages(sector_i=0.0, sector_ii=push, outer_pads=2500.0, middle_pad=0.0)

    run = simulate("horizontal-paper", frequency=1.0, cycles=2, controller=controller)
    ready = -0.063 * math.log(0.1)
    before, after = run.time_s < ready - 2e-3, run.time_s > ready + 0.1
    assert np.all(np.abs(run.shuttle_u_m[before]) < 1e-6)  # nothing moved before the pads held
    assert np.all(run.shuttle_u_m[after] > 1e-3)  # then the shuttle stroked
    with pytest.raises(ValueError, match="controller"):
        simulate("horizontal-paper", frequency=1.0, cycles=2, controller=controller, reverse=True)
