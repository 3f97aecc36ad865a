"""Every design field reaches the compiled model or the actuator law: changing it changes the
model's arrays or a short run, and nothing else is needed to make it count. The ``limits``
group, the optimiser's constraints, changes neither."""

import mujoco
import numpy as np
import pytest

from bistable_robot.model.design import RobotDesign, calibrated_design
from bistable_robot.physics.gait import Voltages
from bistable_robot.sim.simulator import Simulator

PUSH = Voltages(sector_i=0.0, sector_ii=4000.0, outer_pads=2500.0, middle_pad=0.0)
SWAP = Voltages(sector_i=0.0, sector_ii=4000.0, outer_pads=0.0, middle_pad=2500.0)  # pads release
SCENE_OF = {
    "scene.payload_mass_kg": "vertical-acrylic-payload",
    "scene.gap_height_m": "gap-acrylic",
    "substrates.acrylic_friction_coefficient": "horizontal-acrylic",
    "substrates.acrylic_release_time_s": "horizontal-acrylic",
    "actuator.bonded_offset_m": "bench-actuator",  # the I-DEA's shuttle offset (no links)
}


def _changed(path: str, value):
    """Another valid value: 5 % more, the other switch or state, or an offset of 0.5 mm (the
    frame's bow: 50 um, about 4 mm rails)."""
    if path == "mechanism.frame_inward_m":
        return 50e-6
    if path == "membrane.breakdown_field_v_per_m":
        return 5e7  # a limit: below the 4 kV field at rest (about 8e7 V/m), so 4 kV is refused
    if isinstance(value, bool):
        return not value
    if isinstance(value, str):
        return {"a5": "a1", "a1": "a5"}[value]
    if isinstance(value, int):  # membrane.branch_count: one branch more
        return value + 1
    return value * 1.05 if value else 0.5e-3


def _model_arrays(model) -> dict:
    out = {}
    for name in dir(model):
        if not name.startswith("_"):
            value = getattr(model, name, None)
            if isinstance(value, np.ndarray):
                out[name] = value.copy()
    return out


