"""The bad-input battery: every public entry point answers bad input with a ValueError that
names the parameter, the value and what is allowed; the CLI prints that one line, exit 2."""

import re
from pathlib import Path

import numpy as np
import pytest

from bistable_robot.cli import main
from bistable_robot.model.scenes import run_inputs
from bistable_robot.physics.dea import DEAGeometry
from bistable_robot.physics.elastomer import Elastomer
from bistable_robot.physics.gait import Gait
from bistable_robot.physics.mechanism import MechanismParams, mechanism_force
from bistable_robot.physics.mechanism_lookup import MechanismLookup
from bistable_robot.physics.pad import PadParams
from bistable_robot.sim import mjcb
from bistable_robot.sim.rollout import simulate
from bistable_robot.sim.simulator import Simulator

NAN, INF = float("nan"), float("inf")
HP = "horizontal-paper"

API_CASES = [
    # (id, call, words the message must contain)
    ("mechanism bias nan", lambda: MechanismParams(bias_m=NAN), ["bias_m", "nan"]),
    ("mechanism bias negative", lambda: MechanismParams(bias_m=-1e-3), ["bias_m", "-0.001", "allowed"]),
    ("mechanism zero link width", lambda: MechanismParams(bias_m=4e-3, link_width_m=0.0), ["link_width_m"]),
    ("mechanism force beyond 2h", lambda: mechanism_force(0.01, bias=4e-3), ["displacement", "allowed"]),
    ("lookup outside its range", lambda: MechanismLookup.build(MechanismParams(bias_m=4e-3)).force(1.0),
     ["displacement", "allowed"]),
    ("pad diameter inf", lambda: PadParams(diameter_m=INF), ["diameter_m", "inf"]),
    ("pad release time zero", lambda: PadParams(release_time_s=0.0), ["release_time_s", "allowed"]),
    ("elastomer negative modulus", lambda: Elastomer(shear_modulus_a_pa=-1.0), ["shear_modulus_a_pa"]),
    ("geometry nan width", lambda: DEAGeometry(electrode_width_m=NAN), ["electrode_width_m"]),
    ("gait zero frequency", lambda: Gait(frequency_hz=0.0), ["frequency_hz", "allowed"]),
    ("gait voltage negative", lambda: Gait(frequency_hz=1.0, actuator_voltage_v=-1.0),
     ["actuator_voltage_v", "-1", ">= 0"]),
    ("gait voltage beyond the drive", lambda: run_inputs("horizontal-paper", frequency=1.0,
                                                         overrides={"actuator_voltage_v": 12e3}),
     ["actuator_voltage_v", "12000", "max_sector_voltage_v, 10000 V", "drive.max_output_voltage_v"]),
    ("gait pad voltage beyond breakdown", lambda: Gait(frequency_hz=1.0, pad_voltage_v=6000.0),
     ["pad_voltage_v", "allowed"]),
    ("gait delay longer than a step", lambda: Gait(frequency_hz=4.0, actuator_delay_s=0.2),
     ["actuator_delay_s", "frequency_hz"]),
    ("model file missing", lambda: mjcb.load_model("/nonexistent/robot.xml"), ["path", "does not exist"]),
    ("simulator unknown scenario", lambda: Simulator("horizontal-papr"),
     ["scenario", "did you mean 'horizontal-paper'"]),
    ("simulator zero bias", lambda: Simulator(HP, bias_m=0.0), ["bias_m", "allowed"]),
    ("simulator nan timestep", lambda: Simulator(HP, timestep=NAN), ["timestep", "allowed"]),
    ("simulator unknown integrator", lambda: Simulator(HP, integrator="leapfrog"),
     ["integrator", "allowed"]),
    ("simulator negative engage time", lambda: Simulator(HP, engage_time_s=-1.0),
     ["engage_time_s"]),
    ("simulator lookup too coarse", lambda: Simulator(HP, lookup_points=3), ["lookup_points"]),
    ("simulator unknown lookup interpolation", lambda: Simulator(HP, lookup_interpolation="quintic"),
     ["interpolation", "allowed"]),
    ("simulator unknown cone", lambda: Simulator(HP, cone="round"), ["cone", "allowed"]),
    ("simulator impratio below 1", lambda: Simulator(HP, impratio=0.5), ["impratio"]),
    ("simulator negative noslip", lambda: Simulator(HP, noslip_iterations=-1),
     ["noslip_iterations"]),
    ("simulator unknown fidelity", lambda: Simulator(HP, fidelity="2d"), ["fidelity", "allowed"]),
    ("simulate nan frequency", lambda: simulate(HP, frequency=NAN), ["frequency_hz", "nan"]),
    ("simulate frequency the timestep cannot resolve", lambda: simulate(HP, frequency=150.0,
     actuator_delay_s=0.0), ["frequency", "100 steps"]),
    ("simulate fractional cycles", lambda: simulate(HP, frequency=1.0, cycles=2.5), ["cycles"]),
    ("simulate unknown override", lambda: simulate(HP, frequency=1.0, bias=4e-3),
     ["override", "did you mean 'bias_m'"]),
    ("simulate a bench", lambda: simulate("bench-actuator", frequency=1.0), ["scenario", "allowed"]),
    ("simulate negative sampling", lambda: simulate(HP, frequency=1.0, sample_every_s=-1.0),
     ["sample_every_s"]),
    ("simulate pad voltage beyond breakdown", lambda: simulate(HP, frequency=1.0,
     pad_voltage_v=6000.0), ["pad_voltage_v", "allowed"]),
]  # fmt: skip


