"""Frame compliance: the PETG frame's bow under the membrane's pre-stress, and the
change of the mechanism's bias h it amounts to.

Usage: .venv/bin/python scripts/frame_compliance.py [--output-dir docs]

Writes frame_compliance.json (every number, with the inputs that made it) and
frame_compliance.md (the docs paragraph and table, generated here, not by hand), both from
:mod:`bistable_robot.physics.frame` on the package's robot (:func:`bistable_robot.calibrated_design`),
and prints the table. The issue's rule: include the bow in the model if it moves h by more
than 2 %, else document the number and leave it out. About a minute on one core.
"""

import argparse
import dataclasses
import json
from pathlib import Path

from bistable_robot import calibrated_design
from bistable_robot.physics import frame
from bistable_robot.physics.elastomer import Elastomer
from bistable_robot.studies import paper
from bistable_robot.util.atomic import atomic_write

RAIL_WIDTHS_M = (2e-3, 3e-3, 4e-3, 5e-3)
"""The assumed range of the rail width: the paper gives none."""
THRESHOLD_PERCENT = 2.0
"""The issue's rule: include the bow if it moves h by more than this."""
BODY_LENGTHS_PER_S = (0.07, 0.065, 0.075)
"""Paper, Sec. IV: "3.33 mm/s (0.07 body length per second ...)"; printed to two decimals."""
OTHER_BIAS_M = 4.5e-3
"""The paper's other mechanism (the robot's is the design's h = 4 mm)."""
FRAME_MODULI_PA = (1.8e9, 2.1e9)
"""PETG sheet modulus, the datasheets' range (docs/sources.md, PETG)."""


def _row(params, rail_width_m, ends, load, offset):
    """:func:`frame.bias_change` for one frame, or its bow and the reason it has no more."""
    f = frame.FrameParams(rail_width_m, ends=ends)
    row = {"rail_width_m": rail_width_m, "ends": ends, "bias_m": params.bias_m}
    try:
        return {**row, **frame.bias_change(params, f, load, offset)}
    except ValueError as error:  # a bow that moves a5 beyond what the mechanism model covers
        return {**row, "bow_mid_span_m": float(frame.rail_deflection_m(0.0, load, f)), "error": str(error)}


