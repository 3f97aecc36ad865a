"""What a design study writes: its trials as CSV, the best design as TOML, the history, the
parameters' importances and the Pareto front as figures, and a report comparing the optimum with
the base design (the paper's robot by default).

Everything is read back from the study's storage, so the outputs of a study interrupted, resumed
or run by several workers are its whole record. The figures' numbers are in ``trials.csv`` and
``importances.json`` beside them, the report's table in ``comparison.json``.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
from pathlib import Path

from bistable_robot.model.scenes import GAIT_NAMES, SETTING_NAMES
from bistable_robot.physics.gait import Gait
from bistable_robot.studies.design_checks import CHECKS
from bistable_robot.studies.design_space import FREQUENCY, OBJECTIVES, trial_overrides
from bistable_robot.studies.design_trial import LINK_WIDTH, TrialSpec, TrialTimeout, evaluate, time_limit
from bistable_robot.studies.sweep_store import cell
from bistable_robot.util.atomic import atomic_write

TRIAL_COLUMNS = ("number", "state", "feasible")
RESULT_COLUMNS = ("speed_mm_s", "speeds_mm_s", "switched", *(f"margin_{c}" for c in CHECKS))
TAIL_COLUMNS = ("reason", "failure", "run_key", "version", "wall_s")


def trial_rows(study, spec: TrialSpec) -> list[dict]:
    """One row per trial of ``study``: its state, its varied values, objectives
    (``objective_<name>``), speeds, checks' margins (SI, ``margin_<check>``), reason and key."""
    rows = []
    for trial in study.get_trials(deepcopy=False):
        attrs = trial.user_attrs
        row = {"number": trial.number, "state": trial.state.name, "feasible": bool(attrs.get("feasible"))}
        row |= {item.name: trial.params.get(item.name) for item in spec.space}
        row |= {f"objective_{o}": attrs.get("objectives", {}).get(o) for o in spec.objectives}
        speeds = attrs.get("speeds_mm_s") or []
        row |= {
            "speed_mm_s": attrs.get("speed_mm_s"),
            "speeds_mm_s": " ".join("" if s is None else repr(s) for s in speeds),
            "switched": attrs.get("switched"),
        }
        row |= {f"margin_{c}": attrs.get("margins", {}).get(c) for c in CHECKS}
        row |= {name: attrs.get(name, "") for name in TAIL_COLUMNS}
        rows.append(row)
    return rows


def columns(spec: TrialSpec) -> list[str]:
    """The header of ``trials.csv``."""
    varied = [item.name for item in spec.space]
    return [
        *TRIAL_COLUMNS,
        *varied,
        *(f"objective_{o}" for o in spec.objectives),
        *RESULT_COLUMNS,
        *TAIL_COLUMNS,
    ]


def best_and_front(rows: list[dict], spec: TrialSpec) -> tuple[dict | None, list[dict]]:
    """The best feasible trial and the Pareto front of the feasible ones (with one objective,
    the best alone). With two, the best is the front's member best in the first objective."""
    signs = [1.0 if OBJECTIVES[o].direction == "maximize" else -1.0 for o in spec.objectives]
    keys = [f"objective_{o}" for o in spec.objectives]
    feasible = [r for r in rows if r["feasible"] and all(r[k] is not None for k in keys)]
    if not feasible:
        return None, []

    def score(row):
        return [s * row[k] for s, k in zip(signs, keys, strict=True)]

    def dominated(row):
        mine = score(row)
        return any(
            all(a >= b for a, b in zip(score(o), mine, strict=True)) and score(o) != mine for o in feasible
        )

    front = sorted((r for r in feasible if not dominated(r)), key=lambda r: -score(r)[0])
    return front[0], front


def write_trials_csv(rows: list[dict], spec: TrialSpec, path: Path) -> Path:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    header = columns(spec)
    writer.writerow(header)
    for row in rows:
        writer.writerow([cell(row.get(c)) for c in header])
    atomic_write(path, buffer.getvalue())
    return path


def split_overrides(spec: TrialSpec, row: dict) -> tuple[float, dict, dict]:
    """``(frequency_hz, design changes, run overrides)`` of a trial's row: the design fields
    go to its TOML, the gait fields and settings to the command that runs it."""
    values = {item.name: row[item.name] for item in spec.space}
    frequency, overrides = trial_overrides(spec.space, values, spec.fixed)
    design_changes = {k: v for k, v in overrides.items() if k not in GAIT_NAMES and k not in SETTING_NAMES}
    run = {k: v for k, v in overrides.items() if k in GAIT_NAMES or k in SETTING_NAMES}
    return (spec.frequency_hz if frequency is None else frequency), design_changes, run