@pytest.mark.parametrize(("call", "words"), [c[1:] for c in API_CASES], ids=[c[0] for c in API_CASES])
def test_api_bad_input_names_parameter_value_and_range(call, words):
    with pytest.raises(ValueError) as error:
        call()
    for word in words:
        assert word in str(error.value)


def test_model_that_does_not_parse_names_the_file(tmp_path):
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(ValueError, match=r"broken\.xml"):
        mjcb.load_model(broken)


def test_env_constructor_and_step_check_their_inputs():
    import gymnasium as gym

    with pytest.raises(ValueError, match="bias_m"):
        gym.make("BistableRobot/HorizontalPaper-v0", bias_m=-1.0)
    with gym.make("BistableRobot/HorizontalPaper-v0") as env:
        env.reset(seed=0)
        for bad in (np.array([0.0, 1.0, np.nan, 0.0]), np.zeros(3)):
            with pytest.raises(ValueError, match="action"):
                env.step(bad)


CLI_CASES = [
    ["crawl", "--scenario", HP, "--frequency", "nan"],
    ["crawl", "--scenario", HP, "--frequency", "1", "--bias", "-4"],
    ["crawl", "--scenario", "nowhere", "--frequency", "1"],
    ["crawl", "--scenario", HP, "--frequency", "1", "--set", "pad_voltage_v=9000"],
    ["crawl", "--scenario", HP, "--frequency", "1", "--timestep", "0"],
    ["mechanism", "--bias", "-1"],
    ["bidea", "--voltage", "abc"],
    ["render", "--scenario", HP, "--frequency", "1", "--seconds", "-2", "-o", "x.mp4"],
    ["render", "--scenario", HP, "--frequency", "1", "--seconds", "1", "-o", "x.avi"],
    ["sweep", "--scenario", HP, "--frequencies", "1,x", "-o", "s.csv"],
    [
        "sweep",
        "--scenario",
        HP,
        "--frequencies",
        "1",
        "--param",
        "bais_m=0.004",
        "-o",
        "s.csv",
    ],
    ["validate", "--ids", "speed_everything"],
    ["forces", "-o", "forces_is_a_file/out"],
    ["optimize", "--scenario", HP, "--vary", "frequency_hz=0.5:1", "-o", "forces_is_a_file/out"],
    ["optimize", "--scenario", HP, "--vary", "frequency_hz=0.5:1", "--vary", "frequency_hz=1:2", "-o", "out"],
    ["design", "--cut", "forces_is_a_file/robot.dxf"],
    ["no-such-command"],
    # Units: a bare number read in the flag's unit that is surely another's, a wrong unit, a
    # flag and --set naming one field, a misspelt name.
    ["bidea", "--voltage", "4000"],
    ["mechanism", "--bias", "0.004"],
    ["crawl", "--scenario", HP, "--frequency", "1", "--timestep", "1kV"],
    ["crawl", "--scenario", HP, "--frequency", "1", "--set", "link_width_m=4kV"],
    ["crawl", "--scenario", HP, "--frequency", "1", "--set", "link_widht_m=1"],
    ["crawl", "--scenario", HP, "--frequency", "1", "--bias", "4", "--set", "bias_m=4mm"],
    ["bidea", "--bias", "4", "--set", "bias_m=4mm"],
    ["mechanism", "--set", "timestep=1e-4"],
]