def compute() -> dict:
    design = calibrated_design()
    params, membrane = design.mechanism, design.membrane
    offset = 0.5 * design.actuator.shuttle_length_m  # links at the shuttle's corners
    inner = design.actuator.frame_length_m
    load = frame.prestress_tension_n_per_m(membrane)
    prior_load = frame.prestress_tension_n_per_m(Elastomer())

    # What the paper implies about the rail width. Its body length is below the 50 mm inner
    # frame, so it cannot be the frame's outer size; read that way the rails would be at most
    # (BL_max - 50 mm)/2 wide and bow by more than any link could span.
    speed = paper.number("speed_horizontal_paper_1hz").si
    body_lengths = [speed / rate for rate in BODY_LENGTHS_PER_S]
    width_from_body = max(0.5 * (max(body_lengths) - inner), 1e-5)
    width_from_mass = frame.rail_width_for_mass_m(
        design.bodies.robot_mass_kg,
        params,  # the drawn links: the cut part's mass
        membrane,
        inner_length_m=inner,
        shuttle_length_m=design.actuator.shuttle_length_m,
    )

    widths = (*RAIL_WIDTHS_M, width_from_mass)
    rows = [_row(params, b, ends, load, offset) for b in widths for ends in frame.END_CONDITIONS]
    other = dataclasses.replace(params, bias_m=OTHER_BIAS_M)
    rows += [_row(other, b, "clamped", load, offset) for b in widths]

    def threshold(mech, **frame_fields):
        f = frame.FrameParams(RAIL_WIDTHS_M[0], **frame_fields)
        return frame.threshold_rail_width_m(mech, f, load, offset, percent=THRESHOLD_PERCENT)

    thresholds = {
        "bias_4mm_m": threshold(params),
        "bias_4.5mm_m": threshold(other),
        **{
            f"bias_4mm_frame_modulus_{e / 1e9:g}gpa_m": threshold(params, youngs_modulus_pa=e)
            for e in FRAME_MODULI_PA
        },
    }

    # The mechanism cut stress-free at the shortened span, for contrast: its a5 barely moves.
    nominal_row = next(r for r in rows if r["rail_width_m"] == 3e-3 and r["ends"] == "clamped")
    shorter = dataclasses.replace(params, link_span_m=params.link_span_m - nominal_row["inward_m"])
    stress_free_a5_change = frame.equilibria(shorter, axial_stretch=True)["a5_m"] - nominal_row["a5_m"]

    robot = [r for r in rows if r["bias_m"] == params.bias_m and r["ends"] == "clamped"]
    in_range = [r["bias_change_percent"] for r in robot if r["rail_width_m"] in RAIL_WIDTHS_M]
    at_mass_bound = next(r for r in robot if r["rail_width_m"] == width_from_mass)["bias_change_percent"]
    include = min(*in_range, at_mass_bound) > THRESHOLD_PERCENT
    return {
        "inputs": {
            "design": "bistable_robot.calibrated_design()",
            "mechanism": dataclasses.asdict(params),
            "membrane": dataclasses.asdict(membrane),
            "frame_inner_length_m": inner,
            "frame_sheet_thickness_m": frame.FrameParams(3e-3).sheet_thickness_m,
            "frame_youngs_modulus_pa": frame.FrameParams(3e-3).youngs_modulus_pa,
            "rail_widths_m": list(RAIL_WIDTHS_M),
            "attachment_offset_m": offset,
            "axial_stretch": True,
            "threshold_percent": THRESHOLD_PERCENT,
            "bidea_mass_kg": design.bodies.robot_mass_kg,
            "petg_density_kg_per_m3": frame.PETG_DENSITY_KG_PER_M3,
            "vhb_density_kg_per_m3": frame.VHB_DENSITY_KG_PER_M3,
            "speed_m_per_s": speed,
            "body_lengths_per_s": list(BODY_LENGTHS_PER_S),
        },
        "prestress": {
            "tension_n_per_m": load,
            "stress_pa": load / membrane.prestretched_thickness_m,
            "prestretched_thickness_m": membrane.prestretched_thickness_m,
            "prior_membrane_tension_n_per_m": prior_load,
            "prior_membrane_stress_pa": prior_load / Elastomer().prestretched_thickness_m,
        },
        "rail_width_from_paper": {
            "body_length_m": body_lengths,
            "widest_rail_if_body_length_were_the_frame_m": width_from_body,
            "bow_of_that_rail_clamped_m": float(
                frame.rail_deflection_m(0.0, load, frame.FrameParams(width_from_body))
            ),
            "widest_rail_the_mass_allows_m": width_from_mass,
        },
        "rows": rows,
        "threshold_rail_width_m": thresholds,
        "stress_free_shorter_span_a5_change_m": stress_free_a5_change,
        "decision": {
            "include": include,
            "smallest_bias_change_percent_in_range": min(in_range),
            "bias_change_percent_at_mass_bound": at_mass_bound,
        },
    }


def _mm(x: float) -> str:
    return f"{x * 1e3:.3f}"


HEADER = (
    "| rail width (mm) | bow at mid-span, clamped / pinned | inward at the links | a5 shift "
    "| change of h, clamped | pinned | h = 4.5 mm, clamped |\n|---|---|---|---|---|---|---|\n"
)