def crawl_command(spec: TrialSpec, frequency: float, run: dict, toml: str) -> str:
    """The ``bistable-robot crawl`` command that runs a trial's design and gait."""
    sets = "".join(f" --set {k}={cell(v)}" for k, v in run.items())
    return f"bistable-robot crawl --scenario {spec.scenario} --design {toml} --frequency {frequency!r}{sets}"


def write_best_toml(spec: TrialSpec, best: dict, path: Path) -> str:
    """The best trial's design as TOML (``crawl --design`` reads it), its gait in the header's
    comment as the command that runs it; returns that command."""
    frequency, design_changes, run = split_overrides(spec, best)
    design = spec.design.replace(design_changes)
    command = crawl_command(spec, frequency, run, path.name)
    aims = ", ".join(f"{o} {best['objective_' + o]:.4g} {OBJECTIVES[o].unit}" for o in spec.objectives)
    header = (
        f"# The best feasible trial ({best['number']}) of a design study on {spec.scenario}: {aims}.\n"
        f"# Its gait is not a design field; run it with:\n#   {command}\n"
    )
    atomic_write(path, header + design.to_toml())
    return command


def base_values(spec: TrialSpec) -> dict:
    """The varied fields' values in the base design and the default gait: the reference trial."""
    gait_defaults = {f.name: f.default for f in dataclasses.fields(Gait)}
    values = {}
    for item in spec.space:
        if item.key == FREQUENCY:
            values[item.name] = spec.frequency_hz
        elif item.key in GAIT_NAMES:
            values[item.name] = spec.fixed.get(item.key, gait_defaults[item.key])
        else:
            values[item.name] = spec.design.get(item.key)
    return values


def compared(spec: TrialSpec, values: dict) -> dict:
    """``nominal``: the trial of ``values`` at its drawn link width, alone (not robust); ``cut``:
    its speeds (mm/s) at the width less the cut's tolerance, at it and plus the tolerance. Each
    run within the trial's time limit; one past it gives None."""
    single = dataclasses.replace(spec, robust=None)
    tolerance = spec.design.limits.cut_tolerance_m
    varied = next((item.name for item in spec.space if item.key == LINK_WIDTH), None)
    runs = []
    for offset in (-tolerance, 0.0, tolerance):
        shifted, one = dict(values), single
        if offset and varied:
            shifted[varied] = values[varied] + offset
        elif offset:  # the fixed overrides' design fields are dotted paths (optimize's check)
            width = spec.fixed.get(LINK_WIDTH, spec.design.mechanism.link_width_m)
            one = dataclasses.replace(single, fixed={**spec.fixed, LINK_WIDTH: width + offset})
        try:
            with time_limit(spec.timeout_s):
                runs.append(evaluate(one, shifted))
        except TrialTimeout:
            runs.append(None)
    return {"nominal": runs[1], "cut": [None if r is None else r.speed_mm_s for r in runs]}


def write_outputs(
    study, spec: TrialSpec, rows: list[dict], output: Path, *, wall_s: float
) -> dict[str, Path]:
    """Write every output of ``study`` (its trials' ``rows``) into ``output`` (see the module
    docstring); returns their paths by name (``trials``, ``history``, ``importances``, ``pareto``,
    ``best``, ``report``, ``comparison``), those written."""
    from bistable_robot.studies.optimize_plots import plot_history, plot_importances, plot_pareto

    best, front = best_and_front(rows, spec)
    paths = {"trials": write_trials_csv(rows, spec, output / "trials.csv")}
    paths["history"] = plot_history(rows, spec, front, output / "history.png")
    importances = plot_importances(study, rows, spec, output / "importances.png")
    if importances is not None:
        paths["importances"] = importances
    if len(spec.objectives) == 2:
        paths["pareto"] = plot_pareto(rows, spec, front, output / "pareto.png")
    command = None
    if best is not None:
        paths["best"] = output / "best.toml"
        command = write_best_toml(spec, best, paths["best"])
    paths["report"] = output / "report.md"
    reference = compared(spec, base_values(spec))
    optimum = compared(spec, {item.name: best[item.name] for item in spec.space}) if best else None
    text = report_text(spec, rows, best, front, reference, optimum, command, wall_s)
    atomic_write(paths["report"], text)
    paths["comparison"] = output / "comparison.json"
    numbers = {"base": _comparison_numbers(spec, base_values(spec), reference)}
    numbers["optimum"] = _comparison_numbers(spec, best, optimum) if best else None
    atomic_write(paths["comparison"], json.dumps(numbers, indent=2) + "\n")
    return paths


