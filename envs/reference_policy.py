"""The Fig. 9c gait as a policy on :class:`~bistable_robot.envs.crawler_env.CrawlerEnv`.

The gait is open loop, a function of time only. The env's observation carries the time only
modulo ``1 / phase_frequency_hz`` (its phase clock), so the policy keeps its own clock: it
counts its calls, one per env step, and samples the gait at the START of each control period
(zero-order hold, what a digital controller with that period does). Call :meth:`GaitPolicy.reset`
with each ``env.reset``. Alternatively pass ``time_s`` (e.g. ``env.unwrapped.data.time``).

Sampling quantises the gait's switching times to the control period: with the default 10 ms
an actuator delay of 63 ms acts as 70 ms (the default gait has none, and its edges fall on
the grid).
"""

from __future__ import annotations

import numpy as np

from bistable_robot.physics.gait import Gait

from .crawler_env import ACTION_SCALE_V


class GaitPolicy:
    """``policy(observation) -> action`` playing ``gait`` one control period at a time.

    Args:
        gait: The gait; its voltages must fit the env's action range
            (sectors <= 4 kV, pads <= 2.5 kV, :data:`ACTION_SCALE_V`).
        control_period_s: The env's control period (s), ``env.unwrapped.dt``.
    """

    def __init__(self, gait: Gait, control_period_s: float = 0.01):
        if gait.actuator_voltage_v > ACTION_SCALE_V[0] or gait.pad_voltage_v > ACTION_SCALE_V[2]:
            raise ValueError(
                f"gait voltages ({gait.actuator_voltage_v:g} V, pads {gait.pad_voltage_v:g} V) exceed the "
                f"env's action range ({ACTION_SCALE_V[0]:g} V, pads {ACTION_SCALE_V[2]:g} V)"
            )
        if not control_period_s > 0.0:
            raise ValueError(f"control_period_s={control_period_s!r} must be > 0")
        self.gait = gait
        self.control_period_s = float(control_period_s)
        self._steps = 0

    def reset(self) -> None:
        """Restart the policy's clock at t = 0 (call with ``env.reset``)."""
        self._steps = 0

    def action(self, time_s: float) -> np.ndarray:
        """The action (float32, in [0, 1]^4) of the gait at ``time_s`` (s)."""
        volts = self.gait(time_s)
        return np.array([v / s for v, s in zip(volts, ACTION_SCALE_V, strict=True)], dtype=np.float32)

    def __call__(self, observation=None, time_s: float | None = None) -> np.ndarray:
        """The action for the next env step; ``observation`` is ignored (open loop).

        Args:
            observation: Unused.
            time_s: Episode time (s) at the start of the step; default the policy's own count
                of calls since :meth:`reset` times ``control_period_s``.
        """
        if time_s is None:
            time_s = self._steps * self.control_period_s
        self._steps += 1
        return self.action(time_s)
