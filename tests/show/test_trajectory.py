"""The time series of a gait run (rollout.Run) and its file (trajectory.py, crawl --trajectory, plot).

Checked against independent results: the velocities against the positions through the
integrator's own update (MuJoCo's Euler-type schemes advance q by dt times the new velocity,
so every-step samples must satisfy it to rounding), the forces against the shuttle actuator
force MuJoCo applied (``actuator_force``, the callback's return, recomputed by ``mj_forward``
on a copy of the same state), the commands against the gait. 2 Hz and 2 cycles keep it fast.
"""

import copy
import json

import mujoco
import numpy as np
import pytest
from PIL import Image

from bistable_robot import cli
from bistable_robot.model.scenes import run_inputs
from bistable_robot.show import trajectory
from bistable_robot.sim import rollout, simulator
from bistable_robot.util.errors import SimulationError

SCENARIO, FREQUENCY_HZ, CYCLES = "horizontal-paper", 2.0, 2
DT_S = 1e-4
"""The scene's timestep (s): the every-step run samples at it."""

EXPECTED_COLUMNS = (
    "time_s",
    "frame_x_m",
    "frame_vx_m_s",
    "shuttle_u_m",
    "shuttle_du_m_s",
    "pad_front_level",
    "pad_middle_level",
    "pad_rear_level",
    "sector_i_commanded_v",
    "sector_ii_commanded_v",
    "pad_front_commanded_v",
    "pad_middle_commanded_v",
    "pad_rear_commanded_v",
    "sector_i_actual_v",
    "sector_ii_actual_v",
    "pad_front_actual_v",
    "pad_middle_actual_v",
    "pad_rear_actual_v",
    "mechanism_force_n",
    "membrane_force_n",
)

SUFFIX_OF_UNIT = {"s": "_s", "m": "_m", "m/s": "_m_s", "V": "_v", "N": "_n", "1": "_level"}


@pytest.fixture(scope="module")
def every_step():
    """A run sampled at every physics step."""
    return rollout.simulate(SCENARIO, frequency=FREQUENCY_HZ, cycles=CYCLES, sample_every_s=DT_S)


@pytest.fixture(scope="module")
def default_run():
    """The same run at the default 1 ms sampling."""
    return rollout.simulate(SCENARIO, frequency=FREQUENCY_HZ, cycles=CYCLES)


def test_columns_carry_their_si_unit_in_the_name():
    assert trajectory.NAMES == EXPECTED_COLUMNS
    for name, unit, meaning in trajectory.COLUMNS:
        assert name.endswith(SUFFIX_OF_UNIT[unit]), (name, unit)
        assert meaning


def test_sampling_does_not_change_the_run(every_step, default_run):
    # Recording more (every step instead of every 1 ms) reads the state, never writes it.
    assert every_step.summary == default_run.summary
    # Sample j of the 1 ms series is step 10 j + 1, every-step sample 10 j (cycles of 5000 steps).
    np.testing.assert_array_equal(every_step.frame_x_m[::10], default_run.frame_x_m)
    np.testing.assert_array_equal(every_step.membrane_force_n[::10], default_run.membrane_force_n)
    assert len(default_run.time_s) == CYCLES / FREQUENCY_HZ / 1e-3
    assert np.all(np.isfinite(trajectory.columns(default_run)["membrane_force_n"]))


def test_velocities_are_the_integrators_step_of_the_positions(every_step):
    # q(t + dt) = q(t) + dt * v(t + dt), exactly up to rounding of q (|q| < 5 mm: 1e-18 m).
    for position, velocity in (
        (every_step.frame_x_m, every_step.frame_vx_m_s),
        (every_step.shuttle_u_m, every_step.shuttle_du_m_s),
    ):
        step = np.diff(position)
        assert np.max(np.abs(step)) > 1e-6  # it moved: the check is not 0 = 0
        np.testing.assert_allclose(step, DT_S * velocity[1:], rtol=0, atol=1e-15)


