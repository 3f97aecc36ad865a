"""The compiled MuJoCo model of one scene for one design: the MJCF's topology, the design's numbers.

The files in ``models/`` hold the topology and the appearance (bodies, joints, contact pairs,
cameras, solver settings with the reasons for them); every physical number of the robot and
its scene comes from the :class:`~bistable_robot.model.design.RobotDesign`, set here by editing the
scene's :class:`mujoco.MjSpec` before it is compiled (dm_control's ``_make_model`` way):

=========================  ====================================================================
design                     what it sets
=========================  ====================================================================
``pads``                   pad collision squares (the disc's area) and visual discs, their
                           heights, masses and inertias; the adhesion gain (EA force at
                           level 1) and the level range ``(V_max / V_ref)**n``
``membrane``               the shuttle actuator's activations: 2 voltages + 4 per branch
``substrates``             the pad/substrate pairs' sliding friction, for the scene's
                           substrate (its ``<custom><text name="substrate">``)
``bodies``                 frame and shuttle masses and inertias (frame: the rest of the
                           robot's mass after the shuttle and the pads)
``actuator``               frame plate size and the outer pads' places (its edges), shuttle size
``scene``                  the payload's mass; the gap ceiling's height
shuttle stops              ``shuttle_slide``'s range, from the links (given by the simulator)
=========================  ====================================================================

Numerical settings (:class:`~bistable_robot.model.scenes.SimSettings`) are applied to the spec's
options; the ``axis`` fidelity replaces the frame's free joint by a slide along x.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco

from bistable_robot.model.design import RobotDesign
from bistable_robot.model.scenes import CONES as CONE_NAMES
from bistable_robot.model.scenes import INTEGRATORS, SimSettings
from bistable_robot.physics import dea
from bistable_robot.physics.gait import PAPER_ACTUATOR_VOLTAGE_V
from bistable_robot.sim import mjcb

PADS = ("front", "middle", "rear")
FRAME_THICKNESS_M = 1.1e-3
"""The Bi-DEA's thickness (paper: 1.1 mm), the frame plate's; its bottom is 0.1 mm up."""
SHUTTLE_THICKNESS_M = 1e-3
"""The 1 mm PETG sheet of the shuttle."""
SECTOR_VOLTAGE_STATES = 2
"""The shuttle actuator's first activations: the voltages Sectors I and II have reached."""
USERDATA = 2
"""``mjData.userdata`` slots the law writes: the least and greatest shuttle displacement (m)
its steps have seen since the run last set them (a cycle's stroke, read once a cycle)."""
LAW_NUMERIC = "bistable_robot_law"
"""The custom numeric holding the compiled law's parameters (:mod:`bistable_robot.sim.compiled`)."""
CONES = {name: getattr(mujoco.mjtCone, f"mjCONE_{name.upper()}") for name in CONE_NAMES}


def scene_substrate(spec: mujoco.MjSpec) -> str:
    """The substrate the scene declares (``<custom><text name="substrate" data="...">``)."""
    return spec.text("substrate").data


def build_model(
    path,
    design: RobotDesign,
    settings: SimSettings,
    *,
    shuttle_range_m: tuple[float, float] | None = None,
    builtin: bool = False,
    law_size: int = 0,
) -> mujoco.MjModel:
    """Compile the scene file ``path`` with ``design``'s numbers and ``settings``' options.

    Args:
        path: A scene of ``models/`` (it includes robot.xml).
        design: The robot.
        settings: Timestep, integrator, contact options (None: the scene's) and fidelity.
        shuttle_range_m: ``shuttle_slide``'s range (m), the links' stops; None: the file's.
        builtin: Include ``robot_builtin.xml`` instead (a built-in servo on the shuttle, lag-free
            pads: steps without callbacks, for the model tests and the step-rate baseline).
        law_size: If > 0, a custom numeric :data:`LAW_NUMERIC` of this many zeros, for the
            compiled law's parameters (the simulator fills it once the addresses are known).
    """
    path = Path(path)
    if builtin:
        text = path.read_text().replace('file="robot.xml"', 'file="robot_builtin.xml"')
        include = {p.name: p.read_bytes() for p in path.parent.glob("*.xml")}
        spec = mujoco.MjSpec.from_string(text, include=include)
    else:
        spec = mujoco.MjSpec.from_file(str(path))
    _set_pads(spec, design)
    _set_bodies(spec, design)
    mu = design.substrates.substrate(scene_substrate(spec)).friction_coefficient
    for pair in spec.pairs:
        if pair.name.startswith("pad_"):
            pair.friction[:2] = mu  # sliding, both tangent directions; torsion and rolling kept
    spec.geom("substrate").friction[0] = mu  # for the frame or shuttle, should they touch it
    if _has(spec.body, "payload"):
        spec.body("payload").mass = design.scene.payload_mass_kg
    if _has(spec.geom, "ceiling"):
        ceiling = spec.geom("ceiling")
        ceiling.pos[2] = design.scene.gap_height_m + ceiling.size[2]
    if shuttle_range_m is not None:
        spec.joint("shuttle_slide").range = list(shuttle_range_m)
    shuttle = spec.actuator("shuttle")
    if shuttle.dyntype == mujoco.mjtDyn.mjDYN_USER:  # robot.xml: two voltages, 4 per branch
        shuttle.actdim = SECTOR_VOLTAGE_STATES + dea.state_size(design.membrane)
        # ctrl is a sector's command over the paper's 4 kV, up to what this design takes.
        top = design.max_sector_voltage_v / PAPER_ACTUATOR_VOLTAGE_V
        shuttle.ctrlrange = spec.actuator("sector_i").ctrlrange = [0.0, top]
    spec.nuserdata = USERDATA
    if law_size:
        spec.add_numeric(name=LAW_NUMERIC, data=[0.0] * law_size, size=law_size)
    _set_options(spec, settings)
    if settings.fidelity == "axis":
        _confine_to_axis(spec)
    return mjcb.compile_spec(spec)


