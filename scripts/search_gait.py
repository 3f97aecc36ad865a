"""Search the gait's parameters for crawl speed on the gymnasium env, with a (1+lambda) evolution strategy.

The gait is the Fig. 9c square wave (:class:`bistable_robot.physics.gait.Gait`) played by
:class:`bistable_robot.envs.reference_policy.GaitPolicy` on ``BistableRobot/HorizontalPaper-v0``
(or another scenario's id). Searched, in a unit box mapped to physical ranges:

- ``frequency_hz`` in [0.25, 2] Hz (log scale);
- ``phase_split`` in [0.2, 0.8] (fraction of the cycle in the first step);
- ``actuator_delay_s``, a fraction in [0, 0.9] of the shorter gait step (s), so every point is a
  valid gait (the gait refuses a delay as long as a step);
- ``pad_voltage_v`` in [1, 2.5] kV (2.5 kV is the env's action limit).

Speed (mm/s) is measured over whole cycles with the first left out (start-up), as
``simulate`` does; an episode runs ``max(2, round(seconds * f))`` cycles. The env's 10 ms
control period quantises the gait's switching times (a 63 ms delay would act as 70 ms),
so its numbers differ slightly from ``bistable-robot crawl``'s.

Every evaluation is appended to a JSONL file as it finishes (flushed and fsynced), so a
stopped search loses nothing; the final line and stdout carry the summary as JSON: the
reference gait's speed at 1 Hz and at 0.5 Hz, the best speed found and its parameters.

Usage::

    .venv/bin/python scripts/search_gait.py [--evaluations 40] [--workers 2] [--seed 0] \
        [-o out/search_gait.jsonl]
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import math
import multiprocessing
import os
import sys
import time
from pathlib import Path

import numpy as np

FREQUENCY_HZ = (0.25, 2.0)
PHASE_SPLIT = (0.2, 0.8)
DELAY_FRACTION = (0.0, 0.9)
PAD_VOLTAGE_V = (1000.0, 2500.0)
NAMES = ("frequency_hz", "phase_split", "actuator_delay_s", "pad_voltage_v")

_ENV = None  # one env per worker process, reused: reset() restores the whole state


def decode(x: np.ndarray) -> dict:
    """Gait parameters of a point ``x`` of the unit box [0, 1]^4."""
    x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    low, high = FREQUENCY_HZ
    frequency = float(low * (high / low) ** x[0])
    split = float(PHASE_SPLIT[0] + (PHASE_SPLIT[1] - PHASE_SPLIT[0]) * x[1])
    shorter_step_s = min(split, 1.0 - split) / frequency
    delay = float((DELAY_FRACTION[0] + (DELAY_FRACTION[1] - DELAY_FRACTION[0]) * x[2]) * shorter_step_s)
    volts = float(PAD_VOLTAGE_V[0] + (PAD_VOLTAGE_V[1] - PAD_VOLTAGE_V[0]) * x[3])
    return {
        "frequency_hz": frequency,
        "phase_split": split,
        "actuator_delay_s": delay,
        "pad_voltage_v": volts,
    }


def encode(params: dict) -> np.ndarray:
    """Inverse of :func:`decode` (clipped into the box)."""
    low, high = FREQUENCY_HZ
    f, split = params["frequency_hz"], params["phase_split"]
    shorter_step_s = min(split, 1.0 - split) / f
    return np.clip(
        [
            math.log(f / low) / math.log(high / low),
            (split - PHASE_SPLIT[0]) / (PHASE_SPLIT[1] - PHASE_SPLIT[0]),
            (params["actuator_delay_s"] / shorter_step_s - DELAY_FRACTION[0])
            / (DELAY_FRACTION[1] - DELAY_FRACTION[0]),
            (params["pad_voltage_v"] - PAD_VOLTAGE_V[0]) / (PAD_VOLTAGE_V[1] - PAD_VOLTAGE_V[0]),
        ],
        0.0,
        1.0,
    )


def evaluate(env_id: str, params: dict, seconds: float) -> dict:
    """Crawl speed (mm/s) of the gait ``params`` on ``env_id``, over whole cycles after the first.

    Runs in a worker process. Returns ``params``, ``speed_mm_s`` (None if the episode diverged
    or left the substrate, with ``error``), ``cycles``, ``simulated_s`` and ``wall_s``.
    """
    global _ENV
    import gymnasium as gym
    from bistable_robot.envs.reference_policy import GaitPolicy

    import bistable_robot  # noqa: F401  (registers the BistableRobot/ ids)
    from bistable_robot.physics.gait import Gait

    started = time.perf_counter()
    if _ENV is None or _ENV.spec.id != env_id:
        # The bare env: the episode length is set here, per gait, not by the id's 20 s TimeLimit.
        _ENV = gym.make(env_id, max_episode_seconds=None).unwrapped
    env = _ENV
    gait = Gait(**params)
    cycles = max(2, round(seconds * gait.frequency_hz))
    dt = env.unwrapped.dt
    policy = GaitPolicy(gait, dt)
    obs, info = env.reset()
    # Cycle boundaries as env steps: the frame position is read at the step nearest c T.
    ends = [round(c * gait.period_s / dt) for c in (1, cycles)]
    x_at, error = {}, None
    for step in range(1, ends[-1] + 1):
        obs, _, terminated, _, info = env.step(policy(obs))
        if terminated:
            error = info.get("error", "left the substrate")
            break
        if step in ends:
            x_at[step] = info["x_position"]
    record = {"params": params, "cycles": cycles, "simulated_s": ends[-1] * dt}
    if error is None:
        record["speed_mm_s"] = (x_at[ends[1]] - x_at[ends[0]]) * 1e3 / ((ends[1] - ends[0]) * dt)
    else:
        record |= {"speed_mm_s": None, "error": str(error)}
    record["wall_s"] = time.perf_counter() - started
    return record


class Log:
    """Append-only JSONL: one flushed, fsynced line per record, so a stopped search keeps them all."""

    def __init__(self, path: Path):
        path.parent.mkdir(parents=True, exist_ok=True)
        self.file = open(path, "a")

    def write(self, record: dict) -> None:
        self.file.write(json.dumps(record) + "\n")
        self.file.flush()
        os.fsync(self.file.fileno())

    def close(self) -> None:
        self.file.close()


def _speed(record: dict) -> float:
    return -math.inf if record["speed_mm_s"] is None else record["speed_mm_s"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="BistableRobot/HorizontalPaper-v0", help="gymnasium id")
    parser.add_argument("--evaluations", type=int, default=40, help="search evaluations (default 40)")
    parser.add_argument("--initial", type=int, default=8, help="random points before the ES (default 8)")
    parser.add_argument(
        "--offspring", type=int, default=4, help="lambda, offspring per generation (default 4)"
    )
    parser.add_argument("--sigma", type=float, default=0.2, help="initial mutation step in the unit box")
    parser.add_argument("--seconds", type=float, default=6.0, help="simulated seconds per evaluation (about)")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1), help="processes")
    parser.add_argument("--seed", type=int, default=0, help="random seed")
    parser.add_argument("-o", "--output", default="out/search_gait.jsonl", help="JSONL log (appended)")
    args = parser.parse_args(argv)
    if args.evaluations < args.initial or args.initial < 1 or args.offspring < 1 or args.workers < 1:
        parser.error("need evaluations >= initial >= 1, offspring >= 1 and workers >= 1")

    from bistable_robot import __version__
    from bistable_robot.physics.gait import Gait

    started = time.perf_counter()
    rng = np.random.default_rng(args.seed)
    log = Log(Path(args.output))
    log.write({"kind": "start", "version": __version__, "args": vars(args), "time": time.time()})
    default = Gait(frequency_hz=1.0)
    reference = {
        f: {
            "frequency_hz": f,
            "phase_split": default.phase_split,
            "actuator_delay_s": default.actuator_delay_s,
        }
        | {"pad_voltage_v": default.pad_voltage_v}
        for f in (1.0, 0.5)
    }
    # Spawned workers: each builds its env (and installs its callbacks) in a clean interpreter.
    context = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(max_workers=args.workers, mp_context=context) as pool:

        def run(batch: list[dict], kind: str, generation: int | None = None) -> list[dict]:
            futures = {pool.submit(evaluate, args.env, p, args.seconds): i for i, p in enumerate(batch)}
            records: list[dict] = [{}] * len(batch)
            for future in cf.as_completed(futures):  # logged as each finishes
                record = future.result() | {"kind": kind, "generation": generation}
                log.write(record)
                records[futures[future]] = record
            return records

        references = dict(zip(reference, run(list(reference.values()), "reference"), strict=True))
        # The start: random points, plus the 0.5 Hz reference as a known good point (already run).
        population = run([decode(rng.random(4)) for _ in range(args.initial)], "initial", 0)
        best = max([*population, references[0.5]], key=_speed)
        sigma, evaluations, generation = args.sigma, args.initial, 0
        while evaluations < args.evaluations:
            generation += 1
            n = min(args.offspring, args.evaluations - evaluations)
            parent = encode(best["params"])
            children = run(
                [decode(parent + sigma * rng.standard_normal(4)) for _ in range(n)], "es", generation
            )
            evaluations += n
            champion = max(children, key=_speed)
            # 1/5 success rule: widen the step after an improvement, narrow it after a failure.
            if _speed(champion) > _speed(best):
                best, sigma = champion, min(0.5, sigma * 1.5)
            else:
                sigma = max(0.01, sigma * 0.8)
    summary = {
        "kind": "summary",
        "env": args.env,
        "reference_speed_mm_s": {f"{f:g} Hz": references[f]["speed_mm_s"] for f in reference},
        "best_speed_mm_s": best["speed_mm_s"],
        "best_params": best["params"],
        "improvement_over_0.5_Hz_reference": (
            best["speed_mm_s"] / references[0.5]["speed_mm_s"]
            if best["speed_mm_s"] is not None and references[0.5]["speed_mm_s"]
            else None
        ),
        "evaluations": evaluations + len(reference),
        "wall_s": time.perf_counter() - started,
        "log": str(args.output),
    }
    log.write(summary)
    log.close()
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
