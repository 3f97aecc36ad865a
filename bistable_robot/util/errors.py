"""Exceptions of the package, one per kind of failure a caller may want to catch."""


class NoSolutionError(ValueError):
    """A static problem has no solution for the inputs given.

    Raised, for example, when the guided end of an inextensible link is asked to sit
    farther from its fixed end than the link is long. The message names the input and
    the range in which a solution exists.
    """


class NoEquilibriumError(RuntimeError):
    """A quasi-static actuator problem has no stable equilibrium on the path asked for.

    ``reason`` is a short machine-readable tag ("pull-in", "snap-through",
    "breakdown", "slack", ...) and ``where`` the shuttle displacement (m) or voltage
    (V) at which the equilibrium was lost.
    """

    def __init__(self, message: str, *, reason: str, where: float | None = None):
        super().__init__(message)
        self.reason = reason
        self.where = where


class SimulationError(RuntimeError):
    """A simulation diverged or left the model's validity; it raises instead of returning numbers.

    The message names the time (s), the step and the setting that failed.
    """


class NoDisplayError(RuntimeError):
    """A window was asked for (MuJoCo's viewer, ``render_mode="human"``) where none can open: no
    display, or an offscreen ``MUJOCO_GL`` (osmesa, egl). The message, one line, says which."""


class NoSwitchWarning(UserWarning):
    """A crawl whose shuttle did not snap through the links' unstable state and back in every
    cycle: the mechanism is too stiff (or the drive too weak) for the bistable gait, and its
    speed is not the bistable robot's. The run's summary says ``switched=False``."""
