"""The design optimiser: its checks against independent numbers, its studies' record (resume,
two workers, a foreign study refused, a trial past its time limit), its outputs (best.toml runs
with crawl --design, the Pareto front is the front) and Ctrl-C."""

import csv
import ctypes
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

import bistable_robot
from bistable_robot.cli import main
from bistable_robot.model.design import calibrated_design, load_design
from bistable_robot.model.scenes import run_inputs
from bistable_robot.physics import bidea, pad
from bistable_robot.physics.link_strain import largest_link_strain
from bistable_robot.sim.rollout import simulate
from bistable_robot.studies.design_checks import static_margins
from bistable_robot.studies.design_trial import TrialTimeout, time_limit
from bistable_robot.studies.optimize import optimize, run_worker

HP = "horizontal-paper"
FAST = {"cycles": 2, "trials": 4}  # 2 cycles: one summarised, about 0.3 s a trial


def _margins(scenario=HP, **overrides):
    inputs = run_inputs(scenario, frequency=1.0, overrides=overrides)
    return {m.name: m for m in static_margins(scenario, inputs)}, inputs


def test_the_checks_margins_are_the_physics_numbers():
    margins, inputs = _margins()
    design = inputs.design
    assert margins["kerf"].margin == pytest.approx(0.6e-3 - 0.2e-3, abs=1e-15)
    assert margins["breakdown"].margin == design.max_sector_voltage_v - 4000.0
    assert margins["switches"].margin == pytest.approx(4000.0 - bidea.snap_through_voltage(design.bidea()))
    strain = largest_link_strain(design.mechanism, axial_stretch=True).strain
    assert margins["yield"].margin == pytest.approx(0.024 - strain)
    paper = design.substrates.substrate("paper")
    hold = pad.tangential_capacity(2500.0, paper, design.pads_on("paper"))
    assert margins["anchor"].margin == pytest.approx(hold - bidea.max_output_force(design.bidea(), 4000.0)[0])
    assert all(m.met and m.reason == "" for m in margins.values())


def test_a_check_fails_with_its_reason():
    margins, _ = _margins(actuator_voltage_v=3000.0)  # below the snap-through (about 3.55 kV)
    assert not margins["switches"].met
    assert "snaps through at 35" in margins["switches"].reason
    margins, _ = _margins(**{"limits.petg_yield_strain": 0.005})  # the limits group counts here
    assert not margins["yield"].met and "exceeds 0.005" in margins["yield"].reason
    margins, inputs = _margins("vertical-acrylic-payload", **{"scene.payload_mass_kg": 0.06})
    weight = (inputs.design.bodies.robot_mass_kg + 0.06) * 9.80665
    assert not margins["anchor"].met
    assert margins["anchor"].margin < -(weight - 0.49)  # 0.6 N hung on a pad holding about 0.49 N


def test_time_limit_stops_a_busy_trial():
    started = time.perf_counter()
    with pytest.raises(TrialTimeout, match=r"timed out after 0\.05 s"), time_limit(0.05):
        while True:
            pass
    assert time.perf_counter() - started < 1.0


def _busy_for(seconds: float) -> None:
    started = time.perf_counter()
    while time.perf_counter() - started < seconds:
        pass


def test_time_limit_holds_where_a_callback_from_c_swallows_it(capfd):
    """ctypes (as MuJoCo's callbacks may) swallows an exception raised in a callback and returns:
    the timer fires again, and a body that ends past the limit raises all the same; the
    swallowed expiries print nothing."""
    callback = ctypes.CFUNCTYPE(None)(lambda: _busy_for(0.3))
    with pytest.raises(TrialTimeout), time_limit(0.05):
        callback()  # the first expiry lands in here and is swallowed
        while True:
            pass
    with pytest.raises(TrialTimeout), time_limit(0.05):
        callback()
    _busy_for(0.2)  # no timer left behind
    assert "TrialTimeout" not in capfd.readouterr().err


def _params(result, names):
    return [tuple(r[n] for n in names) for r in sorted(result.rows, key=lambda r: r["number"])]


