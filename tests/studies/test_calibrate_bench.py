"""Calibration as a function of a bench table: the paper's table reproduces the stored fit, a drag
curve from an independent elastica gives back its links' E w^3, pad rows fit only the pads, and
bad bench files are one line, exit 2 and no file."""

import json
import math
import time

import numpy as np
import pytest
from elastica_reference import mechanism_reference_force

from bistable_robot import cli
from bistable_robot.model import calibration_record
from bistable_robot.model.design import RobotDesign, load_design
from bistable_robot.physics import dea, mechanism
from bistable_robot.studies import calibration
from bistable_robot.studies.bench import PAPER_BENCH, BenchRow, format_bench_csv, read_bench_csv
from bistable_robot.studies.calibration import calibrate

HEADER = "test,bias_m,voltage_v,displacement_m,force_n,substrate"
HEADER_TEXT = f"{HEADER} (and, for crawl_speed rows, frequency_hz,speed_m_s)"
"""How a message names the header: the six columns every file has, and the crawl rows' two."""


@pytest.mark.slow  # the crawl-speed fit runs about a dozen crawls
def test_paper_table_reproduces_the_stored_calibration():
    """Also the guard of the stored file against code changes that would move the fit (rerun
    scripts/calibrate.py): the one fit of the paper's table in the suite."""
    design, report = calibrate(RobotDesign(), PAPER_BENCH)
    record = calibration_record.load()
    fresh = calibration.paper_record(design, report)
    assert fresh["data"] == record["data"] and fresh["assumptions"] == record["assumptions"]
    assert fresh["fitted"].keys() == record["fitted"].keys()
    stored = record["fitted"]
    for path in calibration.FITTED_PATHS:
        assert design.get(path) == pytest.approx(stored[path], rel=1e-9), path
    assert [f.path for f in report.fitted] == list(calibration.FITTED_PATHS)
    assert report.left_at_base == {"substrates.acrylic_friction_coefficient": 0.4}
    assert any("acrylic (friction kept at its prior 0.4)" in note for note in report.notes)
    # Every row meets its datum (the crawl speed to 1e-3: the release fit stops within
    # calibration.RELEASE_XTOL_S, 50 us); each fit names the paper datum it consumed.
    assert all(abs(r.residual) < (1e-3 if r.row.test == "crawl_speed" else 1e-6) for r in report.rows)
    for fit, row in zip(report.fitted, [0, 1, 2, 3, 4, 5], strict=True):
        assert fit.rows == (row,) and fit.note.endswith(f"; fitted to {PAPER_BENCH[row].source}")
    # Nothing but the fitted fields moved.
    assert set(design.changes_from(RobotDesign())) == set(calibration.FITTED_PATHS)


def test_the_fits_table_is_the_paper_bench_in_order():
    # One table (calibration.FITS) names each fit's test, field and paper datum; the paper's
    # bench table and its calibration keys are the same six, in the same order.
    assert [f.test for f in calibration.FITS] == [r.test for r in PAPER_BENCH]
    assert [f.datum for f in calibration.FITS] == list(calibration.DATA)
    assert set(calibration.FITTED_PATHS) <= set(calibration.fittable_fields())
    assert calibration_record.calibrated_changes().keys() == set(calibration.FITTED_PATHS)


