"""The figures of a design study: its history, the parameters' importances and the Pareto front.

Each reads the trials' rows (:func:`~bistable_robot.studies.optimize_report.trial_rows`, the
numbers of ``trials.csv``); the importances are optuna's PED-ANOVA (no model to fit, so no
scikit-learn) over the feasible trials, written
to ``importances.json`` beside their figure.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

from bistable_robot.studies.design_space import OBJECTIVES
from bistable_robot.util.atomic import atomic_write


def _figure(size=(5.0, 3.6)):
    # Figure + Agg canvas rather than pyplot: no global backend state, safe in any process.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=size, dpi=150, layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def _label(name: str) -> str:
    objective = OBJECTIVES[name]
    return f"{objective.description} ({objective.unit})"


def plot_history(rows: list[dict], spec, front: list[dict], path: Path) -> Path:
    """The first objective of every trial by trial number (feasible dots, infeasible crosses,
    failed trials as red marks on the axis) and the best feasible so far."""
    figure = _figure()
    ax = figure.add_subplot()
    name = spec.objectives[0]
    key, sign = f"objective_{name}", 1.0 if OBJECTIVES[name].direction == "maximize" else -1.0
    done = [r for r in rows if r.get(key) is not None]
    feasible = [r for r in done if r["feasible"]]
    infeasible = [r for r in done if not r["feasible"]]
    ax.plot([r["number"] for r in feasible], [r[key] for r in feasible], "o", ms=4, label="feasible")
    ax.plot([r["number"] for r in infeasible], [r[key] for r in infeasible], "x", color="0.6", ms=4,
            label="infeasible")  # fmt: skip
    failed = [r["number"] for r in rows if r["state"] == "FAIL"]
    if failed:
        ax.plot(failed, [0.0] * len(failed), "|", color="red", ms=10, clip_on=False,
                transform=ax.get_xaxis_transform(), label="failed")  # fmt: skip
    best, xs, ys = None, [], []
    for r in sorted(feasible, key=lambda r: r["number"]):
        if best is None or sign * r[key] > sign * best:
            best = r[key]
        xs.append(r["number"])
        ys.append(best)
    if xs:
        ax.step(xs, ys, where="post", color="black", lw=1.2, label="best feasible so far")
    ax.set_xlabel("trial")
    ax.set_ylabel(_label(name))
    ax.set_title(f"{spec.scenario}: optimisation history", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    atomic_write(path, lambda tmp: figure.savefig(tmp, format="png"))
    return path


def importances(study, rows: list[dict], spec) -> dict[str, dict[str, float]] | None:
    """``{objective: {parameter: importance}}`` by optuna's PED-ANOVA over the feasible trials;
    None with fewer than two feasible trials or a single varied field."""
    import optuna

    numbers = {
        r["number"]
        for r in rows
        if r["feasible"] and all(r[f"objective_{o}"] is not None for o in spec.objectives)
    }
    if len(numbers) < 2 or len(spec.space) < 2:
        return None
    trials = [t for t in study.get_trials(deepcopy=False) if t.number in numbers]
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name in spec.objectives:
            study_of = optuna.create_study(direction=OBJECTIVES[name].direction)
            for t in trials:
                value = t.user_attrs["objectives"][name]
                study_of.add_trial(
                    optuna.trial.create_trial(params=t.params, distributions=t.distributions, value=value)
                )
            found = optuna.importance.get_param_importances(
                study_of, evaluator=optuna.importance.PedAnovaImportanceEvaluator()
            )
            out[name] = {k: float(v) for k, v in found.items()}
    return out


def plot_importances(study, rows: list[dict], spec, path: Path) -> Path | None:
    """A bar chart of :func:`importances` and its numbers in ``importances.json``; None where
    there are none."""
    found = importances(study, rows, spec)
    if found is None:
        return None
    atomic_write(path.with_suffix(".json"), json.dumps(found, indent=2) + "\n")
    figure = _figure((5.0, 1.2 + 0.35 * len(spec.space) * len(found)))
    ax = figure.add_subplot()
    names = [item.name for item in spec.space]
    height = 0.8 / len(found)
    for i, (objective, values) in enumerate(found.items()):
        places = [j + i * height for j in range(len(names))]
        ax.barh(places, [values.get(n, 0.0) for n in names], height=height, label=_label(objective))
    ax.set_yticks([j + 0.4 - height / 2 for j in range(len(names))], names, fontsize=8)
    ax.set_xlabel("importance (PED-ANOVA, feasible trials)")
    ax.set_title(f"{spec.scenario}: what the objective depends on", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, axis="x", alpha=0.3)
    atomic_write(path, lambda tmp: figure.savefig(tmp, format="png"))
    return path


def plot_pareto(rows: list[dict], spec, front: list[dict], path: Path) -> Path:
    """The two objectives of every finished trial, the feasible front joined."""
    figure = _figure()
    ax = figure.add_subplot()
    first, second = (f"objective_{o}" for o in spec.objectives)
    done = [r for r in rows if r.get(first) is not None and r.get(second) is not None]
    for feasible, style in ((True, dict(marker="o", color="C0", label="feasible")),
                            (False, dict(marker="x", color="0.6", label="infeasible"))):  # fmt: skip
        chosen = [r for r in done if r["feasible"] == feasible]
        ax.plot([r[first] for r in chosen], [r[second] for r in chosen], linestyle="", ms=4, **style)
    ordered = sorted(front, key=lambda r: r[first])
    ax.plot(
        [r[first] for r in ordered],
        [r[second] for r in ordered],
        "-s",
        color="C3",
        ms=5,
        label="Pareto front",
    )
    ax.set_xlabel(_label(spec.objectives[0]))
    ax.set_ylabel(_label(spec.objectives[1]))
    ax.set_title(f"{spec.scenario}: Pareto front", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    atomic_write(path, lambda tmp: figure.savefig(tmp, format="png"))
    return path
