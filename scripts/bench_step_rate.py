"""Step rate of the crawler on each path of its actuator law, against MuJoCo alone, and the wall
time of the 14-point Fig. 11 sweep with the Python callback and with the compiled law.

Usage: .venv/bin/python scripts/bench_step_rate.py [--scenario horizontal-paper] [--steps 20000]
       [--repeats 5] [--no-sweep] [-o docs/bench_step_rate.json]

All in this one process, the paths interleaved in each repeat (min / median / max over the
repeats are reported, and each ratio is taken between medians). Every path steps the same
scene under constant controls (the push of the gait's first phase) in a bare ``mj_step`` loop:

- ``python``: the full model, the shuttle's Python callback (``settings.callback="python"``);
- ``compiled``: the same model, its compiled twin (``callback="compiled"``, bistable_robot/sim/law.c);
- ``builtin``: the same scene with ``robot_builtin.xml`` (a built-in servo on the shuttle,
  lag-free pads): built-in actuators, no callback;
- ``bare``: the full model with no callback installed (the user actuators get MuJoCo's
  defaults, gain 1 and bias 0): MuJoCo's own floor for this scene, contacts and solver included.

Then ``simulate`` (the gait, its samples and fall checks) against the bare loop of the same
model and callback: steps per second of ``simulate`` with the Simulator's construction left out.
And, with the Python callback through ``Simulator.step``, what two options of the law cost: the
membrane on the links (``membrane_on_links=True``, the 2-D table) against the default on the
actuator bench (no contacts, where the loaded robot is not thrown), and the default membrane
(its Maxwell branches) against the paper's one-branch law (``branch_count=1``).
The sweep is ``bistable-robot sweep --frequencies 0.1,0.2,0.5,0.8,1,1.5,2 --param
bias_m=0.004,0.0045`` through :func:`bistable_robot.studies.sweep.run_sweep` on two processes, into a
temporary CSV, once per callback. Prints one JSON object (and writes it with ``-o``).
"""

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import mujoco
from bistable_robot.models import MODELS_DIR

from bistable_robot.model.design import calibrated_design
from bistable_robot.model.scenes import SimSettings
from bistable_robot.physics.gait import Voltages
from bistable_robot.sim.model_builder import build_model
from bistable_robot.sim.rollout import simulate
from bistable_robot.sim.simulator import SCENARIOS, Simulator
from bistable_robot.util.atomic import atomic_write

PUSH = Voltages(sector_i=0.0, sector_ii=4000.0, outer_pads=2500.0, middle_pad=0.0)
FIG11_FREQUENCIES = [0.1, 0.2, 0.5, 0.8, 1.0, 1.5, 2.0]
FIG11_BIASES = [0.004, 0.0045]


def _loop(model: mujoco.MjModel, data: mujoco.MjData, steps: int) -> float:
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return steps / (time.perf_counter() - start)


def rate_law(scenario: str, callback: str, steps: int) -> float:
    """The full model with its law (``callback``) in a bare ``mj_step`` loop, controls set once."""
    with Simulator(scenario, callback=callback) as sim:
        assert sim.callback == callback, f"callback={callback!r} is not available here"
        sim.apply(PUSH)
        return _loop(sim.model, sim.data, steps)


def rate_bare(scenario: str, steps: int) -> float:
    """The full model with no callback installed: MuJoCo's floor for the scene."""
    with Simulator(scenario) as sim:
        sim.apply(PUSH)
        model, data = sim.model, sim.data
    return _loop(model, data, steps)  # unregistered: the slot is empty


def rate_builtin(scenario: str, steps: int) -> float:
    """The scene with built-in actuators (robot_builtin.xml), for the same design."""
    model = build_model(MODELS_DIR / SCENARIOS[scenario], calibrated_design(), SimSettings(), builtin=True)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    data.ctrl[:] = 0.0
    data.ctrl[model.actuator("shuttle").id] = 0.004
    for name in ("pad_front_adhesion", "pad_rear_adhesion"):
        data.ctrl[model.actuator(name).id] = 1.0
    return _loop(model, data, steps)


def rate_simulate(scenario: str, callback: str, cycles: int) -> float:
    """Steps per second of ``simulate`` at 1 Hz, the Simulator's construction left out."""
    start = time.perf_counter()
    Simulator(scenario, callback=callback).close()
    construction = time.perf_counter() - start
    start = time.perf_counter()
    run = simulate(scenario, frequency=1.0, cycles=cycles, callback=callback)
    elapsed = time.perf_counter() - start - construction
    return round(cycles / run.summary["timestep"]) / elapsed


