"""Figures and tables of the calibrated model's quasi-static force laws, beside the paper's.

One function per product; every number in SI units (m, N, V) unless a key or a line says mm/mN:

- :func:`force_laws_report`: the figure of the three force laws (mechanism force F_M for both
  biases of the paper, actuator output force at 4 kV, pad capacity against voltage), drawn from
  the CSV of every plotted number it writes first (``bistable-robot forces``).
- :func:`bidea_prediction`: one Bi-DEA's step numbers at any voltage (``bistable-robot bidea``).
- :func:`bidea_predictions`: the Bi-DEA and I-DEA table beside the paper, with the
  stroke-voltage curves and two sensitivities of the assembly; :func:`bidea_predictions_markdown`
  is its table as text. ``scripts/bidea_predictions.py`` writes both to ``docs/``.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from bistable_robot import __version__
from bistable_robot.model.design import calibrated_design
from bistable_robot.physics import bidea, dea, pad
from bistable_robot.studies.paper import number
from bistable_robot.util.errors import NoEquilibriumError

BIASES_M = (4e-3, 4.5e-3)
"""The two shuttle biases h (m) of the paper's robot."""

ACTUATOR_VOLTAGE_V = 4000.0
"""The paper's actuator test voltage (V): the Sector II step of Figs. 6a and 6c."""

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


def _bidea(bias_m: float, **assembly):
    """The calibrated design's Bi-DEA at ``bias_m`` (m), its assembly changed as given."""
    changes = {"mechanism.bias_m": bias_m} | {f"assembly.{k}": v for k, v in assembly.items()}
    return calibrated_design().replace(changes).bidea()


CALIBRATION_IDS = {"idea_stroke_4kv", "idea_max_force", "stroke_4kv_h4"}

SENSITIVITIES = {
    "membrane on the links too (same fit)": {"membrane_on_links": True},
    "inextensible links, membrane on the shuttle (paper's model)": {
        "axial_stretch": False,
        "membrane_on_links": False,
    },
    "bonded at a1": {"bonded_state": "a1"},
}
"""Changes of the assembly whose numbers :func:`bidea_predictions` reports beside the model's."""

HELD_DISPLACEMENTS_M = tuple(np.round(np.arange(0.0, 4.01e-3, 0.5e-3), 6))
"""Load-cell positions (m) of the Fig. 6c curves, here and on the validation bench."""


def fig6c_readings() -> dict:
    """Fig. 6c, quasi-static (membrane relaxed), under the two readings of its displacement axis.

    ``"from the voltage-off state"`` (the package's bench): the membrane bonded at a5, as the
    paper built the device, the load cell holding the shuttle at ``u`` from where it rests with
    no voltage, moved the way Sector II pushes. ``"from a1 (Fig. 2c)"``: the axis of the
    paper's own analysis (Fig. 2c runs F_D from a1 and F_M from a1 to a5), i.e. the membrane
    neutral at a1 with Sector II pushing toward a5. Each curve is the output force (N) at
    :data:`HELD_DISPLACEMENTS_M`; where a position is past the links' travel the entry says so.
    """
    out = {}
    for reading, state in (("from the voltage-off state (a5)", "a5"), ("from a1 (Fig. 2c)", "a1")):
        for h in BIASES_M:
            actuator = _bidea(h, bonded_state=state)
            _, forward = actuator.travel_m
            forces = [
                float(bidea.output_force(actuator, ACTUATOR_VOLTAGE_V, u)) if u < forward else None
                for u in HELD_DISPLACEMENTS_M
            ]
            out[f"{reading} h{h * 1e3:g}"] = {"displacement_m": list(HELD_DISPLACEMENTS_M), "force_n": forces}
    return out


def fig6c_readings_markdown(readings: dict) -> str:
    """:func:`fig6c_readings` as a Markdown table, forces in mN."""
    head = " | ".join(f"{u * 1e3:g} mm" for u in HELD_DISPLACEMENTS_M)
    lines = [f"| reading, device | {head} |", "|---" * (1 + len(HELD_DISPLACEMENTS_M)) + "|"]
    for name, curve in readings.items():
        cells = " | ".join("-" if f is None else f"{f * 1e3:.0f}" for f in curve["force_n"])
        lines.append(f"| {name} | {cells} |")
    return "\n".join(lines) + "\n"


"""Rows of :func:`bidea_predictions` whose paper number was used to fit a parameter."""


# --- the force-law figure -------------------------------------------------------------------