def test_the_same_seed_gives_the_same_trials_and_a_rerun_continues(tmp_path):
    vary = {"frequency_hz": (0.5, 1.5), "pad_voltage_v": (2000.0, 2500.0)}
    first = optimize(HP, vary=vary, output=tmp_path / "a", seed=3, report=False, **FAST)
    again = optimize(HP, vary=vary, output=tmp_path / "b", seed=3, report=False, **FAST)
    assert _params(first, vary) == _params(again, vary)
    assert first.total == 4 and first.ran == 4 and not first.failed
    more = optimize(HP, vary=vary, output=tmp_path / "a", seed=3, cycles=2, trials=6, report=False)
    assert (more.ran, more.total) == (2, 6)
    assert _params(more, vary)[:4] == _params(first, vary)  # the finished ones are kept
    assert len({r["run_key"] for r in more.rows}) == 6
    with pytest.raises(ValueError, match="made by other inputs or other code"):
        optimize(HP, vary=vary, output=tmp_path / "a", fixed={"phase_split": 0.45}, study=more.study, **FAST)


def test_a_run_that_does_not_snap_is_infeasible_unless_that_check_is_left_out(tmp_path):
    """At 2 Hz the calibrated shuttle walks on the half-stroke (it does not snap through)."""
    vary = {"frequency_hz": (1.9, 2.0)}
    strict = optimize(HP, vary=vary, output=tmp_path / "a", report=False, cycles=2, trials=2)
    assert all(not r["feasible"] and r["reason"].startswith("snaps: ") for r in strict.rows)
    loose = optimize(
        HP, vary=vary, output=tmp_path / "b", report=False, cycles=2, trials=2, skip_checks="snaps"
    )
    assert all(r["feasible"] and r["reason"] == "" and r["switched"] is False for r in loose.rows)
    assert loose.best is not None and strict.best is None


def test_a_study_of_other_code_is_refused(tmp_path, monkeypatch):
    vary = {"frequency_hz": (0.5, 1.5)}
    made = optimize(HP, vary=vary, output=tmp_path, report=False, cycles=2, trials=1)
    monkeypatch.setattr("bistable_robot.util.provenance.package_digest", lambda: "0" * 64)
    with pytest.raises(ValueError, match=rf"--study '{made.study}' in this storage was made by other inputs"):
        optimize(HP, vary=vary, output=tmp_path, report=False, cycles=2, trials=2)


def test_a_robust_trial_takes_the_worst_over_the_cuts_tolerance(tmp_path):
    """Three widths, 0.55, 0.6 and 0.65 mm (+-0.05 mm of the calibrated 0.6): each speed is a run
    of its own (simulate at that width), and the objective is the worst."""
    vary = {"frequency_hz": (0.8, 1.2)}
    result = optimize(HP, vary=vary, output=tmp_path, report=False, cycles=2, trials=2, robust="worst")
    for row in result.rows:
        speeds = [float(v) for v in row["speeds_mm_s"].split()]
        assert len(speeds) == 3 and row["objective_speed"] == min(speeds)
    row = result.rows[0]
    inputs = run_inputs(HP, frequency=row["frequency_hz"], overrides={"mechanism.link_width_m": 0.55e-3,
                                                                      "callback": "compiled"})  # fmt: skip
    alone = simulate(HP, frequency=row["frequency_hz"], cycles=2, inputs=inputs).summary["speed_mm_s"]
    assert float(row["speeds_mm_s"].split()[0]) == pytest.approx(alone, rel=1e-12)


def test_best_is_feasible_and_best_toml_runs_with_crawl_design(tmp_path, capsys):
    vary = {"actuator_voltage_v": (2500.0, 4500.0)}  # below about 3.55 kV the Bi-DEA does not switch
    result = bistable_robot.optimize(HP, vary=vary, output=tmp_path, seed=0, cycles=2, trials=8)
    assert result.paths["video"] == tmp_path / "best.mp4" and result.paths["video"].stat().st_size > 10_000
    infeasible = [r for r in result.rows if not r["feasible"]]
    assert infeasible and all("switches:" in r["reason"] or "snaps:" in r["reason"] for r in infeasible)
    assert any("switches:" in r["reason"] for r in infeasible)
    assert result.best["feasible"]
    assert result.best["objective_speed"] == max(r["objective_speed"] for r in result.rows if r["feasible"])
    rows = list(csv.DictReader((tmp_path / "trials.csv").open()))
    assert len(rows) == 8 and {r["state"] for r in rows} == {"COMPLETE"}
    assert load_design(tmp_path / "best.toml") == calibrated_design()  # a gait field only: the same design
    command = (tmp_path / "best.toml").read_text().splitlines()[2].removeprefix("#   bistable-robot ").split()
    command[command.index("--design") + 1] = str(tmp_path / "best.toml")
    assert main([*command, "--cycles", "2"]) == 0
    assert f"{result.best['objective_speed']:.3g}"[:3] in capsys.readouterr().out
    report = (tmp_path / "report.md").read_text()
    assert "margin switches" in report and "speed at link width -0.05 / 0 / +0.05 mm" in report


