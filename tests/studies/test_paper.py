"""The paper's numbers: one table, read by the calibration data and the validation rows."""

import pytest

from bistable_robot.studies import bench, calibration, paper, validation


def test_each_number_is_quoted_as_printed():
    for n in paper.NUMBERS.values():
        printed = f"{n.number:g}"
        # The paper writes "2.89mm", "180mN", "3.33 mm/s", "3.5kv", "2.5kV".
        assert printed in n.quote, n.key
        assert n.source.startswith("paper, "), n.key


def test_calibration_data_are_the_paper_numbers_in_si():
    assert tuple(calibration.DATA) == paper.CALIBRATION_KEYS
    expected = {"idea_max_force_4kv": 0.18, "idea_stroke_4kv": 2.89e-3, "ea_force_acrylic_2.5kv": 0.49,
                "ea_force_paper_2.5kv": 0.549, "bidea_stroke_4kv_h4": 4.35e-3,
                "speed_horizontal_paper_1hz": 3.33e-3}  # fmt: skip
    assert {k: d.value for k, d in calibration.DATA.items()} == expected  # exactly: the stored fit's data
    assert bench.CALIBRATION_VOLTAGE_V == 4000.0 and bench.PAD_VOLTAGE_V == 2500.0


def test_validation_compares_against_the_paper_table():
    numeric = {row.id: row for row in validation.ROWS if row.paper is not None}
    key = {"idea_max_force": "idea_max_force_4kv"}
    for row_id, row in numeric.items():
        number = paper.number(key.get(row_id, row_id))
        assert row.paper == number.in_unit(row.unit), row_id
        assert row.paper == number.number  # the rows use the printed units
    assert len(numeric) == 10


def test_unknown_key_and_unit_are_value_errors():
    with pytest.raises(ValueError, match=r"^paper number 'idea_strok' is unknown; allowed: \["):
        paper.number("idea_strok")
    with pytest.raises(ValueError, match=r"^unit='mm/s' cannot express idea_max_force_4kv \(mN\)$"):
        paper.number("idea_max_force_4kv").in_unit("mm/s")
    assert paper.number("idea_max_force_4kv").in_unit("N") == pytest.approx(0.18, rel=1e-15)