def markdown(record: dict) -> str:
    """The docs paragraphs and table, from the record alone."""
    pre, paper_width = record["prestress"], record["rail_width_from_paper"]
    thr, decision = record["threshold_rail_width_m"], record["decision"]
    h = record["inputs"]["mechanism"]["bias_m"]
    robot = {(r["rail_width_m"], r["ends"]): r for r in record["rows"] if r["bias_m"] == h}
    other = {r["rail_width_m"]: r for r in record["rows"] if r["bias_m"] != h}
    bound = paper_width["widest_rail_the_mass_allows_m"]
    body = paper_width["body_length_m"][0]
    body_rail = paper_width["widest_rail_if_body_length_were_the_frame_m"]
    body_bow = paper_width["bow_of_that_rail_clamped_m"]
    at3 = robot[(3e-3, "clamped")]

    def um(x: float) -> str:
        return f"{x * 1e6:.0f} um"

    def pct(r: dict) -> str:
        return f"{r['bias_change_percent']:+.1f} %" if "error" not in r else "a5 beyond 2.5 h"

    verdict = (
        "**include it**: more than 2 % for every rail width the paper allows the robot's h = 4 mm"
        if decision["include"]
        else "**leave it out**: 2 % or less somewhere in the range (the numbers stay documented here)"
    )
    moduli = f"{_mm(thr['bias_4mm_frame_modulus_2.1gpa_m'])}-{_mm(thr['bias_4mm_frame_modulus_1.8gpa_m'])}"
    text = f"""# Frame compliance: the pre-stress bow of the PETG frame

Generated by `scripts/frame_compliance.py` from `bistable_robot.physics.frame` on the calibrated design;
every number, with its inputs, is in `frame_compliance.json`.

The membrane's pre-stress tension is N_p = {pre["tension_n_per_m"]:.1f} N/m ({pre["stress_pa"] / 1e6:.2f} MPa
through {pre["prestretched_thickness_m"] * 1e6:.1f} um, network B relaxed; the prior membrane's
{pre["prior_membrane_stress_pa"] / 1e6:.2f} MPa is "about 0.5 MPa", docs/sources.md, Elastomer (VHB 4910)).
The paper gives no rail
width. Its body length ({body * 1e3:.1f} mm, from 3.33 mm/s at 0.07 BL/s) is shorter than the 50 mm inner
frame, so it is not the frame's outer size: read that way a rail could be at most {_mm(body_rail)} mm
wide and would bow {body_bow * 1e3:.0f} mm. The Bi-DEA's 1.8 g bounds it instead: frame, shuttle, links
and membrane weigh 1.8 g with {_mm(bound)} mm rails, so the real rails are narrower (electrodes, wires
and glue weigh too). **Assumption: rail width 2-5 mm**; rigid corners (a corner of the equally loaded
square lies on its diagonal mirror line and cannot turn: clamped rails, the estimate), pinned rails
as the upper bound.

With 3 mm rails a side rail bows {um(at3["bow_mid_span_m"])} inward at mid-span; at the links
(+-{record["inputs"]["attachment_offset_m"] * 1e3:g} mm) its bow, the corner shift and the links' reaction
add up to {um(at3["inward_m"])}. The links keep their as-cut length and angle over a shorter span, so
the second stable state a5 moves out by {um(at3["bowed_a5_m"] - at3["a5_m"])}, as a rigid-frame
mechanism's would with h {at3["bias_change_m"] * 1e6:+.0f} um ({pct(at3)}); the unstable state stays at
d = h. Over 2-5 mm the change of h is {pct(robot[(5e-3, "clamped")])} to {pct(robot[(2e-3, "clamped")])}
(clamped; {decision["bias_change_percent_at_mass_bound"]:+.1f} % at the mass bound); it exceeds 2 % for
any rail narrower than {_mm(thr["bias_4mm_m"])} mm ({moduli} mm for E = 2.1-1.8 GPa;
{_mm(thr["bias_4.5mm_m"])} mm for h = 4.5 mm). Decision: {verdict}. Shortening
`MechanismParams.link_span_m` instead would model links cut stress-free at the shorter span: its a5
moves by {record["stress_free_shorter_span_a5_change_m"] * 1e6:.2f} um, nothing.

**In the model** the bow is `mechanism.frame_inward_m`, the bow at the links (the "inward at the
links" column below; `--set frame_inward_m=1.23e-4` is 3 mm rails): each link keeps its as-cut
length and clamp angles over the shorter span, solved along the whole path, so the links are
compressed at d = 0 and a1 moves below it. It is 0, a rigid frame, by default: the paper gives
no rail width, and fitted to the same data at 3-5 mm rails it changes what the model predicts
as `docs/bowed_frame/validation.md` (`scripts/bowed_frame_report.py`) shows.

Not part of the pre-stress effect, and not in the rigid-frame model either: the links' own compression
at a5 ({at3["link_push_a5_n"] * 1e3:.0f} mN each) bows 3 mm rails {um(at3["outward_bow_from_links_m"])}
outward, a compliance of the frame in series with the links. The effective link width was calibrated
on the h = 4 mm Bi-DEA stroke with a rigid frame, so it has absorbed part of both; including the bow
means recalibrating it.

{HEADER}"""
    for b in (*record["inputs"]["rail_widths_m"], bound):
        c, p = robot[(b, "clamped")], robot[(b, "pinned")]
        label = f"{b * 1e3:.2f} (mass bound)" if b == bound else f"{b * 1e3:g}"
        text += (
            f"| {label} | {um(c['bow_mid_span_m'])} / {um(p['bow_mid_span_m'])} "
            f"| {c['inward_m'] * 1e6:.1f} um | {um(c['bowed_a5_m'] - c['a5_m'])} "
            f"| {pct(c)} | {pct(p)} | {pct(other[b])} |\n"
        )
    return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output-dir", type=Path, default=Path("docs"))
    args = parser.parse_args()
    args.output_dir.mkdir(parents=True, exist_ok=True)
    record = compute()
    atomic_write(args.output_dir / "frame_compliance.json", json.dumps(record, indent=2) + "\n")
    text = markdown(record)
    atomic_write(args.output_dir / "frame_compliance.md", text)
    print(text[text.index(HEADER[:12]) :], end="")
    print(f"N_p = {record['prestress']['tension_n_per_m']:.2f} N/m; include: {record['decision']['include']}")


if __name__ == "__main__":
    main()