def force_law_rows() -> tuple[list[dict], list[str]]:
    """Every number of the figure as rows ``panel, series, x, y`` (SI units), and summary lines."""
    rows, lines = [], []
    for bias in BIASES_M:
        actuator = _bidea(bias)
        # The bi-stable part of the curve: a1 to a little past a5 (beyond, the links go taut
        # and the force runs to tens of newtons, which would flatten the plot).
        d = np.linspace(0.0, 1.7 * bias, 201)
        rows += [
            {"panel": "mechanism", "series": f"h={bias * 1e3:g}mm", "x": x, "y": y}
            for x, y in zip(d, actuator.lookup.force(d), strict=True)
        ]
        eq = actuator.equilibria
        stroke = bidea.step_stroke(actuator, ACTUATOR_VOLTAGE_V)
        force, where = bidea.max_output_force(actuator, ACTUATOR_VOLTAGE_V)
        u = np.linspace(0.0, stroke, 121)
        rows += [
            {"panel": "actuator", "series": f"Bi-DEA h={bias * 1e3:g}mm", "x": x, "y": y}
            for x, y in zip(u, bidea.output_force(actuator, ACTUATOR_VOLTAGE_V, u), strict=True)
        ]
        lines.append(
            f"mechanism h={bias * 1e3:g} mm (links {actuator.mechanism.link_width_m * 1e3:.3g} mm drawn, "
            f"{actuator.mechanism.effective_link_width_m * 1e3:.4f} mm effective): "
            f"peak {eq['peak_force_n'] * 1e3:.1f} mN at {eq['peak_displacement_m'] * 1e3:.3f} mm, "
            f"negative peak {eq['negative_peak_force_n'] * 1e3:.1f} mN "
            f"at {eq['negative_peak_displacement_m'] * 1e3:.3f} mm, "
            f"unstable {eq['unstable_m'] * 1e3:.3f} mm, a5 {eq['a5_m'] * 1e3:.3f} mm"
        )
        lines.append(
            f"Bi-DEA h={bias * 1e3:g} mm at 4 kV: stroke {stroke * 1e3:.2f} mm, "
            f"max output force {force * 1e3:.0f} mN at {where * 1e3:.2f} mm"
        )
    # The calibrated geometry is the I-DEA's: shuttle centred, no links.
    material, idea_geometry = calibrated_design().membrane, calibrated_design().actuator
    idea_stroke = dea.step_displacement(ACTUATOR_VOLTAGE_V, material=material, geometry=idea_geometry)
    u = np.linspace(0.0, idea_stroke, 121)
    rows += [
        {"panel": "actuator", "series": "I-DEA", "x": x, "y": y}
        for x, y in zip(
            u, dea.output_force(u, ACTUATOR_VOLTAGE_V, material=material, geometry=idea_geometry), strict=True
        )
    ]
    blocked = float(dea.output_force(0.0, ACTUATOR_VOLTAGE_V, material=material, geometry=idea_geometry))
    lines.append(f"I-DEA at 4 kV: stroke {idea_stroke * 1e3:.2f} mm, blocked force {blocked * 1e3:.0f} mN")
    design = calibrated_design()
    pad_params = design.pads
    volts = np.linspace(0.0, pad_params.reference_voltage_v, 51)
    for name in ("paper", "acrylic"):
        capacity = pad.tangential_capacity(
            volts, design.substrates.substrate(name), pad_params, pad_params.mass_kg * 9.81
        )
        rows += [
            {"panel": "pad", "series": name, "x": x, "y": y} for x, y in zip(volts, capacity, strict=True)
        ]
        lines.append(
            f"EA-pad on {name} at {volts[-1] / 1e3:g} kV: tangential capacity {capacity[-1] * 1e3:.0f} mN"
        )
    return rows, lines


def write_csv(rows: list[dict], path: Path) -> None:
    """Write ``rows`` (dicts with the same keys) to ``path`` as CSV."""
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def plot_force_laws(csv_path: Path, png_path: Path) -> None:
    """Draw the three panels from the CSV written by :func:`force_law_rows`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with csv_path.open() as handle:
        rows = list(csv.DictReader(handle))
    panels = {
        "mechanism": ("shuttle displacement d from a1 (mm)", "mechanism force F_M (mN)", 1e3, 1e3),
        "actuator": ("shuttle displacement from rest (mm)", "output force at 4 kV (mN)", 1e3, 1e3),
        "pad": ("pad voltage (kV)", "tangential capacity (mN)", 1e-3, 1e3),
    }
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), constrained_layout=True)
    for ax, (panel, (xlabel, ylabel, xs, ys)) in zip(axes, panels.items(), strict=True):
        mine = [r for r in rows if r["panel"] == panel]
        for series in dict.fromkeys(r["series"] for r in mine):
            pts = [(float(r["x"]) * xs, float(r["y"]) * ys) for r in mine if r["series"] == series]
            ax.plot(*zip(*pts, strict=True), label=series)
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set(xlabel=xlabel, ylabel=ylabel)
        ax.legend(fontsize=8)
    fig.savefig(png_path, dpi=120)
    plt.close(fig)


def force_laws_report(output_dir: str | Path) -> dict:
    """Compute, write and plot the force laws; returns the summary (lines and file paths)."""
    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows, lines = force_law_rows()
    csv_path, png_path = out / "force_laws.csv", out / "force_laws.png"
    write_csv(rows, csv_path)
    plot_force_laws(csv_path, png_path)
    return {"lines": lines, "csv": str(csv_path), "figure": str(png_path)}


# --- the Bi-DEA numbers ---------------------------------------------------------------------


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
    actuator = _bidea(bias_m, bonded_state=bonded_state)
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
    model = {f"h{h * 1e3:g}": _actuator_numbers(_bidea(h)) for h in BIASES_M}
    sensitivity = {
        f"{name} h{h * 1e3:g}": _actuator_numbers(_bidea(h, **change))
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
        "package_version": __version__,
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
