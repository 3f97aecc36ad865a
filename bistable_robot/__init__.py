"""bistable_robot: simulator of the bi-stable thin soft crawling robot.

Sub-packages by job, each importing only the ones below it (imports inside functions count):

- :mod:`~bistable_robot.util`: input checks, atomic writes, errors, units, the disk cache, the
  code digest, the GL backend choice;
- :mod:`~bistable_robot.physics`: the physics in SI units, numpy and scipy only;
- :mod:`~bistable_robot.model`: the robot as data (:class:`RobotDesign`, the stored
  calibration: :func:`calibrated_design` is the package's robot), its scenes and run settings;
- :mod:`~bistable_robot.sim`: MuJoCo (the model builder, the actuator law, the simulator, the
  benches);
- :mod:`~bistable_robot.studies` and :mod:`~bistable_robot.show`, which never import each
  other: many runs and what they make (fits, validation, sweeps), and pictures of runs;
- on top: :mod:`~bistable_robot.cli`, the gymnasium envs (:mod:`bistable_robot.envs`) and the
  scripts.

Only ``sim``, ``show`` and the envs import mujoco. ``lint-imports`` checks the rule (the
contracts in ``pyproject.toml``).
"""

from importlib.metadata import version as _version

# First, before any module that imports mujoco: MuJoCo reads MUJOCO_GL once, at its import, and a
# headless process left at its GLFW default could never render (osmesa, else egl; a user's
# MUJOCO_GL or a display is respected). Imports nothing heavy, loads no library.
from bistable_robot.util.gl_backend import select_default_backend as _select_default_backend

_select_default_backend()

from bistable_robot.envs import register_envs as _register_envs  # noqa: E402
from bistable_robot.model.design import RobotDesign, calibrated_design, load_design  # noqa: E402
from bistable_robot.physics.mechanism import MechanismParams, mechanism_force  # noqa: E402
from bistable_robot.util.errors import NoEquilibriumError, NoSolutionError, SimulationError  # noqa: E402

__version__ = _version("bistable-robot")

from bistable_robot import _moved  # noqa: E402

_moved.install()


def simulate(scenario: str, **kwargs):
    """Run a gait in a scenario: :func:`bistable_robot.sim.rollout.simulate` (imported on first
    use, because importing MuJoCo must wait for a renderer's GL backend choice)."""
    from bistable_robot.sim.rollout import simulate as _simulate

    return _simulate(scenario, **kwargs)


def optimize(scenario: str, *, video: bool = True, **kwargs):
    """A design study: :func:`bistable_robot.studies.optimize.optimize` (every argument but
    ``video``), then, with ``video`` and a feasible trial, a short video of the optimum,
    ``best.mp4`` beside its ``best.toml`` (two gait cycles, at least 2 s; added to ``paths``)."""
    import dataclasses

    from bistable_robot.studies.optimize import optimize as _optimize

    result = _optimize(scenario, **kwargs)
    best = result.best_run()
    if not video or best is None:
        return result
    from bistable_robot.show.render import render_video

    frequency, design, overrides = best
    output = result.paths["best"].parent / "best.mp4"
    render_video(scenario, frequency=frequency, seconds=max(2.0, 2.0 / frequency), output=output, width=480,
                 height=360, plain=True, progress=False, design=design, **overrides)  # fmt: skip
    return dataclasses.replace(result, paths={**result.paths, "video": output})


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
    "optimize",
    "simulate",
]
