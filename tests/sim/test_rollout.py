"""A run's inputs built once: ``simulate`` takes a caller's checked RunInputs as they are and
gives the run the same overrides would give; inputs with anything beside them are refused."""

import pytest

from bistable_robot.model.scenes import run_inputs
from bistable_robot.sim.rollout import simulate

OVERRIDES = {"bias_m": 4.5e-3, "timestep": 2e-4, "phase_split": 0.6}


def test_checked_inputs_run_as_the_overrides_would():
    inputs = run_inputs("horizontal-paper", frequency=2.0, overrides=OVERRIDES)
    given = simulate("horizontal-paper", frequency=2.0, cycles=2, inputs=inputs).summary
    direct = simulate("horizontal-paper", frequency=2.0, cycles=2, **OVERRIDES).summary
    assert given == direct  # bit for bit, the overrides recorded as given included
    assert given["overrides"] == OVERRIDES and given["timestep"] == 2e-4


@pytest.mark.parametrize(
    "extra, message",
    [
        ({"bias_m": 4e-3}, "give no design, settings or overrides too"),
        ({"frequency": 1.0}, r"checked for another run than frequency=1.0 Hz"),
    ],
)
def test_inputs_with_anything_beside_them_are_refused(extra, message):
    inputs = run_inputs("horizontal-paper", frequency=2.0)
    kwargs = {"frequency": 2.0, "cycles": 2, "inputs": inputs} | extra
    with pytest.raises(ValueError, match=message):
        simulate("horizontal-paper", **kwargs)


def test_bench_inputs_are_not_a_gait_run():
    inputs = run_inputs("horizontal-paper", gait=False)
    with pytest.raises(ValueError, match="with a gait"):
        simulate("horizontal-paper", frequency=2.0, inputs=inputs)
