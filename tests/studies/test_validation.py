"""The validation table: its rows, their JSON shape, and the calibration rows meeting their data."""

import json

import pytest

from bistable_robot.cli import main
from bistable_robot.studies.validation import CALIBRATION_ROWS, KINDS, ROWS, row_ids, summary

ISSUE_IDS = [
    "idea_stroke_4kv", "bidea_stroke_4kv_h4", "bidea_stroke_4kv_h4.5", "idea_max_force", "bidea_max_force_h4",
    "bidea_max_force_h4.5", "ea_force_paper_2.5kv", "ea_force_acrylic_2.5kv", "speed_horizontal_paper_1hz",
    "speed_vertical_acrylic_max", "trend_idea_ahead_below_3.5kv", "trend_bias_larger_stroke_and_force",
    "trend_amplitude_falls_with_frequency", "trend_h4_ahead_1_2hz", "trend_h4.5_ahead_below_0.5hz",
    "trend_blocked_force_similar", "trend_idea_force_linear", "trend_bidea_force_rises_after_1mm",
    "trend_ea_paper_above_acrylic", "trend_speed_peak_1hz", "trend_vertical_below_horizontal",
    "gap_4mm_crossed", "payload_10g_climbs",
]  # fmt: skip
KEYS = {"id", "quantity", "unit", "paper", "sim", "kind", "rel_error", "passed"}


def test_every_claim_of_the_issue_has_a_row_and_kinds_follow_the_calibration():
    assert set(ISSUE_IDS) <= set(row_ids())
    kinds = {row.id: row.kind for row in ROWS}
    assert {i for i, k in kinds.items() if k == "calibration"} == set(CALIBRATION_ROWS)
    # A claim the simulation cannot decide is not a trend: the pads' order is the two fitted
    # data's, the gap's ceiling is out of the robot's reach.
    assert kinds["trend_ea_paper_above_acrylic"] == "construction"
    assert kinds["gap_4mm_crossed"] == "demonstration"
    others = [i for i in ISSUE_IDS if i.startswith(("trend_", "payload_"))]
    assert all(kinds[i] == "trend" for i in others if i != "trend_ea_paper_above_acrylic")
    assert all(row.decided_by for row in ROWS if row.kind in ("construction", "demonstration"))


def test_validate_json_shape_and_calibration_rows_meet_their_data(tmp_path, capsys):
    ids = [*CALIBRATION_ROWS, "bidea_stroke_4kv_h4.5", "trend_ea_paper_above_acrylic"]
    out = tmp_path / "validation.json"
    # bidea_stroke_4kv_h4.5 is a known miss (docs/validation.md), which alone would exit 3.
    assert main(["validate", "--ids", ",".join(ids), "--json", str(out), "--allow-failures"]) == 0
    printed = capsys.readouterr().out
    assert "idea_stroke_4kv" in printed  # the printed table, its summary line last
    assert printed.strip().splitlines()[-1].startswith("calibration 6/6 passed; prediction ")
    table = json.loads(out.read_text())
    assert isinstance(table, list) and [r["id"] for r in table] == [i for i in row_ids() if i in ids]
    for row in table:
        assert KEYS <= set(row)
        assert row["kind"] in KINDS
        if row["paper"] is None:
            assert row["rel_error"] is None and isinstance(row["passed"], bool) and row["paper"] is None
        else:
            assert row["rel_error"] == pytest.approx((row["sim"] - row["paper"]) / row["paper"])
    calibration = [r for r in table if r["kind"] == "calibration"]
    assert len(calibration) == len(CALIBRATION_ROWS)
    for row in calibration:
        # Fitted quasi-statically; measured on the benches after 3-5 s: within 3 %.
        assert abs(row["rel_error"]) <= 0.03, row
        assert row["passed"] and row["datum"].startswith("paper")


def test_unknown_row_id_is_one_line_and_exit_2(capsys):
    assert main(["validate", "--ids", "idea_strok_4kv"]) == 2
    err = capsys.readouterr().err.strip()
    assert "idea_strok_4kv" in err and "\n" not in err


def test_summary_counts_each_kind_apart():
    table = [
        {"kind": "calibration", "passed": True},
        {"kind": "prediction", "passed": False},
        {"kind": "prediction", "passed": True},
        {"kind": "construction", "passed": False},
        {"kind": "demonstration", "passed": True},
    ]
    assert summary(table) == (
        "calibration 1/1 passed; prediction 1/2 passed; construction 0/1 passed (not evidence); "
        "demonstration 1/1 passed (not evidence)"
    )