def test_drag_curve_from_the_independent_elastica_recovers_e_w3(tmp_path, capsys):
    base = RobotDesign()
    true_width = 0.35e-3
    params = mechanism.MechanismParams(bias_m=4e-3, link_width_m=true_width)  # base E, 2 GPa
    d = np.linspace(0.1, 1.8, 15) * params.bias_m
    force = mechanism_reference_force(params, d, axial_stretch=True)
    # The reference is the curve mechanism_force means (same links, same sign): 2e-4 in test_mechanism.
    ours = mechanism.mechanism_force(d, bias=4e-3, link_width=true_width, axial_stretch=True)
    assert np.max(np.abs(ours - force)) / np.max(np.abs(force)) < 1e-3
    bench = tmp_path / "drag.csv"
    bench.write_text(
        HEADER
        + "\n"
        + "".join(
            f"mechanism_drag,0.004,0,{float(x)!r},{float(f)!r},\n" for x, f in zip(d, force, strict=True)
        )
    )
    out = tmp_path / "fitted.toml"
    start = time.perf_counter()
    assert cli.main(["calibrate", "--bench", str(bench), "-o", str(out), "--json"]) == 0
    elapsed = time.perf_counter() - start
    report = json.loads(capsys.readouterr().out)  # stdout is the JSON alone
    print(f"calibrate --bench, 15-point drag curve: {elapsed:.1f} s")
    fitted = load_design(out, base=base)
    # The drawn width stays the base's 0.6 mm; the loss makes it bend as the true 0.35 mm.
    assert set(fitted.changes_from(base)) == {"mechanism.kerf_loss_m"}
    e_w3 = fitted.mechanism.youngs_modulus_pa * fitted.mechanism.effective_link_width_m**3
    true_e_w3 = params.youngs_modulus_pa * true_width**3
    print(f"E w^3 fitted / true - 1 = {e_w3 / true_e_w3 - 1:+.1e}")
    assert e_w3 == pytest.approx(true_e_w3, rel=0.01)
    (fit,) = report["fitted"]
    assert fit["path"] == "mechanism.kerf_loss_m" and fit["test"] == "mechanism_drag"
    assert "identifies E w^3: w at E = 2e+09 Pa" in fit["note"]
    assert fit["note"].endswith("fitted to drag.csv rows 1-15")
    assert fit["rms_residual"] < 1e-3
    assert set(report["left_at_base"]) == set(calibration.fittable_fields()) - {"mechanism.kerf_loss_m"}


def pad_law(voltage_v, mu, ea_force_n):
    """mu (m g + F_EA (V / 2.5 kV)^2) for the paper's pad: 25 mm polyimide disc, 0.028 mm, 1420 kg/m3."""
    weight = 1420.0 * math.pi * 0.025**2 / 4 * 0.028e-3 * 9.81
    return mu * (weight + ea_force_n * (voltage_v / 2500.0) ** 2)


