"""Start-up time of the crawl command: from process start to its first physics step.

Usage: .venv/bin/python scripts/bench_startup.py [--repeat 5] [--scenario horizontal-paper]
       [--as-is]

Each sample is a fresh Python process started by this one, which passes its ``time.time()``
just before the start; the child runs ``bistable-robot crawl --scenario S --frequency 1
--cycles 2 --no-progress`` through :func:`bistable_robot.cli.main` with ``mujoco.mj_step``
replaced by a function whose first call writes ``time.time()`` and ends the process (the
stepping that follows is not start-up; a command that never calls ``mujoco.mj_step`` fails the
sample). So a sample is interpreter start, every import, argument parsing,
the design, the links' table and equilibria, the MuJoCo model and its reset: all the command
does before its first ``mj_step``. The replacement is put in as ``mujoco`` is imported (an
import hook), so the command imports what it imports in its own order, as it does when run.

Cold: every sample with its own empty table cache (``BISTABLE_ROBOT_CACHE`` a new empty
folder); warm: one cache filled by a run that is not counted. ``import``: a child that only
runs ``import bistable_robot.sim.simulator``, timed the same way. Prints one JSON object of
seconds, each ``{"min", "median", "max"}``.

Python's bytecode is cached as an installed package has it: the children write and read
theirs in a temporary ``PYTHONPYCACHEPREFIX`` (filled by the uncounted run), also where
``PYTHONDONTWRITEBYTECODE`` is set, which would compile every module of the package from
source at every start (0.1-0.2 s); ``--as-is`` keeps this environment's setting instead.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from bistable_robot.util import gl_backend
from bistable_robot.util.disk_cache import CACHE_ENV

CRAWL = """
import importlib.abc, importlib.machinery, os, sys, time
start, out = float(sys.argv[1]), sys.argv[2]

def first_step(*args):
    with open(out, "w") as f:
        f.write(repr(time.time() - start))
    os._exit(0)

class StepHook(importlib.abc.MetaPathFinder):
    # mj_step is replaced as mujoco is imported, by whom and when the command chooses: its own
    # imports run in its own order (the CLI sets MUJOCO_GL before anything imports mujoco).
    def find_spec(self, name, path=None, target=None):
        if name != "mujoco":
            return None
        sys.meta_path.remove(self)
        spec = importlib.machinery.PathFinder.find_spec(name, path)
        run = spec.loader.exec_module
        def exec_module(module):
            run(module)
            module.mj_step = first_step
        spec.loader.exec_module = exec_module
        return spec

sys.meta_path.insert(0, StepHook())
import bistable_robot.cli as cli
cli.main(sys.argv[3:])
sys.exit("no physics step was taken")
"""

IMPORT = """
import sys, time
start, out = float(sys.argv[1]), sys.argv[2]
import bistable_robot.sim.simulator
with open(out, "w") as f:
    f.write(repr(time.time() - start))
"""


def _sample(code: str, args: list[str], cache: str, bytecode: str | None) -> float:
    """Seconds (wall) from just before the child's start to the moment ``code`` records, with
    the table cache ``cache`` and the bytecode kept in ``bytecode`` (None: as this process)."""
    env = {**os.environ, CACHE_ENV: cache}
    if gl_backend._SET_AT_IMPORT is not None:  # this process's own import set it: not the user's
        env.pop("MUJOCO_GL", None)
    if bytecode is not None:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = bytecode
    with tempfile.TemporaryDirectory() as folder:
        out = os.path.join(folder, "seconds")
        start = time.time()
        subprocess.run([sys.executable, "-c", code, repr(start), out, *args], env=env, check=True)
        with open(out) as f:
            return float(f.read())


def _stats(values: list[float]) -> dict:
    return {"min": min(values), "median": statistics.median(values), "max": max(values)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="samples of each kind")
    parser.add_argument("--scenario", default="horizontal-paper")
    parser.add_argument("--as-is", action="store_true", help="keep this environment's bytecode setting")
    args = parser.parse_args()
    command = ["crawl", "--scenario", args.scenario, "--frequency", "1", "--cycles", "2", "--no-progress"]
    result = {
        "command": "bistable-robot " + " ".join(command),
        "repeat": args.repeat,
        "bytecode": "as this environment" if args.as_is else "cached (PYTHONPYCACHEPREFIX)",
    }
    with tempfile.TemporaryDirectory() as root:
        cold, warm, imports = [], [], []
        warm_cache, bytecode = os.path.join(root, "warm"), None if args.as_is else os.path.join(root, "pyc")
        _sample(CRAWL, command, warm_cache, bytecode)  # fills the caches; not counted
        _sample(IMPORT, [], warm_cache, bytecode)
        for k in range(args.repeat):  # interleaved, so a busy spell of the machine hits all three
            cold.append(_sample(CRAWL, command, os.path.join(root, f"cold-{k}"), bytecode))
            warm.append(_sample(CRAWL, command, warm_cache, bytecode))
            imports.append(_sample(IMPORT, [], warm_cache, bytecode))
    result |= {"cold_s": _stats(cold), "warm_s": _stats(warm), "import_simulator_s": _stats(imports)}
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
