"""The paper's test benches run on the MuJoCo model: Figs. 4b, 6a, 6b and 6c.

Each function builds one :class:`~bistable_robot.sim.simulator.Simulator` on a bench scene (frame
welded to the world), drives it as the paper's experiment did and returns what the paper's
sensor read. ``bias_m=None`` is the I-DEA (membrane on the bare frame, no links); a number is
the Bi-DEA with that shuttle bias h. The quasi-static solvers of :mod:`bistable_robot.physics.bidea`
and :mod:`bistable_robot.physics.dea` predict the same numbers at long times (tests compare them);
the benches add the dynamics (inertia, the membrane's viscosity, the pads left off).
"""

from __future__ import annotations

import math

import numpy as np

from bistable_robot.model.scenes import study_callback
from bistable_robot.physics.gait import Voltages
from bistable_robot.sim.simulator import Simulator
from bistable_robot.util.checks import require_positive

VOLTAGE_V = 4000.0
"""The paper's actuator voltage (Fig. 6b, 6c; the 4 kV point of Fig. 6a)."""

OFF = Voltages(0.0, 0.0, 0.0, 0.0)


def _actuator_bench(bias_m: float | None, **settings) -> Simulator:
    settings.setdefault("callback", study_callback())
    if bias_m is None:
        return Simulator("bench-actuator", links=False, **settings)
    return Simulator("bench-actuator", bias_m=bias_m, **settings)


def _steps(sim: Simulator, seconds: float) -> int:
    return round(seconds / sim.model.opt.timestep)


def free_stroke(bias_m: float | None, voltage_v: float = VOLTAGE_V, *, seconds: float = 5.0, **settings):
    """Fig. 6a: shuttle displacement (m) ``seconds`` after a step of ``voltage_v`` (V) on
    Sector II, Sector I off, frame held. 5 s is 8 relaxation times of network B."""
    require_positive("seconds", seconds)
    with _actuator_bench(bias_m, **settings) as sim:
        sim.step(Voltages(0.0, voltage_v, 0.0, 0.0), _steps(sim, seconds))
        return sim.shuttle_u_m


def step_response(
    bias_m: float | None,
    voltage_v: float = VOLTAGE_V,
    *,
    seconds: float = 0.5,
    sample_s: float = 1e-3,
    **settings,
) -> tuple[np.ndarray, np.ndarray]:
    """The Fig. 6a step as a time series: ``(t, u)`` (s, m), the shuttle displacement sampled
    every ``sample_s`` (rounded to whole timesteps) for ``seconds`` after the step."""
    require_positive("seconds", seconds)
    require_positive("sample_s", sample_s)
    with _actuator_bench(bias_m, **settings) as sim:
        every = max(1, _steps(sim, sample_s))
        t, u = [], []
        for _ in range(_steps(sim, seconds) // every):
            sim.step(Voltages(0.0, voltage_v, 0.0, 0.0), every)
            t.append(sim.data.time)
            u.append(sim.shuttle_u_m)
        sim.check_warnings()
    return np.array(t), np.array(u)


def square_wave_amplitude(
    bias_m: float | None, frequency_hz: float, *, voltage_v: float = VOLTAGE_V, cycles: int = 3, **settings
) -> float:
    """Fig. 6b: displacement amplitude (m) under a square wave, Sector II on for the first half
    of each cycle and Sector I for the second: the shuttle's position at the end of the
    Sector II half minus that at the end of the Sector I half, averaged over the cycles after
    the first. (End-of-half positions, not peaks: the shuttle rings after each switch, lightly
    damped, and a peak-to-peak reading would measure the ringing.)"""
    require_positive("frequency_hz", frequency_hz)
    if int(cycles) != cycles or cycles < 2:
        raise ValueError(f"cycles={cycles!r} must be an integer >= 2 (the first cycle is left out)")
    push, pull = Voltages(0.0, voltage_v, 0.0, 0.0), Voltages(voltage_v, 0.0, 0.0, 0.0)
    with _actuator_bench(bias_m, **settings) as sim:
        half = _steps(sim, 0.5 / frequency_hz)
        travel = []
        for _cycle in range(int(cycles)):
            sim.step(push, half)
            pushed = sim.shuttle_u_m
            sim.step(pull, half)
            travel.append(pushed - sim.shuttle_u_m)
        sim.check_warnings()
    return float(np.mean(travel[1:]))


def held_force(
    bias_m: float | None, u_m: float, voltage_v: float = VOLTAGE_V, *, settle_s: float = 3.0, **settings
) -> float:
    """Fig. 6c: force (N) the load cell reads with the shuttle held at ``u_m`` (m) and Sector II
    stepped to ``voltage_v`` (V), ``settle_s`` after the step (3 s: 5 relaxation times).

    The shuttle is held by the bench's ``shuttle_block`` joint equality, moved to ``u_m``; at
    rest the load cell carries exactly the actuator's force on the shuttle, ``F_D - F_M``.
    """
    require_positive("settle_s", settle_s)
    with _actuator_bench(bias_m, **settings) as sim:
        model, data = sim.model, sim.data
        block = model.equality("shuttle_block").id
        model.eq_data[block, 0] = u_m  # polycoef[0]: q = u_m
        data.eq_active[block] = 1
        data.joint("shuttle_slide").qpos[0] = u_m
        sim.step(OFF, _steps(sim, 0.05))  # seat the shuttle on its hold before the step
        sim.step(Voltages(0.0, voltage_v, 0.0, 0.0), _steps(sim, settle_s))
        sim.check_warnings()
        return float(data.sensor("shuttle_actuator_force").data[0])


def mechanism_drag(bias_m: float, *, speed_m_s: float = 1e-4, samples: int = 200, **settings):
    """Fig. 4b: the mechanism alone (no membrane) dragged from its as-cut state a1 through a5
    to its stop, at ``speed_m_s`` (m/s; the paper's 0.1 mm/s), by the bench's servo.

    Returns:
        ``(d, force)``: arrays of the mechanism displacement from a1 (m) and the force (N) the
        servo applies along +d (the load cell), ``samples`` points.
    """
    require_positive("speed_m_s", speed_m_s)
    settings.setdefault("callback", study_callback())
    with Simulator("bench-mechanism", bias_m=bias_m, membrane=False, **settings) as sim:
        model, data = sim.model, sim.data
        drag = model.actuator("drag").id
        a5 = sim.actuator.bonded_displacement_m
        direction = sim.actuator.direction
        u_start = -a5 / direction  # a1, d = 0
        # End 0.05 mm short of the links' stop (simulator.LINK_STOP_FORCE_N), where the joint
        # limit, not the links, would take the load.
        stop = model.jnt_range[model.joint("shuttle_slide").id][0 if direction < 0 else 1]
        u_end = stop - math.copysign(5e-5, stop - u_start)
        data.joint("shuttle_slide").qpos[0] = u_start
        data.ctrl[drag] = u_start
        sim.step(OFF, _steps(sim, 0.05))
        total = _steps(sim, abs(u_end - u_start) / speed_m_s)
        per_sample = max(1, total // samples)
        dt = model.opt.timestep
        d, force = [], []
        for k in range(total // per_sample):
            data.ctrl[drag] = u_start + math.copysign(speed_m_s, u_end - u_start) * (k + 1) * per_sample * dt
            sim.step(OFF, per_sample)
            d.append(sim.actuator.bonded_displacement_m + direction * sim.shuttle_u_m)
            # The servo's force along +u, turned to +d.
            force.append(direction * data.sensor("drag_force").data[0])
        sim.check_warnings()
    return np.array(d), np.array(force)