def test_two_objectives_give_the_front(tmp_path):
    vary = {"actuator_voltage_v": (3600.0, 4500.0), "frequency_hz": (0.6, 1.4)}
    result = optimize(HP, vary=vary, output=tmp_path, objectives="speed,actuator_voltage", cycles=2, trials=6)
    feasible = [r for r in result.rows if r["feasible"]]

    def dominates(a, b):
        better = a["objective_speed"] >= b["objective_speed"] and a["objective_actuator_voltage"] <= b[
            "objective_actuator_voltage"]  # fmt: skip
        return better and a != b

    front = [r for r in feasible if not any(dominates(o, r) for o in feasible)]
    assert sorted(r["number"] for r in front) == sorted(r["number"] for r in result.front)
    assert (tmp_path / "pareto.png").stat().st_size > 0


def test_two_workers_on_one_storage_give_the_union(tmp_path):
    vary = {"frequency_hz": (0.5, 1.5)}
    result = optimize(HP, vary=vary, output=tmp_path, workers=2, cycles=2, trials=5, report=False)
    numbers = sorted(r["number"] for r in result.rows)
    assert numbers == [0, 1, 2, 3, 4] and result.total == 5
    assert all(r["state"] == "COMPLETE" and r["run_key"] for r in result.rows)


def test_a_worker_stops_once_the_study_holds_its_trials(tmp_path):
    """What lets several machines share one count: a worker given 10 trials on a study that
    another has brought to 2 of 3 runs one and stops."""
    first = optimize(HP, vary={"frequency_hz": (0.5, 1.5)}, output=tmp_path, report=False, cycles=2, trials=2)
    run_worker(first.spec, first.storage, first.study, "tpe", 5, 10, 3)
    again = optimize(HP, vary={"frequency_hz": (0.5, 1.5)}, output=tmp_path, report=False, cycles=2, trials=3)
    assert (again.total, again.ran) == (3, 0)


def test_a_trial_past_its_time_limit_fails_and_the_study_goes_on(tmp_path):
    result = optimize(HP, vary={"frequency_hz": (0.5, 1.5)}, output=tmp_path, trial_timeout_s=0.01, **FAST)
    assert result.paths["report"].exists() and "best" not in result.paths
    assert result.failed == 4 and result.best is None
    assert all(r["state"] == "FAIL" and r["failure"] == "timed out after 0.01 s" for r in result.rows)
    assert "No trial is feasible" in (tmp_path / "report.md").read_text()


def _finished(db) -> int:
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(db, timeout=5) as connection:
            return connection.execute("select count(*) from trials where state = 'COMPLETE'").fetchone()[0]
    except sqlite3.OperationalError:  # not made yet
        return 0


def test_ctrl_c_keeps_the_finished_trials_and_a_rerun_continues(tmp_path):
    argv = [sys.executable, "-m", "bistable_robot.cli", "optimize", "--scenario", HP, "--vary",
            "frequency_hz=0.5:1.5", "--cycles", "2", "--no-video", "-o", str(tmp_path)]  # fmt: skip
    process = subprocess.Popen([*argv, "--trials", "200"], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while _finished(tmp_path / "study.db") < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130
    assert err.strip() == "interrupted; rerun the same command to continue the study"
    kept = _finished(tmp_path / "study.db")
    assert 2 <= kept < 200
    done = subprocess.run([*argv, "--trials", str(kept + 2)], capture_output=True, text=True, env=os.environ)
    assert done.returncode == 0, done.stderr
    assert f"{kept + 2} trials (2 run now)" in done.stdout
