"""The high-voltage drive: its exact step against the closed form, and the simulator's states."""

import math

import numpy as np
import pytest

from bistable_robot.physics.drive import Drive, voltage_after, voltage_response
from bistable_robot.physics.gait import Voltages
from bistable_robot.sim.simulator import Simulator

DRIVE = Drive()
RAMP = DRIVE.current_limit_a / DRIVE.sector_capacitance_f  # V/s


def test_priors_give_the_literature_time_scales():
    # docs/sources.md, Drive: 3.6 uC for 4 kV on 0.9 nF, 36-72 ms through 100-50 uA.
    assert DRIVE.sector_capacitance_f * 4000.0 == pytest.approx(3.6e-6, rel=1e-12)
    assert 0.036 <= DRIVE.sector_rise_time_s(4000.0) <= 0.072
    assert DRIVE.sector_fall_time_s == pytest.approx(DRIVE.bleed_resistance_ohm * 0.9e-9, rel=1e-12)


@pytest.mark.parametrize("field", ["current_limit_a", "bleed_resistance_ohm", "sector_capacitance_f"])
def test_bad_drive_values_name_the_field(field):
    with pytest.raises(ValueError, match=field):
        Drive(**{field: 0.0})


@pytest.mark.parametrize(
    ("field", "value", "hint"),
    [
        ("current_limit_a", 71.0, r"did you mean 7\.1e-05 \(71 uA\)\?"),
        ("sector_capacitance_f", 0.9, r"0\.9 nF"),
    ],
)
def test_a_drive_value_typed_in_its_usual_unit_gets_the_hint(field, value, hint):
    with pytest.raises(ValueError, match=rf"{field}={value!r} is outside .*{hint}"):
        Drive(**{field: value})


@pytest.mark.parametrize(
    ("start", "command"), [(0.0, 4000.0), (1000.0, 2500.0), (4000.0, 0.0), (4000.0, 1500.0)]
)
def test_steps_of_any_length_compose_to_the_closed_form(start, command):
    # Uneven steps (0.01-7 ms) through the ramp's end or the fall's floor: the state after them
    # is the closed form at their sum, to round-off.
    rng = np.random.default_rng(3)
    fall = 0.1
    v, t = start, 0.0
    for dt in rng.uniform(1e-5, 7e-3, 60):
        v = voltage_after(v, command, dt, RAMP, fall)
        t += dt
        assert v == pytest.approx(voltage_response(t, command, start, RAMP, fall), rel=1e-12, abs=1e-9)


def test_closed_form_is_a_ramp_then_a_hold_and_an_exponential_then_a_hold():
    t = np.array([0.0, 0.01, 0.05, 1.0])
    up = voltage_response(t, 4000.0, 0.0, RAMP, 0.1)
    np.testing.assert_allclose(up, np.minimum(RAMP * t, 4000.0), rtol=1e-15)
    down = voltage_response(t, 1000.0, 4000.0, RAMP, 0.1)
    np.testing.assert_allclose(down, np.maximum(4000.0 * np.exp(-t / 0.1), 1000.0), rtol=1e-15)


def test_simulator_sector_voltage_follows_the_closed_form():
    # The bench's Sector II: stepped to 4 kV for 0.1 s, then off for 0.3 s; the voltage the
    # force law reads (the activation) against the closed form at each step.
    with Simulator("bench-actuator") as sim:
        dt = sim.model.opt.timestep
        drive = sim.design.drive
        ramp = drive.current_limit_a / drive.sector_capacitance_f
        on, off = round(0.1 / dt), round(0.3 / dt)
        for k in range(1, on + 1):
            sim.step(Voltages(0.0, 4000.0, 0.0, 0.0))
            assert sim.sector_voltages_v[1] == pytest.approx(min(ramp * k * dt, 4000.0), rel=1e-12)
            assert sim.sector_voltages_v[0] == 0.0
        for k in range(1, off + 1):
            sim.step(Voltages(0.0, 0.0, 0.0, 0.0))
            expected = 4000.0 * math.exp(-k * dt / drive.sector_fall_time_s)
            assert sim.sector_voltages_v[1] == pytest.approx(expected, rel=1e-9)


def test_pad_level_follows_the_voltage_it_has_reached():
    # A pad commanded to 2.5 kV: its voltage ramps at I / C_pad; its level relaxes toward
    # (V / 2.5 kV)^2 of that voltage with the engage time, so after 10 engage times it is at 1
    # (to exp(-10)); commanded off, the voltage bleeds and the level releases.
    with Simulator("horizontal-paper") as sim:
        dt = sim.model.opt.timestep
        drive, pad = sim.design.drive, sim.design.pads
        ramp = drive.current_limit_a / drive.pad_capacitance_f
        sim.step(Voltages(0.0, 0.0, 2500.0, 0.0))
        assert sim.pad_voltages_v[0] == pytest.approx(min(ramp * dt, 2500.0), rel=1e-12)
        assert sim.pad_voltages_v[1] == 0.0
        sim.step(Voltages(0.0, 0.0, 2500.0, 0.0), round(10 * pad.engage_time_s / dt))
        front, middle, rear = sim.pad_levels
        assert front == pytest.approx(1.0, abs=2 * math.exp(-10)) and rear == pytest.approx(front, rel=1e-12)
        assert middle == 0.0
        held = front
        n = round(pad.release_time_s / dt)
        sim.step(Voltages(0.0, 0.0, 0.0, 0.0), n)
        # The pad's voltage bleeds in R C_pad, far faster than the residual charge releases:
        # after one release time the level is exp(-1) of what it held plus what the bleeding
        # voltage still fed it (R C_pad / release time, 3 %, bounds that).
        assert sim.pad_voltages_v[0] == pytest.approx(
            2500.0 * math.exp(-n * dt / drive.pad_fall_time_s()), rel=1e-9
        )
        excess = drive.pad_fall_time_s() / pad.release_time_s
        assert held * math.exp(-1) < sim.pad_levels[0] < held * math.exp(-1) * (1 + excess)


def test_the_callbacks_float_step_is_voltage_after():
    # The simulator's per-step copy (floats, in control units) against the array original, to
    # round-off, for states below, at and above the command.
    from bistable_robot.sim.simulator import _charged

    rng = np.random.default_rng(5)
    dt, fall = 1e-4, 0.1
    ramp = RAMP * dt / 4000.0  # per step, in units of 4 kV
    decay = math.exp(-dt / fall)
    for volts, command in [*rng.uniform(0.0, 1.0, (200, 2)), (0.5, 0.5), (0.0, 1.0), (1.0, 0.0)]:
        expected = voltage_after(volts * 4000.0, command * 4000.0, dt, RAMP, fall) / 4000.0
        assert _charged(float(volts), float(command), ramp, decay) == pytest.approx(
            expected, rel=1e-12, abs=1e-15
        )