def rate_simulator_step(scenario: str, steps: int, **overrides) -> float:
    """``Simulator.step`` one step at a time (controls and divergence checks every step)."""
    with Simulator(scenario, **overrides) as sim:
        start = time.perf_counter()
        for _ in range(steps):
            sim.step(PUSH)
        return steps / (time.perf_counter() - start)


def _spread(rates: list[float]) -> dict:
    return {"min": min(rates), "median": statistics.median(rates), "max": max(rates)}


def sweep_wall_s(callback: str) -> dict:
    from bistable_robot.studies.sweep import default_cycles, run_sweep

    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        rows = run_sweep(
            "horizontal-paper",
            FIG11_FREQUENCIES,
            {"bias_m": FIG11_BIASES, "callback": [callback]},
            output=Path(folder) / "fig11.csv",
            progress=False,
        )
        wall = time.perf_counter() - start
    failed = [row for row in rows if row.get("error")]
    if failed:
        raise SystemExit(f"error: {len(failed)} sweep points failed, e.g. {failed[0]['error']}")
    simulated = len(FIG11_BIASES) * sum(default_cycles(f) / f for f in FIG11_FREQUENCIES)
    return {"points": len(rows), "wall_s": wall, "simulated_s": simulated}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="horizontal-paper", choices=sorted(SCENARIOS))
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cycles", type=int, default=2, help="cycles of the simulate runs (1 Hz)")
    parser.add_argument("--no-sweep", action="store_true", help="skip the Fig. 11 sweep timing")
    parser.add_argument("-o", "--output", help="also write the JSON here")
    args = parser.parse_args()
    paths = {
        "python": lambda: rate_law(args.scenario, "python", args.steps),
        "compiled": lambda: rate_law(args.scenario, "compiled", args.steps),
        "builtin": lambda: rate_builtin(args.scenario, args.steps),
        "bare": lambda: rate_bare(args.scenario, args.steps),
        "simulate_python": lambda: rate_simulate(args.scenario, "python", args.cycles),
        "simulate_compiled": lambda: rate_simulate(args.scenario, "compiled", args.cycles),
        "step_one_branch": lambda: rate_simulator_step(args.scenario, args.steps // 2, branch_count=1),
        "step_default": lambda: rate_simulator_step(args.scenario, args.steps // 2),
        "bench_default": lambda: rate_simulator_step("bench-actuator", args.steps // 2),
        "bench_membrane_on_links": lambda: rate_simulator_step(
            "bench-actuator", args.steps // 2, membrane_on_links=True
        ),
    }
    with Simulator(args.scenario) as sim:
        timestep_s = sim.model.opt.timestep
    rates = {name: [] for name in paths}
    for _ in range(args.repeats):
        for name, measure in paths.items():
            rates[name].append(measure())
    median = {name: statistics.median(r) for name, r in rates.items()}
    result = {
        "scenario": args.scenario,
        "timestep_s": timestep_s,
        "steps": args.steps,
        "repeats": args.repeats,
        "steps_per_s": {name: _spread(r) for name, r in rates.items()},
        "ratios_of_medians": {
            "compiled_over_python": median["compiled"] / median["python"],
            "compiled_step_cost_over_builtin": median["builtin"] / median["compiled"],
            "compiled_over_bare": median["compiled"] / median["bare"],
            "python_over_bare": median["python"] / median["bare"],
            "simulate_python_over_loop_python": median["simulate_python"] / median["python"],
            "simulate_compiled_over_loop_compiled": median["simulate_compiled"] / median["compiled"],
            "default_membrane_over_one_branch": median["step_default"] / median["step_one_branch"],
            "membrane_on_links_over_default": median["bench_membrane_on_links"] / median["bench_default"],
        },
    }
    if not args.no_sweep:
        result["fig11_sweep"] = {callback: sweep_wall_s(callback) for callback in ("python", "compiled")}
        sweep = result["fig11_sweep"]
        result["ratios_of_medians"]["sweep_python_over_compiled_wall"] = (
            sweep["python"]["wall_s"] / sweep["compiled"]["wall_s"]
        )
    text = json.dumps(result, indent=2)
    if args.output:
        atomic_write(args.output, text + "\n")
    print(text)


if __name__ == "__main__":
    main()
