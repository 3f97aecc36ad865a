"""The quasi-static Bi-DEA and I-DEA numbers of the calibrated model, beside the paper's.

- :func:`bidea_prediction`: one Bi-DEA's step numbers at any voltage (``bistable-robot bidea``
  computes the same record for any design).
- :func:`bidea_predictions`: the table of the paper's six actuator numbers (the three it was
  calibrated to, :data:`CALIBRATION_IDS`, and three predictions), with the stroke-voltage curves,
  the sensitivities of the assembly (:data:`SENSITIVITIES`) and Fig. 6c under both readings
  (:mod:`~bistable_robot.studies.fig6c_readings`); :func:`bidea_predictions_markdown` is its
  table as text. ``scripts/bidea_predictions.py`` writes both to ``docs/``.

Every number in SI units (m, N, V) unless a key or a column says mm or mN.
"""

from __future__ import annotations

from bistable_robot.model.design import calibrated_design
from bistable_robot.physics import bidea, dea
from bistable_robot.studies.fig6c_readings import fig6c_readings
from bistable_robot.studies.paper import number
from bistable_robot.studies.paper_bideas import ACTUATOR_VOLTAGE_V, BIASES_M, calibrated_bidea
from bistable_robot.util.errors import NoEquilibriumError
from bistable_robot.util.provenance import package_version

STROKE_CURVE_VOLTAGES_V = (1000.0, 2000.0, 3000.0, 3500.0, 4000.0)
"""Step voltages (V) of the stroke-voltage curves of :func:`bidea_predictions` (Fig. 6a)."""

PAPER = {
    "stroke_4kv_h4": number("bidea_stroke_4kv_h4").si,
    "stroke_4kv_h4.5": number("bidea_stroke_4kv_h4.5").si,
    "max_force_h4": number("bidea_max_force_h4").si,
    "max_force_h4.5": number("bidea_max_force_h4.5").si,
    "idea_stroke_4kv": number("idea_stroke_4kv").si,
    "idea_max_force": number("idea_max_force_4kv").si,
}
"""The paper's numbers (m, N) in the table of :func:`bidea_predictions`, by row id, from the one
table of them (:mod:`bistable_robot.studies.paper`)."""

CALIBRATION_IDS = {"idea_stroke_4kv", "idea_max_force", "stroke_4kv_h4"}
"""Rows of :func:`bidea_predictions` whose paper number was used to fit a parameter."""

SENSITIVITIES = {
    "membrane on the links too (same fit)": {"membrane_on_links": True},
    "inextensible links, membrane on the shuttle (paper's model)": {
        "axial_stretch": False,
        "membrane_on_links": False,
    },
    "bonded at a1": {"bonded_state": "a1"},
}
"""Changes of the assembly whose numbers :func:`bidea_predictions` reports beside the model's."""


def _step(actuator: bidea.BiDEA, voltage_v: float) -> tuple[float, float, float, float]:
    """A Sector II step of ``voltage_v`` (V) from rest: the stroke (m), the maximum output force
    (N) and where it is (m), and where the shuttle rests (m) once the voltage is switched off.

    Raises:
        NoEquilibriumError: The membrane has no equilibrium at ``voltage_v`` (pull-in).
    """
    stroke = bidea.step_stroke(actuator, voltage_v)
    force, where = bidea.max_output_force(actuator, voltage_v)
    return stroke, force, where, bidea.settle(actuator, stroke, 0.0, 0.0)


def bidea_prediction(bias_m: float, voltage_v: float, *, bonded_state: str = "a5") -> dict:
    """Quasi-static Bi-DEA numbers at one Sector II step voltage, calibrated model (SI units).

    Stroke, maximum output force and where, the I-DEA stroke at the same voltage, and where
    the shuttle comes to rest when the voltage is switched off after the stroke.

    Raises:
        NoEquilibriumError: No equilibrium at ``voltage_v``, or no snap-through voltage.
    """
    actuator = calibrated_bidea(bias_m, bonded_state=bonded_state)
    stroke, force, where, rest = _step(actuator, voltage_v)
    return {
        "bias_m": bias_m,
        "voltage_v": voltage_v,
        "bonded_state": bonded_state,
        "link_width_m": actuator.mechanism.link_width_m,
        "effective_link_width_m": actuator.mechanism.effective_link_width_m,
        "stroke_m": stroke,
        "max_output_force_n": force,
        "max_output_force_at_m": where,
        "voltage_off_rest_m": rest,
        "snap_through_voltage_v": bidea.snap_through_voltage(actuator),
        "idea_stroke_m": dea.step_displacement(
            voltage_v, material=actuator.material, geometry=calibrated_design().actuator
        ),
    }


def _stroke_or_reason(actuator: bidea.BiDEA, voltage_v: float) -> float | str:
    """The step stroke (m), or why there is none: a table of a curve keeps its other points."""
    try:
        return bidea.step_stroke(actuator, voltage_v)
    except NoEquilibriumError as error:
        return f"no equilibrium ({error.reason})"


def _snap_voltage_or_reason(actuator: bidea.BiDEA) -> float | str:
    """:func:`~bistable_robot.physics.bidea.snap_through_voltage` (V), or why there is none."""
    try:
        return bidea.snap_through_voltage(actuator)
    except NoEquilibriumError as error:
        return f"none ({error.reason} first)"