def test_pad_rows_fit_only_the_pad_fields(tmp_path, capsys):
    ea_force, mu_paper = 0.9, 0.55  # acrylic at its prior 0.40
    lines = [HEADER]
    for volts in (1000.0, 1500.0, 2000.0, 2500.0):
        lines.append(f"pad_force,,{volts!r},,{pad_law(volts, 0.40, ea_force)!r},acrylic")
        lines.append(f"pad_force,,{volts!r},,{pad_law(volts, mu_paper, ea_force)!r},paper")
    bench = tmp_path / "pads.csv"
    bench.write_text("\n".join(lines) + "\n")
    out = tmp_path / "pads.toml"
    assert cli.main(["calibrate", "--bench", str(bench), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "left at the base design: actuator.electrode_width_m = 0.013" in text
    fitted = load_design(out, base=RobotDesign())
    assert fitted.changes_from(RobotDesign()).keys() == {
        "pads.ea_force_at_reference_n",
        "substrates.paper_friction_coefficient",
    }
    assert fitted.pads.ea_force_at_reference_n == pytest.approx(ea_force, rel=1e-9)
    assert fitted.substrates.paper_friction_coefficient == pytest.approx(mu_paper, rel=1e-9)
    _, report = calibrate(RobotDesign(), read_bench_csv(bench))
    assert set(report.left_at_base) == {
        "actuator.electrode_width_m",
        "membrane.shear_modulus_a_pa",
        "substrates.acrylic_friction_coefficient",
        "mechanism.kerf_loss_m",
        "pads.release_time_s",
    }
    assert [r.role for r in report.rows[:2]] == [
        "fit pads.ea_force_at_reference_n",
        "fit substrates.paper_friction_coefficient",
    ]


def test_several_actuator_rows_are_least_squares_fits():
    # Made with the model at a known width and modulus: the fit must find both back, the width
    # refitted at the fitted modulus since the held rows are away from u = 0.
    truth = RobotDesign().replace({"actuator.electrode_width_m": 0.02, "membrane.shear_modulus_a_pa": 30e3})
    rows = [
        BenchRow("actuator_stroke", voltage_v=v, displacement_m=dea.step_displacement(
            v, material=truth.membrane, geometry=truth.actuator))
        for v in (2000.0, 3000.0, 4000.0)
    ] + [
        BenchRow("actuator_force", voltage_v=4000.0, displacement_m=u, force_n=float(dea.output_force(
            u, 4000.0, material=truth.membrane, geometry=truth.actuator)))
        for u in (0.25e-3, 0.5e-3, 1e-3)
    ]  # fmt: skip
    design, report = calibrate(RobotDesign(), rows)
    assert design.membrane.shear_modulus_a_pa == pytest.approx(30e3, rel=1e-6)
    assert design.actuator.electrode_width_m == pytest.approx(0.02, rel=1e-6)
    assert any("refitted at the fitted modulus" in note for note in report.notes)


def test_drag_rows_fit_the_width_and_bidea_rows_are_a_check():
    width = 0.3e-3
    d = np.linspace(0.2, 1.6, 6) * 4e-3
    force = mechanism.mechanism_force(d, bias=4e-3, link_width=width, axial_stretch=True)
    rows = [
        BenchRow("mechanism_drag", bias_m=4e-3, displacement_m=x, force_n=f)
        for x, f in zip(d, force, strict=True)
    ]
    design, report = calibrate(RobotDesign(), [*rows, *(r for r in PAPER_BENCH if r.test == "bidea_stroke")])
    assert design.mechanism.effective_link_width_m == pytest.approx(width, rel=1e-6)
    assert report.rows[-1].role == "check" and math.isfinite(report.rows[-1].residual)
    assert any("bidea_stroke residuals are a check" in note for note in report.notes)


def test_a_row_names_the_columns_its_test_requires():
    with pytest.raises(ValueError, match=r"^column substrate: empty; test pad_force requires voltage_v, "):
        BenchRow("pad_force", voltage_v=2500.0, force_n=0.5)
    with pytest.raises(ValueError, match=r"^column bias_m: 0.004 is given but test actuator_stroke does not"):
        BenchRow("actuator_stroke", bias_m=4e-3, voltage_v=4000.0, displacement_m=2.89e-3)


def test_bench_csv_round_trip(tmp_path):
    path = tmp_path / "paper.csv"
    path.write_text(format_bench_csv(PAPER_BENCH))
    back = read_bench_csv(path)
    assert [r.__dict__ | {"source": ""} for r in back] == [r.__dict__ | {"source": ""} for r in PAPER_BENCH]
    assert back[1].source == "paper.csv row 2"


BAD_FILES = {
    "unknown test": (
        f"{HEADER}\nactuator_stroke,,4000,0.00289,,\nidea_stroke,,4000,0.00289,,\n",
        "row 2 (line 3), column test: 'idea_stroke' is not a bench test; allowed: ['actuator_force', "
        "'actuator_stroke', 'pad_force', 'bidea_stroke', 'crawl_speed', 'mechanism_drag']",
    ),
    "missing column": (
        "test,bias_m,voltage_v,displacement_m,substrate\nactuator_stroke,,4000,0.00289,\n",
        f"line 1 (header), column force_n: missing; the header is {HEADER_TEXT}",
    ),
    "non-numeric cell": (
        f"{HEADER}\npad_force,,2500,,0.49,acrylic\npad_force,,2500,,549 mN,paper\n",
        "row 2 (line 3), column force_n: '549 mN' is not a number (SI units: m, V, N)",
    ),
    "negative voltage": (
        f"{HEADER}\nactuator_stroke,,-4000,0.00289,,\n",
        "row 1 (line 2), column voltage_v: -4000.0 is negative; allowed: >= 0 V",
    ),
    "empty file": ("", f"is empty; its first line must be the header {HEADER_TEXT}"),
    "crawl row without its speed": (
        f"{HEADER},frequency_hz,speed_m_s\ncrawl_speed,,,,,paper,1.0,\n",
        "row 1 (line 2), column speed_m_s: empty; test crawl_speed requires frequency_hz, speed_m_s, "
        "substrate",
    ),
    "negative frequency": (
        f"{HEADER},frequency_hz,speed_m_s\ncrawl_speed,,,,,paper,-3.33,0.00333\n",
        "row 1 (line 2), column frequency_hz: -3.33 must be > 0 Hz",
    ),
}


@pytest.mark.parametrize("case", BAD_FILES)
def test_bad_bench_file_is_one_line_exit_2_and_no_file(case, tmp_path, capsys):
    text, message = BAD_FILES[case]
    bench = tmp_path / "bench.csv"
    bench.write_text(text)
    out = tmp_path / "fitted.toml"
    assert cli.main(["calibrate", "--bench", str(bench), "-o", str(out)]) == cli.EXIT_BAD_INPUT
    captured = capsys.readouterr()
    assert captured.err == f"error: --bench {str(bench)!r} {message}\n"
    assert captured.out == ""
    assert not out.exists() and list(tmp_path.iterdir()) == [bench]


def test_unwritable_output_fails_before_reading_the_bench(tmp_path, capsys):
    missing = tmp_path / "no-such.csv"  # never read: the output is checked first
    out = tmp_path / "absent" / "fitted.toml"
    assert cli.main(["calibrate", "--bench", str(missing), "-o", str(out)]) == cli.EXIT_BAD_INPUT
    assert capsys.readouterr().err == f"error: -o {str(out)!r}: the folder {out.parent} does not exist\n"


@pytest.mark.slow  # about a dozen crawls
def test_a_crawl_speed_row_recovers_the_release_time_that_made_it():
    # The speed of a design whose pads release in 0.15 s, given as a bench row to a base whose
    # pads release in 0.3 s: the fit must return 0.15 s (to the 10 us of Brent's tolerance,
    # within 1e-3 relative) and touch nothing else.
    from bistable_robot.model.design import calibrated_design
    from bistable_robot.sim.rollout import simulate

    truth = calibrated_design().replace({"pads.release_time_s": 0.15})
    # Crawled as the fit crawls (calibration._crawl_speed: the fine step throughout).
    run = simulate(
        "horizontal-paper", frequency=1.0, cycles=4, design=truth, coarse_timestep=0, callback="compiled"
    )
    speed = run.summary["speed_mm_s"] * 1e-3
    base = truth.replace({"pads.release_time_s": 0.3})
    row = BenchRow("crawl_speed", frequency_hz=1.0, speed_m_s=speed, substrate="paper")
    fitted, report = calibrate(base, [row])
    assert fitted.pads.release_time_s == pytest.approx(0.15, rel=1e-3)
    assert fitted.changes_from(base).keys() == {"pads.release_time_s"}
    assert [f.path for f in report.fitted] == ["pads.release_time_s"]


@pytest.mark.slow
def test_a_bidea_stroke_just_below_the_snap_threshold_is_found():
    # The h = 4.5 mm stroke (6.71 mm) lies in an 8 um window of link widths just below the snap
    # threshold, between two points of the 12-point scan: the fit must look at the threshold.
    from bistable_robot.physics import bidea
    from bistable_robot.studies.paper import number

    rows = [r for r in PAPER_BENCH if r.test in ("actuator_force", "actuator_stroke")]
    target = number("bidea_stroke_4kv_h4.5").si
    row = BenchRow("bidea_stroke", bias_m=4.5e-3, voltage_v=4000.0, displacement_m=target)
    design, _ = calibrate(RobotDesign(), [*rows, row])
    width = design.mechanism.effective_link_width_m
    assert 0.30e-3 < width < 0.311e-3
    actuator = design.replace({"mechanism.bias_m": 4.5e-3}).bidea()
    assert bidea.step_stroke(actuator, 4000.0) == pytest.approx(target, rel=1e-6)