@pytest.mark.parametrize("argv", CLI_CASES, ids=[" ".join(a[:2]) + f" #{i}" for i, a in enumerate(CLI_CASES)])
def test_cli_bad_input_is_one_line_and_exit_2(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # nothing may be written by a refused command, but just in case
    (tmp_path / "forces_is_a_file").write_text("")  # an output folder that is a file
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse's own usage errors
        code = exit_.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err and "\n" not in err and "Traceback" not in err
    assert [p.name for p in Path(tmp_path).iterdir()] == ["forces_is_a_file"]


# Inputs people really type, each once a traceback, an unclear line or a wrong run with exit 0:
# (argv, a regex the one line must match).
CLI_MESSAGE_CASES = [
    (["crawl", "--scenario", HP, "--frequency", "0.5", "--bias", "0.004"],
     r"--bias: 0\.004 mm is far below any bi-stable bias .*a bare number is mm: did you mean 0\.004m \(4 mm\)\?$"),
    (["crawl", "--scenario", HP, "--frequency", "0.5", "--bias", "0.5"],
     r"bias_m=0\.0005 m: the mechanism is not bi-stable; with these links bias_m must be in \[0\.000\d+, 0\.021\) m"),
    (["crawl", "--scenario", HP, "--frequency", "0.5", "--bias", "1"],
     r"bias_m=0\.001 m: the mechanism never resists with 0\.5 N past its stable states .* bias_m must be in \[0\.001\d*, 0\.021\) m"),
    (["mechanism", "--bias", "0.004"], r"--bias: 0\.004 mm is far below any bi-stable bias"),
    (["bidea", "--voltage", "4000"], r"--voltage: 4000 kV is far above .*did you mean 4000V \(4 kV\)\?$"),
    (["crawl", "--scenario", HP, "--frequency", "0.5", "--set", "reverse=yes"],
     r"^error: reverse='yes' must be true or false$"),
    (["crawl", "--scenario", HP, "--frequency", "0.5", "--set", "reverse=2"],
     r"^error: reverse=2\.0 must be true or false$"),
    (["crawl", "--scenario", HP, "--frequency", "0.5", "--set", "impratio=true"],
     r"^error: impratio=True is a bool; a finite real number is required, in the allowed range \[1, inf\]$"),
    (["crawl", "--scenario", HP, "--frequency", "150"],
     r"^error: frequency=150\.0 Hz is too high for the timestep 0\.0001 s: .* frequency <= 100 Hz$"),
    (["crawl", "--scenario", HP, "--frequency", "0.5", "--cycles", "1000000000"],
     r"^error: cycles=1000000000 at 0\.5 Hz would keep 2e\+12 samples .* run fewer cycles or sample less often$"),
    (["crawl", "--scenario", HP, "--frequency", "0.5", "--timestep", "nan"],
     r"^error: timestep=nan is not finite; a finite real number is required, in the allowed range \(0, 0\.01\]$"),
    (["design", "--cut", "robot.pdf"], r"^error: --cut 'robot\.pdf' has the suffix '\.pdf'; allowed: \.dxf, \.svg$"),
    # The optimiser: every one before any trial runs, nothing written.
    (["optimize", "--scenario", HP, "--vary", "link_widht_m=0.4mm:0.8mm", "-o", "out"],
     r"^error: vary 'link_widht_m' is unknown \(did you mean 'link_width_m'\?\)"),
    (["optimize", "--scenario", HP, "--vary", "frequency_hz=2:1", "-o", "out"],
     r"^error: vary frequency_hz=2\.0:1\.0: LOW=2\.0 must be below HIGH=1\.0$"),
    (["optimize", "--scenario", HP, "--vary", "phase_split=0.1:1.5", "-o", "out"],
     r"^error: vary phase_split=0\.1:1\.5: at 1\.5: phase_split=1\.5 is outside the allowed range \(0, 1\)$"),
    (["optimize", "--scenario", HP, "--vary", "link_width_m=0.4:0.8", "-o", "out"],
     r"^error: vary link_width_m=0\.4:0\.8 looks like millimetres: .* write link_width_m=0\.4mm:0\.8mm"),
    (["optimize", "--scenario", HP, "--vary", "actuator_voltage_v=3kV:12kV", "-o", "out"],
     r"^error: vary actuator_voltage_v=3000\.0:12000\.0: at 12000\.0: .* above this design's max_sector_voltage_v"),
    (["optimize", "--scenario", HP, "--vary", "frequency_hz=0.5:1", "--objective", "sped", "-o", "out"],
     r"^error: objective='sped' is unknown \(did you mean 'speed'\?\)"),
    (["optimize", "--scenario", HP, "--vary", "frequency_hz=0.5:1", "--objective", "payload", "-o", "out"],
     r"^error: objective='payload' means nothing in scenario 'horizontal-paper'"),
    (["optimize", "--scenario", HP, "--vary", "frequency_hz=0.5:1", "--storage", "sqlite:////nonexistent/x.db",
      "-o", "out"], r"^error: --storage 'sqlite:////nonexistent/x\.db': optuna cannot open it"),
    (["optimize", "--scenario", HP, "--vary", "reverse=0:1", "-o", "out"], r"^error: vary reverse: .* not a number"),
    (["optimize", "--scenario", HP, "--vary", "branch_count=1.5:3", "-o", "out"],
     r"^error: vary branch_count=1\.5:3\.0: membrane\.branch_count is an integer; give integer bounds$"),
    (["optimize", "--scenario", HP, "--vary", "frequency_hz=0:2:log", "-o", "out"], r"a log range needs LOW > 0$"),
    (["optimize", "--scenario", HP, "--vary", "frequency_hz=0.5:1:lin", "-o", "out"], r"the third part may only be 'log'$"),
    (["optimize", "--scenario", HP, "--vary", "frequency_hz=0.5:1", "--sampler", "cmaes", "--objective",
      "speed,actuator_voltage", "-o", "out"], r"^error: sampler='cmaes' optimises one objective"),
    (["optimize", "--scenario", HP, "--vary", "frequency_hz=0.5:1", "--trials", "0", "-o", "out"],
     r"^error: trials=0 must be an integer >= 1$"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("argv", "pattern"), CLI_MESSAGE_CASES, ids=[" ".join(a[4:6] or a[:3]) for a, _ in CLI_MESSAGE_CASES]
)
def test_cli_typed_inputs_get_their_one_line(argv, pattern, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse's own usage errors
        code = exit_.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert re.search(pattern, err), err
    assert list(Path(tmp_path).iterdir()) == []  # nothing written


def _returns(value):
    return lambda time_s, sim: value


CONTROLLER_CASES = [
    ("None", _returns(None), r"controller returned None at t=0 s; it must return a Voltages or 4 finite numbers"),
    ("three numbers", _returns((0.0, 4000.0, 2500.0)), r"controller returned \(0\.0, 4000\.0, 2500\.0\) at t=0 s"),
    ("words", _returns("on"), r"controller returned 'on' at t=0 s"),
    ("nan", _returns((0.0, NAN, 0.0, 0.0)), r"controller returned \(0\.0, nan, 0\.0, 0\.0\) at t=0 s"),
    ("beyond the drive", _returns(np.array([0.0, 11000.0, 0.0, 0.0])),
     r"controller returned array\(\[    0\., 11000\.,     0\.,     0\.\]\) at t=0 s: sector_ii=11000\.0 V is outside the allowed range \[0, 10000\] V"),
    ("a bool", _returns((True, 0.0, 0.0, 0.0)), r"controller returned \(True, 0\.0, 0\.0, 0\.0\)"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("controller", "pattern"), [c[1:] for c in CONTROLLER_CASES], ids=[c[0] for c in CONTROLLER_CASES]
)
def test_a_controllers_bad_return_is_named(controller, pattern):
    with pytest.raises(ValueError) as error:
        simulate(HP, frequency=2.0, cycles=2, controller=controller)
    assert re.search(pattern, str(error.value)), str(error.value)
    assert "\n" not in str(error.value)


def test_a_controller_may_return_any_four_finite_numbers():
    """A numpy array or a list of four in-range numbers is a Voltages: the run is the gait's."""
    gait = Gait(frequency_hz=2.0)
    reference = simulate(HP, frequency=2.0, cycles=2).summary["speed_mm_s"]
    as_array = simulate(HP, frequency=2.0, cycles=2, controller=lambda t, s: np.array(gait(t)))
    as_list = simulate(HP, frequency=2.0, cycles=2, controller=lambda t, s: list(gait(t)))
    assert as_array.summary["speed_mm_s"] == reference == as_list.summary["speed_mm_s"]


def test_switches_are_never_read_from_numbers_or_words():
    for bad in ("yes", 2.0, 1, None):
        with pytest.raises(ValueError, match=rf"reverse={bad!r} must be true or false"):
            Gait(frequency_hz=1.0, reverse=bad)
    with pytest.raises(ValueError, match=r"membrane='no' must be true or false"):
        Simulator(HP, membrane="no")
    with pytest.raises(ValueError, match=r"links=0 must be true or false"):
        Simulator(HP, links=0)
    assert Gait(frequency_hz=1.0, reverse=np.bool_(True)).reverse is True