def _run(scenario: str, design, steps: int = 400):
    """The model's arrays and the trajectory (qpos, act) of a short push, then a pad swap."""
    links = scenario != "bench-actuator"
    with Simulator(scenario, design=design, links=links) as sim:
        arrays = _model_arrays(sim.model)
        trajectory = []
        for k in range(steps):
            sim.step(PUSH if k < steps // 2 else SWAP)
            trajectory.append(np.concatenate([sim.data.qpos, sim.data.act]))
    return arrays, np.array(trajectory)


# The membrane on the links builds its loaded table for the design (half a minute cold): in
# the full suite only.
@pytest.mark.parametrize(
    "path",
    [
        pytest.param(p, marks=pytest.mark.slow) if p == "assembly.membrane_on_links" else p
        for p in RobotDesign.paths()
    ],
)
def test_changing_a_design_field_changes_the_model_or_the_run(path):
    base = calibrated_design()
    slot = path.removeprefix("membrane.branch_").split("_")[0]
    if slot.isdigit() and int(slot) > base.membrane.branch_count:  # a slot in use only from N = slot
        base = base.replace({"membrane.branch_count": int(slot)})
    scenario = SCENE_OF.get(path, "horizontal-paper")
    changed = base.replace({path: _changed(path, base.get(path))})
    arrays, trajectory = _run(scenario, base)
    if path == "membrane.breakdown_field_v_per_m":
        assert changed.max_sector_voltage_v == pytest.approx(5e7 * changed.membrane.prestretched_thickness_m)
        with pytest.raises(ValueError, match=r"sector_ii=4000.0 V is outside .* max_sector_voltage_v"):
            _run(scenario, changed)
        return
    if path == "assembly.axial_stretch":  # inextensible links: refused, and said why
        with pytest.raises(ValueError, match="simulator needs axial_stretch=True"):
            _run(scenario, changed)
        return
    arrays2, trajectory2 = _run(scenario, changed)
    model_changed = [k for k in arrays if not np.array_equal(arrays[k], arrays2[k], equal_nan=True)]
    if path.startswith("limits."):  # the optimiser's constraints (tests/studies/test_optimize.py): no run's
        assert not model_changed and np.array_equal(trajectory, trajectory2), path
        return
    assert model_changed or not np.array_equal(trajectory, trajectory2), path


def test_the_builder_sets_the_designs_numbers_into_the_model():
    """The numbers themselves, not only that they change something."""
    design = calibrated_design().replace({"pads.diameter_m": 20e-3, "scene.gap_height_m": 5e-3})
    with Simulator("gap-acrylic", design=design) as sim:
        m = sim.model
        pad = m.body("pad_front").id
        assert m.body_mass[pad] == pytest.approx(design.pads.mass_kg, rel=1e-12)
        half = m.geom_size[m.geom("pad_front_geom").id]
        assert (2 * half[0]) ** 2 == pytest.approx(np.pi * 0.01**2, rel=1e-12)  # the disc's area
        gain = m.actuator_gainprm[m.actuator("pad_front_adhesion").id, 0]
        # The 20 mm pad holds its area's share of the 25 mm reference pad's force.
        assert gain == pytest.approx(design.pads.ea_force_at_reference_n * (20 / 25) ** 2, rel=1e-12)
        mu = m.pair_friction[m.pair("pad_middle_contact").id, :2]
        np.testing.assert_array_equal(mu, design.substrates.acrylic_friction_coefficient)
        ceiling = m.geom("ceiling").id
        mujoco.mj_forward(m, sim.data)
        assert sim.data.geom_xpos[ceiling, 2] - m.geom_size[ceiling, 2] == pytest.approx(5e-3, abs=1e-12)
        assert m.body_subtreemass[m.body("frame").id] == pytest.approx(design.bodies.robot_mass_kg, rel=1e-12)


def test_a_design_file_read_back_gives_a_bit_identical_run(tmp_path):
    """``bistable-robot design -o`` then ``--design``: the same run, bit for bit, as the design
    in memory (floats are written by repr)."""
    from bistable_robot.cli import main
    from bistable_robot.model.design import load_design
    from bistable_robot.sim.rollout import simulate

    path = tmp_path / "d.toml"
    argv = ["design", "--set", "release_time_s=0.1234567890123", "--set", "link_width_m=6.1e-4"]
    assert main([*argv, "-o", str(path)]) == 0
    design = calibrated_design().replace({"release_time_s": 0.1234567890123, "link_width_m": 6.1e-4})
    assert load_design(path) == design
    a = simulate("horizontal-paper", frequency=2.0, cycles=2, design=load_design(path))
    b = simulate("horizontal-paper", frequency=2.0, cycles=2, design=design)
    np.testing.assert_array_equal(a.frame_x_m, b.frame_x_m)
    np.testing.assert_array_equal(a.shuttle_u_m, b.shuttle_u_m)
    assert a.summary["design_sha256"] == b.summary["design_sha256"] == design.digest


def test_the_gaits_default_is_the_paper_gait_as_drawn_whatever_the_pads():
    from bistable_robot.model.scenes import run_inputs

    slow = calibrated_design().replace({"pads.engage_time_s": 0.1})
    assert run_inputs("horizontal-paper", frequency=1.0, design=slow).gait.actuator_delay_s == 0.0
    given = run_inputs("horizontal-paper", frequency=1.0, design=slow, overrides={"actuator_delay_s": 0.05})
    assert given.gait.actuator_delay_s == 0.05


def test_the_env_runs_the_design_it_is_given():
    import gymnasium as gym

    import bistable_robot  # noqa: F401  (registers the ids)

    design = calibrated_design().replace({"pads.release_time_s": 0.1, "bias_m": 4.5e-3})
    with gym.make("BistableRobot/HorizontalPaper-v0", design=design) as env:
        assert env.unwrapped.sim.design == design
    with gym.make("BistableRobot/HorizontalPaper-v0", release_time_s=0.1, timestep=2e-4) as env:
        sim = env.unwrapped.sim
        assert sim.design.pads.release_time_s == 0.1 and sim.model.opt.timestep == 2e-4
