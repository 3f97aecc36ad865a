"""MJCF models: every scene compiles and steps cleanly, masses, pad holding and the gap.

Scenes include ``robot.xml`` (user-type Bi-DEA actuator, needs the Python callbacks). These
tests install no callbacks: they compile the user variant and step the built-in variant,
the same scene with ``robot.xml`` swapped for ``robot_builtin.xml`` (``_load``).
"""

import json
import math
from importlib import resources

import mujoco
import numpy as np
import pytest

from bistable_robot import models
from bistable_robot.model.design import RobotDesign, calibrated_design
from bistable_robot.model.scenes import BENCHES, SCENARIOS, VERTICAL_SCENARIOS, SimSettings
from bistable_robot.sim.model_builder import build_model

SCENES = [*SCENARIOS, *BENCHES]
PADS = ["pad_front", "pad_middle", "pad_rear"]
ROBOT_MASS_KG = 1.8e-3
PAYLOAD_KG = 10e-3
STRIDE_M = 3.4e-3
G = 9.81


def _calibration():
    text = resources.files("bistable_robot").joinpath("data/calibration.json").read_text()
    return json.loads(text)["fitted"]


def _load(scene: str, builtin: bool = True) -> mujoco.MjModel:
    """``scene-<scene>.xml`` built for the calibrated design; with ``builtin`` the shuttle gets
    the position servo (no callbacks needed)."""
    path = models.MODELS_DIR / f"scene-{scene}.xml"
    return build_model(path, calibrated_design(), SimSettings(), builtin=builtin)