def test_forces_and_commands_match_mujoco_and_the_gait(every_step):
    """Replay the run's steps: at each sample the recorded ``membrane - mechanism`` is the force
    MuJoCo's shuttle actuator applies in that state, and the commands are the gait's."""
    gait = run_inputs(SCENARIO, frequency=FREQUENCY_HZ).gait
    checked = 0
    with simulator.Simulator(SCENARIO) as sim:
        shuttle = sim.model.actuator("shuttle").id
        for k in range(6000):  # 0.6 s: both gait phases and the first snap
            before = sim.data.time
            voltages = gait(before, sim)
            sim.step(voltages)
            assert sim.data.time == every_step.time_s[k]
            np.testing.assert_array_equal(every_step.sector_commands_v[k], voltages[:2])
            outer, middle = voltages[2], voltages[3]
            np.testing.assert_array_equal(every_step.pad_commands_v[k], (outer, middle, outer))
            if k % 50:
                continue
            probe = copy.copy(sim.data)  # mj_forward on a copy: the run's data stays untouched
            mujoco.mj_forward(sim.model, probe)
            applied = probe.actuator_force[shuttle]
            recorded = every_step.membrane_force_n[k] - every_step.mechanism_force_n[k]
            assert recorded == pytest.approx(applied, rel=1e-12, abs=1e-15)
            checked += 1
    assert checked == 120
    # The forces are not trivially zero, and the membrane pulls both ways over a cycle.
    assert np.ptp(every_step.membrane_force_n) > 0.1 and np.ptp(every_step.mechanism_force_n) > 0.05
    # The outer pads share one supply; the voltages reached stay in the drive's range.
    np.testing.assert_array_equal(every_step.pad_voltages_v[:, 0], every_step.pad_voltages_v[:, 2])
    assert np.all((every_step.sector_voltages_v >= 0) & (every_step.sector_voltages_v <= 4000.0))


def test_forces_without_membrane_are_the_links_alone():
    with simulator.Simulator(SCENARIO, membrane=False) as sim:
        sim.data.qpos[sim.model.jnt_qposadr[sim.model.joint("shuttle_slide").id]] = 1e-3
        probe = copy.copy(sim.data)
        mujoco.mj_forward(sim.model, probe)
        membrane, links = sim.shuttle_forces_n()
        assert membrane == 0.0 and links != 0.0
        assert -links == pytest.approx(probe.actuator_force[sim.model.actuator("shuttle").id], rel=1e-12)


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_file_holds_the_run_bit_for_bit(default_run, tmp_path, suffix):
    path = trajectory.write_trajectory(default_run, tmp_path / f"run{suffix}")
    data, metadata = trajectory.read_trajectory(path)
    assert tuple(data) == EXPECTED_COLUMNS if suffix == ".csv" else set(data) == set(EXPECTED_COLUMNS)
    np.testing.assert_array_equal(data["time_s"], default_run.time_s)
    np.testing.assert_array_equal(data["frame_x_m"], default_run.frame_x_m)
    np.testing.assert_array_equal(data["frame_vx_m_s"], default_run.frame_vx_m_s)
    np.testing.assert_array_equal(data["shuttle_u_m"], default_run.shuttle_u_m)
    np.testing.assert_array_equal(data["pad_middle_level"], default_run.pad_levels[:, 1])
    np.testing.assert_array_equal(data["sector_ii_actual_v"], default_run.sector_voltages_v[:, 1])
    np.testing.assert_array_equal(data["pad_rear_commanded_v"], default_run.pad_commands_v[:, 2])
    np.testing.assert_array_equal(data["membrane_force_n"], default_run.membrane_force_n)
    np.testing.assert_array_equal(data["mechanism_force_n"], default_run.mechanism_force_n)
    if suffix == ".csv":
        assert path.read_text().splitlines()[0] == ",".join(EXPECTED_COLUMNS)
    else:
        assert metadata["partial"] is False
        assert metadata["summary"]["speed_mm_s"] == default_run.summary["speed_mm_s"]
        assert {c["name"]: c["unit"] for c in metadata["columns"]}["frame_vx_m_s"] == "m/s"


def test_plot_draws_a_png_of_the_stated_size(default_run, tmp_path, capsys):
    source = trajectory.write_trajectory(default_run, tmp_path / "run.npz")
    assert cli.main(["plot", str(source)]) == 0
    beside = tmp_path / "run.png"
    assert capsys.readouterr().out.strip() == f"wrote {beside}"
    width, height = (round(v * trajectory.FIGURE_DPI) for v in trajectory.FIGURE_SIZE_IN)
    assert Image.open(beside).size == (width, height) == (800, 1100)
    csv_source = trajectory.write_trajectory(default_run, tmp_path / "run.csv")
    assert cli.main(["plot", str(csv_source), "-o", str(tmp_path / "other.png")]) == 0
    assert Image.open(tmp_path / "other.png").size == (800, 1100)


