"""The command line's quantities (bistable_robot.util.units): a bare number in the flag's unit, or a
number with an SI-prefixed unit, scaled exactly; anything else refused in words."""

import ast
import math
import sys
from pathlib import Path

import pytest

from bistable_robot.util import units
from bistable_robot.util.units import quantity, split_unit, suffix_unit


@pytest.mark.parametrize(
    ("text", "unit", "default_unit", "value"),
    [
        ("4", "m", "mm", 0.004),
        ("4mm", "m", "mm", 0.004),
        ("4 mm", "m", "mm", 0.004),
        ("0.004m", "m", "mm", 0.004),
        ("4000um", "m", "mm", 0.004),
        ("4e-3m", "m", "mm", 0.004),
        ("4.5", "m", "mm", 0.0045),  # the float 0.0045, not 4.5 * 1e-3 = 0.0045000000000000005
        ("0.6mm", "m", None, 0.0006),
        ("4", "V", "kV", 4000.0),
        ("4kV", "V", "kV", 4000.0),
        ("4000V", "V", "kV", 4000.0),
        ("0.1ms", "s", None, 0.0001),
        ("2s", "s", None, 2.0),
        ("1Hz", "Hz", None, 1.0),
        ("180mN", "N", None, 0.18),
        ("2GPa", "Pa", None, 2e9),
        ("-4", "m", "mm", -0.004),  # the sign is the caller's to refuse, with its allowed range
    ],
)
def test_a_quantity_is_scaled_exactly_to_the_si_unit(text, unit, default_unit, value):
    assert quantity(text, unit, default_unit) == value  # ==, not approx: the same float as typed in SI


@pytest.mark.parametrize("text", ["nan", "inf", "-inf"])
def test_nan_and_inf_pass_for_the_callers_range_check(text):
    got = quantity(text, "m", "mm")
    assert math.isnan(got) if text == "nan" else got == float(text)


@pytest.mark.parametrize(
    ("text", "unit", "default_unit", "message"),
    [
        ("4kV", "m", "mm", "'4kV': 'kV' is not a unit of m; write m, mm, um, or a bare number in mm"),
        ("4KV", "V", "kV", "'4KV': 'KV' is not a unit of V; write V, kV, or a bare number in kV"),
        ("4 m m", "m", "mm", "'4 m m' is not a number (in mm, or with a unit: m, mm, um)"),
        ("four", "V", "kV", "'four' is not a number (in kV, or with a unit: V, kV)"),
        ("", "s", None, "'' is not a number (in s, or with a unit: s, ms)"),
    ],
)
def test_no_number_or_another_unit_is_refused_in_words(text, unit, default_unit, message):
    with pytest.raises(ValueError) as error:
        quantity(text, unit, default_unit)
    assert str(error.value) == message


@pytest.mark.parametrize(
    ("text", "parts"),
    [
        ("4.5 mm", ("4.5", "mm")),
        ("0.1ms", ("0.1", "ms")),
        ("4", None),
        ("1e-3", None),
        ("rk4", None),
        ("a5", None),
    ],
)
def test_split_unit_finds_a_symbol_after_a_number_only(text, parts):
    assert split_unit(text) == parts


@pytest.mark.parametrize(
    ("name", "unit"),
    [
        ("mechanism.link_width_m", "m"),
        ("bias_m", "m"),
        ("pad_voltage_v", "V"),
        ("release_time_s", "s"),
        ("ea_force_at_reference_n", "N"),
        ("shear_modulus_a_pa", "Pa"),
        ("breakdown_field_v_per_m", None),  # a ratio: SI only
        ("locking_a", None),  # Gent's locking parameter, not amperes
        ("phase_split", None),
        ("timestep", None),  # no suffix (the CLI knows it is in s)
    ],
)
def test_a_fields_unit_is_its_names_suffix(name, unit):
    assert suffix_unit(name) == unit


def test_the_module_is_pure_python():
    # The CLI parses its arguments with it before anything heavy is imported.
    tree = ast.parse(Path(units.__file__).read_text())
    imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    imported |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert {name.split(".")[0] for name in imported} <= set(sys.stdlib_module_names) | {"__future__"}