def _actuator_numbers(actuator: bidea.BiDEA) -> dict:
    """One Bi-DEA's mechanism, its step at 4 kV and its stroke-voltage curve (SI units)."""
    stroke, force, where, rest = _step(actuator, ACTUATOR_VOLTAGE_V)
    eq = actuator.equilibria
    return {
        "bias_m": actuator.mechanism.bias_m,
        "link_width_m": actuator.mechanism.link_width_m,
        "effective_link_width_m": actuator.mechanism.effective_link_width_m,
        "bonded_state": actuator.bonded_state,
        "axial_stretch": actuator.axial_stretch,
        "mechanism_a5_m": eq["a5_m"],
        "mechanism_unstable_m": eq["unstable_m"],
        "mechanism_peak_force_n": eq["peak_force_n"],
        "mechanism_negative_peak_force_n": eq["negative_peak_force_n"],
        "stroke_4kv_m": stroke,
        "max_force_4kv_n": force,
        "max_force_at_m": where,
        "voltage_off_rest_m": rest,
        "snap_through_voltage_v": (snap := _snap_voltage_or_reason(actuator)),
        # A snap is a jump of the stroke at that voltage; with the membrane on the links the
        # stroke can pass the centre continuously instead (no fold): the two sides tell which.
        "stroke_either_side_of_it_m": (
            [bidea.step_stroke(actuator, snap * (1 + k * 1e-3)) for k in (-1, 1)]
            if isinstance(snap, float)
            else None
        ),
        "stroke_vs_voltage_m": {f"{v:g}": _stroke_or_reason(actuator, v) for v in STROKE_CURVE_VOLTAGES_V},
    }


def bidea_predictions(sensitivities: dict | None = None, readings: bool = True) -> dict:
    """The quasi-static Bi-DEA and I-DEA numbers of the calibrated model beside the paper's.

    Args:
        sensitivities: The changes whose numbers to report beside the model's (default
            :data:`SENSITIVITIES`; ``{}`` for none: each costs two Bi-DEA solves).
        readings: Whether to report Fig. 6c under both readings (:func:`fig6c_readings`).

    Returns:
        A JSON-ready record: ``package_version``; ``settings``; ``table``, one row per number of
        the paper (``id``, ``quantity``, ``unit``, ``paper`` and ``model`` in that unit, ``kind``
        calibration (:data:`CALIBRATION_IDS`) or prediction, ``rel_error`` = model / paper - 1);
        ``idea``, the I-DEA's stroke and blocked force at 4 kV, stroke curve and pull-in voltage;
        ``bidea``, each bias's :func:`_actuator_numbers` (keys ``h4``, ``h4.5``); ``sensitivity``,
        the same for each change of ``sensitivities``; ``fig6c_readings``, Fig. 6c under
        both readings of its axis (:func:`fig6c_readings`; None without ``readings``).
    """
    sensitivities = SENSITIVITIES if sensitivities is None else sensitivities
    material, geometry = calibrated_design().membrane, calibrated_design().actuator
    idea = {
        "stroke_4kv_m": dea.step_displacement(ACTUATOR_VOLTAGE_V, material=material, geometry=geometry),
        "max_force_n": float(dea.output_force(0.0, ACTUATOR_VOLTAGE_V, material=material, geometry=geometry)),
        "stroke_vs_voltage_m": {
            f"{v:g}": dea.step_displacement(v, material=material, geometry=geometry)
            for v in STROKE_CURVE_VOLTAGES_V
        },
        "pull_in_voltage_v": dea.pull_in_voltage(material=material, geometry=geometry),
    }
    model = {f"h{h * 1e3:g}": _actuator_numbers(calibrated_bidea(h)) for h in BIASES_M}
    sensitivity = {
        f"{name} h{h * 1e3:g}": _actuator_numbers(calibrated_bidea(h, **change))
        for name, change in sensitivities.items()
        for h in BIASES_M
    }
    rows = (
        ("idea_stroke_4kv", "I-DEA stroke at 4 kV", "mm", idea["stroke_4kv_m"]),
        ("idea_max_force", "I-DEA maximum force at 4 kV", "mN", idea["max_force_n"]),
        ("stroke_4kv_h4", "Bi-DEA h=4 mm stroke at 4 kV", "mm", model["h4"]["stroke_4kv_m"]),
        ("stroke_4kv_h4.5", "Bi-DEA h=4.5 mm stroke at 4 kV", "mm", model["h4.5"]["stroke_4kv_m"]),
        ("max_force_h4", "Bi-DEA h=4 mm maximum force", "mN", model["h4"]["max_force_4kv_n"]),
        ("max_force_h4.5", "Bi-DEA h=4.5 mm maximum force", "mN", model["h4.5"]["max_force_4kv_n"]),
    )
    table = [
        {
            "id": key,
            "quantity": quantity,
            "unit": unit,
            # Both units are thousandths of the SI ones (mm, mN).
            "paper": PAPER[key] * 1e3,
            "model": value * 1e3,
            "kind": "calibration" if key in CALIBRATION_IDS else "prediction",
            "rel_error": value / PAPER[key] - 1.0,
        }
        for key, quantity, unit, value in rows
    ]
    return {
        "package_version": package_version(),
        "settings": {"membrane": "relaxed quasi-static", "step": "Sector II, from rest"},
        "table": table,
        "idea": idea,
        "bidea": model,
        "sensitivity": sensitivity,
        "fig6c_readings": fig6c_readings() if readings else None,
    }


def bidea_predictions_markdown(table: list[dict]) -> str:
    """The ``table`` of :func:`bidea_predictions` as a Markdown table (3 significant digits)."""
    lines = ["| id | quantity | paper | model | kind | rel. error |", "|---|---|---|---|---|---|"]
    for r in table:
        lines.append(
            f"| `{r['id']}` | {r['quantity']} ({r['unit']}) | {r['paper']:.3g} | {r['model']:.3g} "
            f"| {r['kind']} | {r['rel_error']:+.1%} |"
        )
    return "\n".join(lines) + "\n"
