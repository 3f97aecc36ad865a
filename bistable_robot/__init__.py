"""bistable_robot: simulator of the bi-stable thin soft crawling robot.

Physics modules (pure numpy/scipy, SI units): :mod:`~bistable_robot.beam`,
:mod:`~bistable_robot.mechanism`, :mod:`~bistable_robot.elastomer`, :mod:`~bistable_robot.dea`,
:mod:`~bistable_robot.bidea`, :mod:`~bistable_robot.pad`; the robot as data in
:mod:`~bistable_robot.design` (:func:`calibrated_design` is the package's robot); bench
measurements in :mod:`~bistable_robot.bench`, the fits to them and the fitted parameters in
:mod:`~bistable_robot.calibration`.
"""

from importlib.metadata import version as _version

# First, before any module that imports mujoco: MuJoCo reads MUJOCO_GL once, at its import, and a
# headless process left at its GLFW default could never render (osmesa, else egl; a user's
# MUJOCO_GL or a display is respected). Imports nothing heavy, loads no library.
from bistable_robot.gl_backend import select_default_backend as _select_default_backend

_select_default_backend()

from bistable_robot.design import RobotDesign, calibrated_design, load_design  # noqa: E402
from bistable_robot.envs import register_envs as _register_envs  # noqa: E402
from bistable_robot.errors import NoEquilibriumError, NoSolutionError, SimulationError  # noqa: E402
from bistable_robot.mechanism import MechanismParams, mechanism_force  # noqa: E402

__version__ = _version("bistable-robot")


def simulate(scenario: str, **kwargs):
    """Run a gait in a scenario: :func:`bistable_robot.simulator.simulate` (imported on first
    use, because importing MuJoCo must wait for a renderer's GL backend choice)."""
    from bistable_robot.simulator import simulate as _simulate

    return _simulate(scenario, **kwargs)


# Gymnasium 1.x discovers no entry points: the BistableRobot/ ids exist once the package is imported.
_register_envs()

__all__ = [
    "MechanismParams",
    "NoEquilibriumError",
    "NoSolutionError",
    "RobotDesign",
    "SimulationError",
    "__version__",
    "calibrated_design",
    "load_design",
    "mechanism_force",
    "simulate",
]
