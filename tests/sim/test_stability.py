"""Where the numerics fail, they raise: one stable and one failing setting per integrator.

The settings come from the stability map of ``scripts/accuracy_study.py`` (docs/accuracy.md):
every integrator runs the default gait at 0.25 ms and fails at 3 ms (all but rk4 already at
2 ms), where the snap overshoots the links' stop and leaves the lookup or a membrane network
reaches its locking. A failure must raise SimulationError naming the time,
the timestep and the integrator, never return numbers; the CLI prints it in one line, exit 3.
"""

import pytest

from bistable_robot.cli import main
from bistable_robot.model.scenes import INTEGRATORS
from bistable_robot.physics.gait import Voltages
from bistable_robot.sim.rollout import simulate
from bistable_robot.sim.simulator import Simulator
from bistable_robot.util.errors import SimulationError

STABLE_S, FAILING_S = 2.5e-4, 3e-3


@pytest.mark.parametrize("integrator", sorted(INTEGRATORS))
def test_stable_setting_returns_a_finite_crawl(integrator):
    run = simulate("horizontal-paper", frequency=1.0, cycles=2, timestep=STABLE_S, integrator=integrator)
    assert 0.0 < run.summary["stride_mm"] <= 1.1 * run.summary["shuttle_stroke_mm"] + 0.01
    assert run.summary["integrator"] == integrator


@pytest.mark.parametrize("integrator", sorted(INTEGRATORS))
def test_failing_setting_raises_naming_time_and_setting(integrator):
    with pytest.raises(SimulationError, match=r"t=[0-9.]+ s") as failure:
        simulate("horizontal-paper", frequency=0.5, cycles=2, timestep=FAILING_S, integrator=integrator)
    assert "timestep 0.003" in str(failure.value)


def test_failure_is_one_line_and_exit_3_in_the_cli(capsys):
    argv = ["crawl", "--scenario", "horizontal-paper", "--frequency", "0.5", "--cycles", "2"]
    assert main([*argv, "--timestep", str(FAILING_S), "--integrator", "rk4"]) == 3
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: t=") and "\n" not in err


def test_robot_at_rest_with_no_input_stays_at_rest():
    # Energy must not grow with no input: after settling, the shuttle and frame stay still.
    with Simulator("horizontal-paper") as sim:
        off = Voltages(0.0, 0.0, 0.0, 0.0)
        sim.step(off, 2000)  # 0.5 s
        x, u = sim.frame_x_m, sim.shuttle_u_m
        sim.step(off, 4000)  # 1 s more
        assert abs(sim.shuttle_u_m - u) < 1e-9 and abs(sim.frame_x_m - x) < 1e-9
        assert abs(sim.shuttle_du_m_s) < 1e-6 and abs(sim.frame_vx_m_s) < 1e-6