def _has(find, name: str) -> bool:
    return find(name) is not None


def _set_pads(spec: mujoco.MjSpec, design: RobotDesign) -> None:
    pads = design.pads
    radius, half_thickness = pads.diameter_m / 2, pads.thickness_m / 2
    half_square = radius * math.sqrt(math.pi) / 2  # a square of the disc's area
    level_max = (pads.max_voltage_v / pads.reference_voltage_v) ** pads.voltage_exponent
    outer_x = design.actuator.frame_length_m / 2
    for name in PADS:
        body = spec.body(f"pad_{name}")
        body.mass = pads.mass_kg
        body.inertia = [pads.mass_kg * radius**2 / 4] * 2 + [pads.mass_kg * radius**2 / 2]  # a disc
        if name == "middle":  # under the shuttle: from the shuttle's centre down to its own
            body.pos[2] = half_thickness - spec.body("shuttle").pos[2]
        else:
            body.pos[0] = outer_x if name == "front" else -outer_x
            body.pos[2] = half_thickness
        spec.geom(f"pad_{name}_geom").size = [half_square, half_square, half_thickness]
        spec.geom(f"pad_{name}_visual").size = [radius, half_thickness, 0.0]
        actuator = spec.actuator(f"pad_{name}_adhesion")
        actuator.gainprm[0] = pads.ea_force_n  # the pad's own area's
        if actuator.actdim == 2:  # robot.xml: ctrl the voltage commanded, act (voltage, level)
            voltage_max = pads.max_voltage_v / pads.reference_voltage_v
            actuator.ctrlrange = [0.0, voltage_max]
            actuator.actrange = [0.0, max(level_max, voltage_max)]
        else:  # robot_builtin.xml: ctrl and act the level, no voltage state
            actuator.ctrlrange = [0.0, level_max]
            if actuator.actlimited == mujoco.mjtLimited.mjLIMITED_TRUE:
                actuator.actrange = [0.0, level_max]


def _set_bodies(spec: mujoco.MjSpec, design: RobotDesign) -> None:
    frame, shuttle = spec.body("frame"), spec.body("shuttle")
    side, thick = design.actuator.frame_length_m, FRAME_THICKNESS_M
    frame.mass = design.bodies.frame_mass_kg(design.pads.mass_kg)
    frame.inertia = _plate_inertia(frame.mass, side, thick)
    for geom in ("frame_visual", "frame_geom"):
        spec.geom(geom).size[:2] = side / 2
    for site, x in (("frame_front", side / 2), ("frame_rear", -side / 2), ("payload_mount", -side / 2)):
        spec.site(site).pos[0] = x
    side = design.actuator.shuttle_length_m
    shuttle.mass = design.bodies.shuttle_mass_kg
    shuttle.inertia = _plate_inertia(shuttle.mass, side, SHUTTLE_THICKNESS_M)
    for geom in ("shuttle_visual", "shuttle_geom"):
        spec.geom(geom).size[:2] = side / 2
    spec.site("load_cell").pos[0] = side / 2


def _plate_inertia(mass: float, side: float, thickness: float) -> list[float]:
    """Principal inertia (kg m^2) of a square plate of ``side`` x ``side`` x ``thickness``."""
    in_plane = mass * (side**2 + thickness**2) / 12
    return [in_plane, in_plane, mass * side**2 / 6]


def _set_options(spec: mujoco.MjSpec, settings: SimSettings) -> None:
    option = spec.option
    if settings.timestep is not None:
        option.timestep = settings.timestep
    if settings.integrator is not None:
        option.integrator = INTEGRATORS[settings.integrator]
    if settings.cone is not None:
        option.cone = CONES[settings.cone]
    if settings.impratio is not None:
        option.impratio = settings.impratio
    if settings.noslip_iterations is not None:
        option.noslip_iterations = settings.noslip_iterations


def _confine_to_axis(spec: mujoco.MjSpec) -> None:
    """The frame's free joint replaced by a slide along the crawl axis x."""
    spec.delete(spec.joint("frame_free"))
    spec.body("frame").add_joint(name="frame_free", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    for key in spec.keys:  # the free joint's 7 coordinates become the slide's one (x)
        qpos = list(key.qpos)
        key.qpos = [qpos[0], *qpos[7:]]