def _comparison_numbers(spec: TrialSpec, values: dict, result: dict) -> dict:
    """The numbers of the report's table for one design: the varied fields, the speed (mm/s),
    whether it switched, every check's margin (SI) and whether it is met, and the speeds across
    the cut's tolerance."""
    nominal = result["nominal"]
    out = {"fields": {item.name: values[item.name] for item in spec.space}}
    out["speed_mm_s"] = nominal and nominal.speed_mm_s
    out["switched"] = nominal and nominal.switched
    out["margins"] = {n: m.margin for n, m in nominal.margins.items()} if nominal else None
    out["met"] = {n: m.met for n, m in nominal.margins.items()} if nominal else None
    out["feasible"] = nominal and nominal.feasible
    out["cut_speeds_mm_s"] = result["cut"]
    out["cut_offsets_m"] = [-spec.design.limits.cut_tolerance_m, 0.0, spec.design.limits.cut_tolerance_m]
    return out


def _number(value, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.{digits}g}" if isinstance(value, float) else str(value)


def report_text(spec, rows, best, front, reference, optimum, command, wall_s) -> str:
    """The Markdown report: the study, the optimum against the base design (fields, speed,
    every check's margin, the cut's sensitivity), the front and why trials were infeasible."""
    done = [r for r in rows if r["state"] in ("COMPLETE", "PRUNED")]
    failed = [r for r in rows if r["state"] == "FAIL"]
    lines = [
        f"# Design study on {spec.scenario}",
        "",
        "Objectives: "
        + ", ".join(f"{o} ({OBJECTIVES[o].direction}, {OBJECTIVES[o].unit})" for o in spec.objectives)
        + ". "
        f"Varied: {', '.join(item.describe() for item in spec.space)}."
        + (f" Fixed: {', '.join(f'{k}={cell(v)}' for k, v in spec.fixed.items())}." if spec.fixed else ""),
        f"Trials: {len(done)} finished ({sum(r['feasible'] for r in done)} feasible), {len(failed)} failed; "
        f"{wall_s:.1f} s wall for this call."
        + (f" Robust: the {spec.robust} over {spec.robust_samples} link widths." if spec.robust else "")
        + (f" Checks left out: {', '.join(spec.skip_checks)}." if spec.skip_checks else ""),
        "",
    ]
    if best is None:
        lines += ["No trial is feasible: nothing to cut. The reasons:", "", *_reasons(done), ""]
        return "\n".join(lines)
    lines += _comparison(spec, best, reference, optimum)
    lines += ["", f"Run the optimum: `{command}`", ""]
    if len(spec.objectives) == 2:
        lines += ["## Pareto front (feasible trials)", "", *_front_table(spec, front), ""]
    lines += ["## Why trials were infeasible", "", *_reasons(done), ""]
    return "\n".join(lines)


def _comparison(spec, best, reference, optimum) -> list[str]:
    """The table of the base design against the optimum."""
    base = base_values(spec)
    head = ["| | base design | optimum |", "|---|---|---|"]
    body = [
        f"| {item.name} | {_number(base[item.name], 6)} | {_number(best[item.name], 6)} |"
        for item in spec.space
    ]

    def of(result, what):
        nominal = result and result["nominal"]
        if nominal is None:
            return "-"
        if what == "speed":
            return _number(nominal.speed_mm_s)
        m = nominal.margins.get(what)
        if m is None:
            return "-"
        if m.margin is None:
            return "met" if m.met else "fails"
        return f"{_number(m.margin)}{'' if m.met else ' (fails)'}"

    body.append(f"| speed (mm/s) | {of(reference, 'speed')} | {of(optimum, 'speed')} |")
    for name, (what, unit) in CHECKS.items():
        what += " (left out of feasibility here)" if name in spec.skip_checks else ""
        body.append(
            f"| margin {name} ({unit or 'met'}): {what} | {of(reference, name)} | {of(optimum, name)} |"
        )
    tolerance = spec.design.limits.cut_tolerance_m * 1e3

    def cut(result):
        return "-" if not result else " / ".join(_number(s, 3) for s in result["cut"])

    body.append(
        f"| speed at link width -{tolerance:g} / 0 / +{tolerance:g} mm | {cut(reference)} | {cut(optimum)} |"
    )
    return ["## The optimum against the base design", "", *head, *body]


def _front_table(spec, front) -> list[str]:
    names = [item.name for item in spec.space]
    aims = " | ".join(f"{o} ({OBJECTIVES[o].unit})" for o in spec.objectives)
    head = f"| trial | {aims} | {' | '.join(names)} |"
    rule = "|---" * (1 + len(spec.objectives) + len(names)) + "|"
    body = [
        f"| {r['number']} | {' | '.join(_number(r[f'objective_{o}']) for o in spec.objectives)} | "
        f"{' | '.join(_number(r[n], 6) for n in names)} |"
        for r in front
    ]
    return [head, rule, *body]


def _reasons(done: list[dict]) -> list[str]:
    """How many infeasible trials failed each check."""
    counts = {name: sum(1 for r in done if f"{name}:" in (r["reason"] or "")) for name in CHECKS}
    shown = [f"- {name}: {count} trials ({CHECKS[name][0]})" for name, count in counts.items() if count]
    return shown or ["- none"]