def _home(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    return data


def _hold_all_pads(model, data):
    for pad in PADS:
        data.ctrl[model.actuator(f"{pad}_adhesion").id] = 1.0


def _run(model, data, seconds):
    for _ in range(round(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)


def _pad_normal_forces(model, data) -> dict[str, float]:
    """Total normal contact force on each pad, N."""
    geom_to_pad = {model.geom(f"{p}_geom").id: p for p in PADS}
    out = dict.fromkeys(PADS, 0.0)
    force = np.zeros(6)
    for i in range(data.ncon):
        contact = data.contact[i]
        for g in (contact.geom1, contact.geom2):
            if g in geom_to_pad:
                mujoco.mj_contactForce(model, data, i, force)
                out[geom_to_pad[g]] += force[0]
    return out


def _assert_no_warnings(data):
    counts = {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning)}
    assert not any(counts.values()), counts


@pytest.mark.parametrize("scene", SCENES)
def test_user_variant_compiles_without_callbacks(scene):
    assert mujoco.get_mjcb_act_gain() is None  # compile with none installed (mjcb.py, Trap 2)
    assert mujoco.get_mjcb_act_bias() is None
    assert mujoco.get_mjcb_act_dyn() is None
    model = _load(scene, builtin=False)
    shuttle = model.actuator("shuttle")
    assert shuttle.gaintype[0] == mujoco.mjtGain.mjGAIN_FIXED and shuttle.gainprm[0] == 0.0
    # User bias: the one callback returns the force and writes the rates of every state.
    assert shuttle.biastype[0] == mujoco.mjtBias.mjBIAS_USER
    assert shuttle.dyntype[0] == mujoco.mjtDyn.mjDYN_USER
    for name in ("front", "middle", "rear"):  # (voltage, level), both rates from the callback
        assert model.actuator(f"pad_{name}_adhesion").dyntype[0] == mujoco.mjtDyn.mjDYN_USER
        assert model.actuator_actnum[model.actuator(f"pad_{name}_adhesion").id] == 2
    # Two voltages and four stretches per branch of the design's membrane.
    assert model.actuator_actnum[shuttle.id] == 2 + 4 * calibrated_design().membrane.branch_count
    assert model.actuator_trnid[shuttle.id, 0] == model.joint("shuttle_slide").id


@pytest.mark.parametrize("scene", SCENES)
def test_builtin_variant_steps_under_noisy_controls(scene):
    model = _load(scene)
    data = _home(model)
    rng = np.random.default_rng(0)
    lo, hi = model.actuator_ctrlrange.T
    for _ in range(round(0.5 / model.opt.timestep)):
        data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    _assert_no_warnings(data)
    assert np.all(np.isfinite(data.qpos))
    # The robot stays on its substrate: frame within 0.2 mm of its seat height.
    assert abs(data.body("frame").xpos[2]) < 2e-4


def test_names_resolve_once():
    model = _load("horizontal-acrylic")
    for pad in PADS:
        model.body(pad)
        model.joint(f"{pad}_slide")
        model.geom(f"{pad}_geom")
        model.site(f"{pad}_site")
        model.pair(f"{pad}_contact")
        assert model.actuator(f"{pad}_adhesion").trntype[0] == mujoco.mjtTrn.mjTRN_BODY
    for name in ("frame", "shuttle"):
        model.body(name)
    model.joint("shuttle_slide")
    model.joint("frame_free")
    model.camera("track")
    model.camera("side")
    assert model.cam_mode[model.camera("track").id] == mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM


def test_contact_options():
    for scene in SCENES:
        model = _load(scene, builtin=False)
        assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        # The crawls' converged 0.1 ms, the benches' 0.25 ms (docs/accuracy.md).
        assert model.opt.timestep == (2.5e-4 if scene.startswith("bench") else 1e-4)
        assert model.opt.impratio >= 10
        assert model.opt.noslip_iterations >= 3


def test_robot_mass_is_paper_value():
    model = _load("horizontal-acrylic")
    robot = model.body_subtreemass[model.body("frame").id]
    assert robot == pytest.approx(ROBOT_MASS_KG, rel=1e-12)  # the frame takes the rest
    # Each pad is its 25 mm x 0.028 mm polyimide disc (19.5 mg); the shuttle 8 x 8 x 1 mm PETG.
    pad_mass = 1420.0 * math.pi * 0.0125**2 * 0.028e-3
    moving = model.body_subtreemass[model.body("shuttle").id]
    assert moving == pytest.approx(80e-6 + pad_mass, rel=1e-9)
    for pad in PADS:
        assert model.body_mass[model.body(pad).id] == pytest.approx(pad_mass, rel=1e-9)


def test_payload_scene_mass():
    model = _load("vertical-acrylic-payload")
    assert model.body_subtreemass[0] == pytest.approx(ROBOT_MASS_KG + PAYLOAD_KG, rel=0.01)


@pytest.mark.parametrize("scene", VERTICAL_SCENARIOS)
def test_vertical_gravity_points_against_crawl_axis(scene):
    model = _load(scene)
    np.testing.assert_allclose(model.opt.gravity, [-G, 0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize(
    ("scene", "name"), [("horizontal-paper", "paper"), ("horizontal-acrylic", "acrylic")]
)
def test_pad_friction_matches_substrate(scene, name):
    model = _load(scene)
    # Paper's is fitted to its pad datum; acrylic's is the prior that splits mu (N + F_EA).
    expected = _calibration()["substrates.paper_friction_coefficient"] if name == "paper" else None
    expected = expected or RobotDesign().substrates.substrate(name).friction_coefficient
    for pad in PADS:
        friction = model.pair_friction[model.pair(f"{pad}_contact").id]
        assert friction[0] == pytest.approx(expected, abs=1e-3)
        assert friction[1] == pytest.approx(expected, abs=1e-3)


def test_adhesion_gain_is_calibrated_ea_force():
    model = _load("horizontal-acrylic")
    for pad in PADS:
        act = model.actuator(f"{pad}_adhesion")
        assert act.gainprm[0] == pytest.approx(_calibration()["pads.ea_force_at_reference_n"], rel=1e-9)
        # level (V / 2.5 kV)^2 up to the pad's 5 kV maximum
        np.testing.assert_array_equal(act.ctrlrange, [0.0, (5000.0 / 2500.0) ** 2])


def _settled():
    model = _load("horizontal-acrylic")
    data = _home(model)
    _run(model, data, 0.3)
    return model, data


@pytest.mark.parametrize("pad", PADS)
def test_held_pad_holds_at_half_capacity(pad):
    model, data = _settled()
    data.ctrl[model.actuator(f"{pad}_adhesion").id] = 1.0
    _run(model, data, 0.2)
    normal = _pad_normal_forces(model, data)[pad]
    f_ea = _calibration()["pads.ea_force_at_reference_n"]
    assert normal > f_ea  # the adhesion presses the pad on top of its share of the weight
    mu = RobotDesign().substrates.acrylic_friction_coefficient
    body = model.body(pad).id
    data.xfrc_applied[body, 0] = 0.5 * mu * normal
    _run(model, data, 0.2)
    x0, t0 = data.xpos[body, 0], data.time
    _run(model, data, 0.5)
    creep = abs(data.xpos[body, 0] - x0) / (data.time - t0)
    assert creep < 0.01 * STRIDE_M  # the requirement: < 34 um/s
    assert creep < 1e-6  # measured ~0.005 um/s (middle pad)
    _assert_no_warnings(data)


def test_released_pads_slide_under_small_force():
    model, data = _settled()
    mu = RobotDesign().substrates.acrylic_friction_coefficient
    weight = model.body_subtreemass[model.body("frame").id] * G
    frame = model.body("frame").id
    # 1.5 x the sliding friction of the whole robot on its released pads: 10.6 mN.
    data.xfrc_applied[frame, 0] = 1.5 * mu * weight
    x0 = data.xpos[frame, 0]
    _run(model, data, 0.2)
    # free sliding at (1.5 - 1) mu g = 1.96 m/s^2 would cover 39 mm in 0.2 s
    assert data.xpos[frame, 0] - x0 > 0.5 * 0.5 * (0.5 * mu * G) * 0.2**2


@pytest.mark.parametrize("pad", PADS)
def test_adhering_one_pad_does_not_press_the_others(pad):
    model, data = _settled()
    before = _pad_normal_forces(model, data)
    share = model.body_subtreemass[model.body("frame").id] * G / 3
    for value in before.values():
        assert value == pytest.approx(share, rel=0.05)
    data.ctrl[model.actuator(f"{pad}_adhesion").id] = 1.0
    _run(model, data, 0.2)
    after = _pad_normal_forces(model, data)
    for other in PADS:
        if other != pad:
            assert after[other] == pytest.approx(before[other], rel=0.03)


def test_gap_clearance_and_robot_thickness():
    model = _load("gap-acrylic")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    ceiling = model.geom("ceiling").id
    assert model.geom_type[ceiling] == mujoco.mjtGeom.mjGEOM_BOX
    bottom = data.geom_xpos[ceiling, 2] - model.geom_size[ceiling, 2]
    substrate_z = data.geom_xpos[model.geom("substrate").id, 2]
    clearance = bottom - substrate_z
    assert clearance == pytest.approx(4e-3, abs=1e-6)
    # Robot thickness: the top of its highest collision geom (all boxes) over the substrate.
    root = model.body("frame").id
    robot = [
        g
        for g in range(model.ngeom)
        if model.body_rootid[model.geom_bodyid[g]] == root and model.geom(g).name.endswith("_geom")
    ]
    assert all(model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX for g in robot)
    tops = [data.geom_xpos[g, 2] + model.geom_size[g, 2] for g in robot]
    thickness = max(tops) - substrate_z
    assert thickness == pytest.approx(1.2e-3, abs=1e-6)
    assert thickness < clearance
    # The ceiling spans a section ahead of the robot (the front pad's edge at 0.036 m), which
    # it must cross.
    lo = data.geom_xpos[ceiling, 0] - model.geom_size[ceiling, 0]
    front = (
        data.geom_xpos[model.geom("pad_front_geom").id, 0]
        + model.geom_size[model.geom("pad_front_geom").id, 0]
    )
    assert lo > front


def test_blocked_shuttle_holds_the_servo_force():
    model = _load("bench-actuator")
    block = model.equality("shuttle_block").id
    assert not model.eq_active0[block]
    data = _home(model)
    data.eq_active[block] = 1
    data.ctrl[model.actuator("shuttle").id] = 0.002  # servo saturates at its 0.4 N
    _run(model, data, 0.2)
    # the soft 1 ms block acts as a stiff load cell: 0.4 N deflects it ~33 um (measured)
    assert abs(data.joint("shuttle_slide").qpos[0]) < 5e-5
    assert data.actuator("shuttle").force[0] == pytest.approx(0.4, rel=1e-6)
    frame = data.body("frame").xpos
    np.testing.assert_allclose(frame, [0.0, 0.0, 0.0], atol=1e-5)


STROKE_HALF_M = 2.175e-3  # the builtin servo's ctrl range: a 4.35 mm stroke


def _crawl(model, data, frequency_hz, cycles):
    """Fig. 9c gait on the builtin variant: outer pads + shuttle forward, then middle pad + back."""
    ids = [model.actuator(n).id for n in ("pad_front_adhesion", "pad_middle_adhesion", "pad_rear_adhesion")]
    shuttle = model.actuator("shuttle").id
    half = round(0.5 / frequency_hz / model.opt.timestep)
    assert half * model.opt.timestep == pytest.approx(0.5 / frequency_hz, rel=1e-9)
    for _ in range(cycles):
        for pads, target in (([1, 0, 1], STROKE_HALF_M), ([0, 1, 0], -STROKE_HALF_M)):
            data.ctrl[ids] = pads
            data.ctrl[shuttle] = target
            for _ in range(half):
                mujoco.mj_step(model, data)


@pytest.mark.parametrize(
    ("scene", "min_ratio"),
    [("horizontal-paper", 0.99), ("vertical-acrylic", 0.97), ("vertical-acrylic-payload", 0.9)],
)
def test_gait_advances_a_stroke_per_cycle(scene, min_ratio):
    # Sanity of the contact model (docs/sources.md, One body per pad): with a servo stroke of 4.35 mm, the
    # robot must advance nearly a stroke per cycle; a shared-load model crawls ~1 %.
    model = _load(scene)
    data = _home(model)
    _hold_all_pads(model, data)  # hold on while settling (vertical scenes would fall)
    _run(model, data, 0.1)
    x0 = data.body("frame").xpos[0]
    _crawl(model, data, 1.0, 2)
    advance = (data.body("frame").xpos[0] - x0) / 2
    assert min_ratio * 2 * STROKE_HALF_M < advance < 1.01 * 2 * STROKE_HALF_M
    _assert_no_warnings(data)


def test_robot_crosses_the_gap_without_touching_the_ceiling():
    model = _load("gap-acrylic")
    data = _home(model)
    ceiling = model.geom("ceiling").id
    end = data.geom_xpos[ceiling, 0] + model.geom_size[ceiling, 0]
    touched = False
    for _ in range(32):
        _crawl(model, data, 2.0, 1)
        touched |= any(ceiling in (c.geom1, c.geom2) for c in data.contact[: data.ncon])
    rear_edge = data.body("frame").xpos[0] - 0.025
    assert rear_edge > end  # crossed the whole covered section
    assert not touched


def test_adhesion_pulls_a_lifted_robot_back_across_the_contact_gap():
    # No weight presses on a wall: a robot 0.2 mm off it (inside the pads' 0.5 mm contact
    # gap) has only inactive contacts, and the adhesion actuators must still pull it back.
    model = _load("vertical-acrylic")
    data = _home(model)
    data.joint("frame_free").qpos[2] = 2e-4
    mujoco.mj_forward(model, data)
    assert data.ncon == 12  # 4 corners per pad, detected across the gap
    assert all(c.efc_address == -1 for c in data.contact[: data.ncon])
    _hold_all_pads(model, data)
    _run(model, data, 0.05)
    assert abs(data.body("frame").xpos[2]) < 2e-5
    normal = _pad_normal_forces(model, data)
    f_ea = _calibration()["pads.ea_force_at_reference_n"]
    for pad in PADS:
        assert normal[pad] == pytest.approx(f_ea, rel=0.02)


def test_integrator_names_are_mujocos():
    from bistable_robot.model.scenes import INTEGRATORS

    assert INTEGRATORS == {
        name[len("mjINT_") :].lower(): int(value) for name, value in mujoco.mjtIntegrator.__members__.items()
    }
