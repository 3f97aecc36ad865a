"""The optimiser finds what a dense sweep finds: within 2 % of the sweep's best speed in at most
30 trials on one field, within 5 % in at most 60 on two. The sweep's best is over the grid
points that pass the optimiser's own checks (:func:`static_margins`, and a snap in every
summarised cycle), so both answer one question."""

import numpy as np
import pytest

from bistable_robot.model.scenes import run_inputs
from bistable_robot.studies.design_checks import static_margins
from bistable_robot.studies.optimize import optimize
from bistable_robot.studies.sweep import sweep
from bistable_robot.studies.sweep_store import is_failed

pytestmark = [
    pytest.mark.slow,
    pytest.mark.filterwarnings("ignore::bistable_robot.util.errors.NoSwitchWarning"),
]
HP = "horizontal-paper"
CYCLES = 2  # one summarised cycle: the same objective for the sweep and the optimiser, at half the cost


def _sweep_best(tmp_path, frequencies, params) -> float:
    result = sweep(
        HP, frequencies, params, output=tmp_path / "sweep.csv", workers=2, progress=False, plot=False
    )
    best = -np.inf
    for row in result.rows:
        if is_failed(row):  # fell or diverged: the optimiser's "runs" check fails it too
            continue
        overrides = {name: row[name] for name in params}
        inputs = run_inputs(HP, frequency=row["frequency_hz"], overrides=overrides)
        if row["switched"] and all(m.met for m in static_margins(HP, inputs)):  # and "snaps"
            best = max(best, row["speed_mm_s"])
    return best


def _optimised(tmp_path, vary, trials) -> float:
    result = optimize(
        HP, vary=vary, output=tmp_path / "study", trials=trials, seed=0, cycles=CYCLES, report=False
    )
    assert result.total == trials and result.best is not None
    return result.best["objective_speed"]


def test_one_field_the_gait_frequency(tmp_path):
    swept = _sweep_best(tmp_path, np.round(np.arange(0.2, 2.0001, 0.05), 2).tolist(), {})
    found = _optimised(tmp_path, {"frequency_hz": (0.2, 2.0)}, 30)
    print(f"optimiser {found:.4f} mm/s, sweep {swept:.4f} mm/s")  # pytest -s: the numbers
    assert found >= 0.98 * swept, (found, swept)


def test_one_field_the_pads_release_time_at_1_hz(tmp_path):
    times = np.round(np.arange(0.02, 0.4001, 0.01), 3).tolist()
    swept = _sweep_best(tmp_path, [1.0], {"pads.release_time_s": times})
    found = _optimised(tmp_path, {"pads.release_time_s": (0.02, 0.4)}, 30)
    print(f"optimiser {found:.4f} mm/s, sweep {swept:.4f} mm/s")  # pytest -s: the numbers
    assert found >= 0.98 * swept, (found, swept)


def test_two_fields_link_width_and_frequency(tmp_path):
    widths = np.round(np.arange(0.45e-3, 0.7501e-3, 0.05e-3), 6).tolist()
    frequencies = np.round(np.arange(0.3, 1.8001, 0.1), 2).tolist()
    swept = _sweep_best(tmp_path, frequencies, {"mechanism.link_width_m": widths})
    found = _optimised(
        tmp_path, {"frequency_hz": (0.3, 1.8), "mechanism.link_width_m": (0.45e-3, 0.75e-3)}, 60
    )
    print(f"optimiser {found:.4f} mm/s, sweep {swept:.4f} mm/s")
    assert found >= 0.95 * swept, (found, swept)
