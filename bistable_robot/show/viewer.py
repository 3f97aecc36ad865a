"""The gait run in MuJoCo's interactive viewer (``mujoco.viewer.launch_passive``), in real time.

The viewer is a GLFW window: it needs a display (``DISPLAY`` or ``WAYLAND_DISPLAY`` on Linux) and
an on-screen backend (``MUJOCO_GL`` unset or ``glfw``). Where it cannot open,
:func:`view_gait` raises :class:`~bistable_robot.util.errors.NoDisplayError` with one line saying why
(:func:`bistable_robot.util.gl_backend.viewer_unavailable_reason`), before anything is built. MuJoCo
is imported only inside :func:`view_gait`. On macOS the passive viewer needs ``mjpython``.
"""

from __future__ import annotations

import math
import time

from bistable_robot.util.errors import NoDisplayError
from bistable_robot.util.gl_backend import viewer_unavailable_reason

FRAME_PERIOD_S = 1.0 / 60.0
"""Wall time (s) between two window updates: 60 frames/s."""

MAX_LAG_S = 0.25
"""Simulated time (s) the viewer may fall behind the wall clock before it stops catching up (a
slow machine, or the window dragged) and runs on from where it is: a slower but steady picture
instead of a burst of steps."""


def require_viewer(what: str = "the viewer") -> None:
    """Raise :class:`~bistable_robot.util.errors.NoDisplayError` (one line) if MuJoCo's viewer cannot
    open a window here; ``what`` starts the message."""
    reason = viewer_unavailable_reason()
    if reason is not None:
        raise NoDisplayError(f"{what}: {reason}")


def view_gait(
    scenario: str,
    *,
    frequency: float,
    design=None,
    seconds: float | None = None,
    inputs=None,
    **overrides,
) -> dict:
    """Run the Fig. 9c gait in ``scenario`` in MuJoCo's viewer, in real time, until the window closes.

    Args:
        scenario: A name of :data:`~bistable_robot.model.scenes.SCENARIOS`.
        frequency: Gait frequency (Hz).
        design: The robot; default the calibrated design.
        inputs: The run's inputs as the caller checked them
            (:func:`~bistable_robot.model.scenes.inputs_of_run`), instead of ``design`` and the
            overrides.
        seconds: Stop the physics after this much simulated time (s); None runs until the window
            is closed. The window stays open after the physics stops.
        **overrides: Design, settings and gait fields, as :func:`bistable_robot.sim.rollout.simulate`
            takes (checked by :func:`bistable_robot.model.scenes.run_inputs` before anything opens).

    Returns:
        ``{"time_s": simulated time reached (s), "fell": bool, "fell_reason": str | None}``: a robot
        that leaves its substrate (:meth:`~bistable_robot.sim.simulator.Simulator.off_substrate`)
        stops the physics, and the window shows where it fell.

    Raises:
        ValueError: Bad input (checked first).
        NoDisplayError: No window can open here (checked before anything is built).
        SimulationError: The run diverged (the window is closed first).
    """
    if seconds is not None and not (
        isinstance(seconds, int | float) and math.isfinite(seconds) and seconds > 0
    ):
        raise ValueError(f"seconds={seconds!r} must be a finite number of seconds > 0, or None")
    from bistable_robot.model.scenes import inputs_of_run

    # Bad input first (named as everywhere), then whether a window can open at all.
    inputs = inputs_of_run(scenario, frequency=frequency, inputs=inputs, design=design, overrides=overrides)
    require_viewer("the viewer")
    import mujoco.viewer

    from bistable_robot.sim.simulator import Simulator

    gait, fell = inputs.gait, None
    with Simulator(scenario, inputs=inputs) as sim:
        data, dt = sim.data, sim.model.opt.timestep
        end_s = math.inf if seconds is None else float(seconds)
        with mujoco.viewer.launch_passive(sim.model, data) as handle:
            start = time.perf_counter()
            while handle.is_running():
                frame_start = time.perf_counter()
                target = min(frame_start - start, end_s)
                if target - data.time > MAX_LAG_S:  # behind: run on from here, do not race
                    start += target - data.time - MAX_LAG_S
                    target = data.time + MAX_LAG_S
                with handle.lock():  # the viewer reads the data between syncs
                    until = round(target / dt)  # in fine steps (Simulator.tick)
                    if fell is None:
                        fell = sim.run_to(gait, until)
                    sim.check_warnings()
                handle.sync()
                time.sleep(max(0.0, FRAME_PERIOD_S - (time.perf_counter() - frame_start)))
        return {"time_s": float(data.time), "fell": fell is not None, "fell_reason": fell}