def test_plot_titles_the_run_and_tells_coinciding_traces_apart(default_run, tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    drawn = {}
    save = Figure.savefig

    def spy(figure, *args, **kwargs):
        drawn["title"] = figure.get_suptitle()
        drawn["styles"] = {line.get_label(): line.get_linestyle() for line in figure.axes[2].lines}
        return save(figure, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", spy)
    trajectory.plot_trajectory(trajectory.write_trajectory(default_run, tmp_path / "run.npz"))
    digest = default_run.summary["design_sha256"]
    assert drawn["title"] == f"{SCENARIO}, {FREQUENCY_HZ:g} Hz gait, design {digest[:8]}"
    assert "run.npz" not in drawn["title"]
    # The front and rear pads share one supply, so their levels coincide: styles differ too.
    styles = drawn["styles"]
    assert len({styles["front"], styles["middle"], styles["rear"]}) == 3
    trajectory.plot_trajectory(trajectory.write_trajectory(default_run, tmp_path / "run.csv"))
    assert drawn["title"] == "run.csv"  # a CSV records no run: its name is all there is


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["missing.csv"], "'missing.csv' does not exist"),
        (["not_a_trajectory.csv"], "'not_a_trajectory.csv' is a CSV with the columns a, b: neither"),
        (["not_a_trajectory.csv", "-o", "x.jpg"], "ending in .png"),
        (["picture.png"], "'picture.png' is a .png file"),
        (["binary.csv"], "'binary.csv' is named .csv but is not text"),
        (["words.csv"], "'words.csv' is not a CSV of numbers"),
        (["broken.npz"], "'broken.npz' is not an NPZ archive"),
    ],
)
def test_plot_bad_input_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys, args, needle):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "not_a_trajectory.csv").write_text("a,b\n1,2\n")
    (tmp_path / "picture.png").write_bytes(b"\x89PNG")
    (tmp_path / "binary.csv").write_bytes(bytes(range(128, 256)))
    (tmp_path / "words.csv").write_text("time_s,frame_x_m\n0,horizontal-paper\n")
    (tmp_path / "broken.npz").write_text("not a zip archive")
    assert cli.main(["plot", *args]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and needle in err
    if args[-1] != "x.jpg":  # each says what plot takes
        assert "crawl --trajectory" in err


def test_crawl_refuses_a_wrong_ending_before_simulating(monkeypatch, capsys):
    def no_run(*args, **kwargs):
        raise AssertionError("simulated despite the bad --trajectory")

    monkeypatch.setattr(rollout, "simulate", no_run)
    argv = ["crawl", "--scenario", SCENARIO, "--frequency", "2", "--trajectory", "run.txt"]
    assert cli.main(argv) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--trajectory 'run.txt'" in err and ".csv or .npz" in err


def test_crawl_json_keeps_stdout_json_and_writes_the_file(tmp_path, capsys):
    path = tmp_path / "run.csv"
    argv = ["crawl", "--scenario", SCENARIO, "--frequency", "2", "--cycles", "2", "--fast", "--json"]
    assert cli.main([*argv, "--trajectory", str(path), "--no-progress"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)  # stdout is the JSON alone
    assert summary["overrides"] == {"fidelity": "axis"}
    assert f"trajectory {path}: 1000 samples" in captured.err
    data, _ = trajectory.read_trajectory(path)
    assert len(data["time_s"]) == 1000 and data["time_s"][-1] == pytest.approx(1.0, abs=1e-3)


def test_a_fall_writes_the_samples_to_the_fall_and_exits_3(tmp_path, capsys):
    # No pad voltage on the wall: the climber slides off within about 45 ms.
    path = tmp_path / "fall.npz"
    argv = ["crawl", "--scenario", "vertical-acrylic", "--frequency", "2", "--cycles", "2"]
    assert cli.main([*argv, "--set", "pad_voltage_v=0", "--trajectory", str(path)]) == cli.EXIT_FAILED
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "fell" in err and "(ends at the fall)" in err
    data, metadata = trajectory.read_trajectory(path)
    assert metadata["summary"]["fell"] is True
    assert 0 < data["time_s"][-1] <= metadata["summary"]["fell_at_s"] < 0.1


def test_a_divergence_writes_a_partial_file_and_exits_3(tmp_path, capsys):
    # 2 ms explicit Euler: the snapping shuttle leaves the links' range within a few steps.
    with pytest.raises(SimulationError) as failure:
        rollout.simulate(SCENARIO, frequency=2.0, cycles=2, timestep=2e-3, integrator="euler")
    partial = failure.value.partial_run
    assert partial.summary["partial"] is True and partial.summary["error"] == str(failure.value)
    assert 0 < len(partial.time_s) == len(partial.membrane_force_n)
    path = tmp_path / "diverged.npz"
    argv = ["crawl", "--scenario", SCENARIO, "--frequency", "2", "--cycles", "2", "--timestep", "2e-3"]
    assert cli.main([*argv, "--integrator", "euler", "--trajectory", str(path)]) == cli.EXIT_FAILED
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("error: t=") and "(partial: up to the failure)" in err
    data, metadata = trajectory.read_trajectory(path)
    assert metadata["partial"] is True
    np.testing.assert_array_equal(data["time_s"], partial.time_s)
