"""Design optimisation: an optuna study over design and gait fields, under the physics' checks,
resumable and parallel, from which the robot to cut is written.

A study (:func:`optimize`) samples the varied fields (:mod:`bistable_robot.studies.design_space`),
runs and checks each trial (:mod:`bistable_robot.studies.design_trial`) and keeps every trial in
an optuna storage: a SQLite file beside the outputs by default, or any URL optuna takes (a
database server lets several machines work on one study). Each trial's record carries its run
key (:func:`~bistable_robot.studies.sweep_store.run_key`: the design, the settings, the code's
digest, as a sweep row's), its objectives, every check's margin and, where it failed a check,
the reason; an infeasible trial is kept and never reported as best.

Samplers: TPE by default, for one objective or two (it takes the checks as constraints and
learns from tens of trials, where NSGA-II needs generations of tens); ``nsga2`` (population
:func:`nsga2_population`) and ``cmaes`` (one objective; it has no constraints, so an infeasible
trial is told to it as pruned and it learns from the feasible ones) on request.

Resuming: the study's key (:func:`study_key`: scene, objectives, ranges, fixed overrides, base
design, cycles, robustness, package version and code digest) is stored with it. A rerun with the
same storage and study name continues it up to ``trials``; a study of the same name made by other
inputs or other code is refused, never mixed. ``trials`` counts the trials that finished
(feasible, infeasible, or failed with a reason such as a timeout), not those interrupted.

Parallel: ``workers`` processes on the one storage, each with its own share of the trials and its
own sampler seed (``seed + i``); the storage gives each trial a unique number, so the study holds
the union of their trials. Several machines on one database server each run the same command: a
worker stops once the study holds ``trials`` (:func:`_stop_at`). The same seed with one worker
gives the same trials. Ctrl-C stops every worker; the trials they were running are marked failed
("interrupted") and do not count, so a rerun runs them again.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import signal
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

from bistable_robot.model.design import RobotDesign, calibrated_design
from bistable_robot.model.scenes import GAIT_NAMES, SCENARIOS, SETTING_NAMES, unknown_name
from bistable_robot.studies.design_checks import CHECKS
from bistable_robot.studies.design_space import OBJECTIVES, checked_objectives, checked_space
from bistable_robot.studies.design_trial import ROBUST_MODES, TrialSpec, TrialTimeout, evaluate, time_limit
from bistable_robot.studies.sweep_store import value_key
from bistable_robot.util.atomic import check_writable
from bistable_robot.util.errors import NoSwitchWarning

SAMPLERS = ("tpe", "cmaes", "nsga2")
DEFAULT_SAMPLER = "tpe"
INTERRUPTED = "interrupted"
"""The ``failure`` of a trial stopped by Ctrl-C: it does not count toward ``trials``."""
STORAGE_FILE = "study.db"
SQLITE_TIMEOUT_S = 60.0
"""How long a worker waits for another's write to the SQLite file before it gives up."""
HEARTBEAT_S = 30
"""A running trial's heartbeat (s); one silent for :data:`GRACE_S` is failed (its worker died)."""
GRACE_S = 120
RESUME_SEED_STEP = 1_000_003
"""A continued study's samplers take ``seed + RESUME_SEED_STEP * (trials it holds)``."""


STOP_WAIT_S = 30.0
"""How long a stopped worker process has to mark its trial interrupted before it is killed."""
_STOPPED: list[bool] = []
"""Set once Ctrl-C (or, in a worker, SIGTERM) has come: see :func:`_interrupt`."""


def _interrupt(signum, frame):
    """Ctrl-C's handler while a study runs here. It raises KeyboardInterrupt, as Python's does,
    and remembers it: one raised inside a callback that C code made (ctypes, MuJoCo's) is
    swallowed there, so the objective looks again before and after every trial."""
    _STOPPED.append(True)
    raise KeyboardInterrupt


class TrialFailed(Exception):
    """A trial that failed outside the physics' checks (its time limit, an error): recorded as
    failed with the reason, and the study goes on."""


def study_key(spec: TrialSpec) -> str:
    """16 hex digits naming every input that changes a study's trials (see the module docstring);
    the sampler, its seed and the time limit change which trials run, not what a trial gives."""
    from bistable_robot.util.provenance import package_digest, package_version

    inputs = {
        "scenario": spec.scenario,
        "objectives": list(spec.objectives),
        "space": [item.describe() for item in spec.space],
        "fixed": {name: value_key(value) for name, value in sorted(spec.fixed.items())},
        "design_sha256": spec.design.digest,
        "frequency_hz": value_key(spec.frequency_hz),
        "cycles": spec.cycles,
        "robust": [spec.robust, spec.robust_samples] if spec.robust else None,
        "skip_checks": sorted(spec.skip_checks),
        "version": package_version(),
        "code_sha256": package_digest(),
    }
    return hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()[:16]


def nsga2_population(trials: int) -> int:
    """NSGA-II's population: a fifth of the trials, between 10 and 50 (optuna's default)."""
    return min(50, max(10, trials // 5))


def make_sampler(name: str, seed: int | None, objectives: int, trials: int):
    """The optuna sampler ``name`` (:data:`SAMPLERS`), seeded. TPE and NSGA-II read each trial's
    checks as its constraints (``Trial.set_constraint``, one per check: at most 0 is met)."""
    import optuna

    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed, multivariate=True)
    if name == "nsga2":
        return optuna.samplers.NSGAIISampler(seed=seed, population_size=nsga2_population(trials))
    return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)


def open_storage(url: str):
    """The optuna storage at ``url``; a SQLite file waits :data:`SQLITE_TIMEOUT_S` for a lock.

    Raises:
        ValueError: optuna cannot open it (one line).
    """
    import optuna

    engine = {"connect_args": {"timeout": SQLITE_TIMEOUT_S}} if url.startswith("sqlite") else None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)  # the heartbeat's notice
            return optuna.storages.RDBStorage(
                url, engine_kwargs=engine, heartbeat_interval=HEARTBEAT_S, grace_period=GRACE_S
            )
    except Exception as error:  # sqlalchemy's and optuna's own errors: bad input, before any trial
        raise ValueError(
            f"--storage {url!r}: optuna cannot open it: {' '.join(str(error).split())}"
        ) from None


def open_study(spec: TrialSpec, storage, name: str, sampler):
    """The study ``name`` in ``storage``: created with ``spec``'s key, or loaded if its key is ``spec``'s.

    Raises:
        ValueError: A study of that name was made by other inputs or other code.
    """
    import optuna

    directions = [OBJECTIVES[o].direction for o in spec.objectives]
    study = optuna.create_study(
        storage=storage, study_name=name, directions=directions, sampler=sampler, load_if_exists=True
    )
    key = study_key(spec)
    stored = study.user_attrs.get("inputs_key")
    if stored is None:
        study.set_user_attr("inputs_key", key)
        study.set_user_attr("objectives", list(spec.objectives))
        study.set_user_attr("space", [item.describe() for item in spec.space])
    elif stored != key:
        raise ValueError(
            f"--study {name!r} in this storage was made by other inputs or other code (its key "
            f"{stored}, this study's {key}): give another --study or --storage"
        )
    return study


def counted(study) -> int:
    """Trials that count toward ``trials``: finished ones, and failures but the interrupted."""
    from optuna.trial import TrialState

    done = (TrialState.COMPLETE, TrialState.PRUNED)
    return sum(
        1
        for t in study.get_trials(deepcopy=False)
        if t.state in done
        or (t.state == TrialState.FAIL and t.user_attrs.get("failure") not in (None, INTERRUPTED))
    )


def objective_of(spec: TrialSpec, sampler: str):
    """The optuna objective of ``spec``: samples the space, evaluates within the time limit, and
    records the trial (see :func:`_record`)."""
    import optuna

    def objective(trial):
        if _STOPPED:
            raise KeyboardInterrupt
        values = {}
        for item in spec.space:
            suggest = trial.suggest_int if item.integer else trial.suggest_float
            values[item.name] = suggest(item.name, item.low, item.high, log=item.log)
        try:
            with time_limit(spec.timeout_s):
                result = evaluate(spec, values)
            if _STOPPED:  # pressed during the trial, the exception swallowed on its way
                raise KeyboardInterrupt
        except KeyboardInterrupt:
            trial.set_user_attr("failure", INTERRUPTED)
            raise
        except TrialTimeout as error:
            trial.set_user_attr("failure", str(error))
            raise TrialFailed(str(error)) from None
        except Exception as error:  # recorded with its reason; the study goes on
            reason = f"{type(error).__name__}: {' '.join(str(error).split())}"
            trial.set_user_attr("failure", reason)
            raise TrialFailed(reason) from None
        _record(trial, result)
        if sampler == "cmaes" and not result.feasible:
            raise optuna.TrialPruned(result.reason)
        # An objective with no value (the run refused or fell) is infeasible; the sampler needs a number.
        values_out = [0.0 if result.objectives[o] is None else result.objectives[o] for o in spec.objectives]
        return values_out[0] if len(values_out) == 1 else values_out

    return objective


def _record(trial, result) -> None:
    """The trial's user attributes: its key, objectives, speeds, checks and reason."""
    from bistable_robot.util.provenance import package_version

    trial.set_user_attr("run_key", result.run_key)
    trial.set_user_attr("version", package_version())
    trial.set_user_attr("objectives", result.objectives)
    trial.set_user_attr("speed_mm_s", result.speed_mm_s)
    trial.set_user_attr("speeds_mm_s", result.speeds_mm_s)
    trial.set_user_attr("switched", result.switched)
    trial.set_user_attr("margins", {n: m.margin for n, m in result.margins.items()})
    for name in CHECKS:
        if result.counts(name):  # a check left out is kept in the margins, not given to the sampler
            trial.set_constraint(name, result.margins[name].violation)
    trial.set_user_attr("feasible", result.feasible)
    trial.set_user_attr("reason", result.reason)
    trial.set_user_attr("wall_s", result.wall_s)


def run_worker(spec: TrialSpec, url: str, name: str, sampler: str, seed: int | None, trials: int, total: int,
               progress: bool = False) -> None:  # fmt: skip
    """Run ``trials`` trials of the study ``name`` at ``url`` in this process (a worker's job)."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.ERROR)  # a failed trial's traceback: its reason is kept
    _STOPPED.clear()
    main = threading.current_thread() is threading.main_thread()
    ours = main and signal.getsignal(signal.SIGINT) is signal.default_int_handler
    previous = signal.signal(signal.SIGINT, _interrupt) if ours else None
    try:
        _optimize_here(spec, url, name, sampler, seed, trials, total, progress)
    finally:
        if ours:
            signal.signal(signal.SIGINT, previous)


def _optimize_here(spec, url, name, sampler, seed, trials, total, progress) -> None:
    """:func:`run_worker`'s study, under its signal handlers."""
    import optuna

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        # A run that does not switch says so in its record (switched); a warning per trial is noise.
        warnings.simplefilter("ignore", NoSwitchWarning)
        made = make_sampler(sampler, seed, len(spec.objectives), total)
        study = open_study(spec, open_storage(url), name, made)
        study.optimize(
            objective_of(spec, sampler),
            n_trials=trials,
            catch=(TrialFailed,),
            callbacks=[_stop_at(total)],
            show_progress_bar=progress,
        )


def _stop_at(total: int):
    """An optuna callback: stop this worker once the study holds ``total`` trials, however many
    processes or machines made them (one machine's workers split its share exactly; workers on
    several machines, each given the same ``total``, stop together, within one trial each)."""

    def stop(study, trial) -> None:
        if counted(study) >= total:
            study.stop()

    return stop


def _worker_main(*args) -> None:
    """A worker process: Ctrl-C is the parent's to handle; SIGTERM (the parent stopping it) is
    an interruption, so that its running trial is marked failed ("interrupted")."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        run_worker(*args)
    except KeyboardInterrupt:
        raise SystemExit(130) from None


def run_workers(spec: TrialSpec, url: str, name: str, sampler: str, seed: int | None, shares: list[int],
                total: int) -> None:  # fmt: skip
    """Run the shares of trials in as many spawned processes; Ctrl-C stops them all.

    Raises:
        RuntimeError: A worker exited with an error (its trials so far are kept).
    """
    context = multiprocessing.get_context("spawn")
    processes = [
        context.Process(
            target=_worker_main, args=(spec, url, name, sampler, None if seed is None else seed + i, n, total)
        )
        for i, n in enumerate(shares)
    ]
    for process in processes:
        process.start()
    try:
        for process in processes:
            process.join()
    except BaseException:
        for process in processes:
            process.terminate()  # SIGTERM: each marks its running trial interrupted
        for process in processes:
            process.join(STOP_WAIT_S)
            if process.is_alive():  # its trial stays running until its heartbeat fails it
                process.kill()
                process.join()
        raise
    bad = [p.exitcode for p in processes if p.exitcode != 0]
    if bad:
        raise RuntimeError(f"{len(bad)} of {len(processes)} optimiser workers failed (exit codes {bad})")


@dataclass(frozen=True)
class OptimizeResult:
    """What a study did: its name, storage, how many trials ran now and in all, which failed,
    the best (feasible) trial's row and the Pareto front's rows, and the files written."""

    study: str
    storage: str
    ran: int
    total: int
    failed: int
    best: dict | None
    front: list[dict]
    rows: list[dict]
    wall_s: float
    paths: dict[str, Path]
    spec: TrialSpec

    def best_run(self) -> tuple[float, RobotDesign, dict] | None:
        """``(frequency_hz, design, overrides)`` of the best trial's run (gait fields and settings
        as overrides), or None without a feasible trial."""
        from bistable_robot.studies.optimize_report import split_overrides

        if self.best is None:
            return None
        frequency, design_changes, run = split_overrides(self.spec, self.best)
        return frequency, self.spec.design.replace(design_changes), run


def optimize(
    scenario: str,
    *,
    vary: dict,
    output,
    objectives="speed",
    fixed: dict | None = None,
    design: RobotDesign | None = None,
    frequency_hz: float = 1.0,
    trials: int = 50,
    seed: int | None = 0,
    sampler: str | None = None,
    storage: str | None = None,
    study: str | None = None,
    workers: int = 1,
    cycles: int | str = "auto",
    robust: str | None = None,
    robust_samples: int = 3,
    trial_timeout_s: float | None = 120.0,
    skip_checks=(),
    progress: bool = False,
    report: bool = True,
) -> OptimizeResult:
    """Optimise ``vary`` on ``scenario`` for ``objectives``; write the study's outputs into ``output``.

    Args:
        scenario: A name of :data:`~bistable_robot.model.scenes.SCENARIOS`.
        vary: ``{field: (low, high)}`` or ``(low, high, "log")``, SI (see
            :func:`~bistable_robot.studies.design_space.checked_space`).
        output: The folder of the outputs (created; its parent must exist).
        objectives: One name of :data:`~bistable_robot.studies.design_space.OBJECTIVES`, or two
            (a list, or comma-separated) for a Pareto front.
        fixed: Overrides every trial shares (``--set``).
        design: The base design (default the calibrated one), the report's reference.
        frequency_hz: The gait frequency (Hz) where it is not varied.
        trials: The trials the study holds when done (it continues a stored one up to this).
        seed: The samplers' seed (worker ``i`` takes ``seed + i``); None: random.
        sampler: ``"tpe"`` (default), ``"nsga2"`` or ``"cmaes"`` (one objective).
        storage, study: An optuna storage URL (default ``sqlite:///<output>/study.db``) and the
            study's name (default ``<scenario>-<objectives>``).
        workers: Processes on the one storage (1: this process).
        cycles: Cycles per run (>= 2) or ``"auto"``, as a sweep's.
        robust, robust_samples: None, ``"mean"`` or ``"worst"`` over the cut's tolerance in link
            width, at ``robust_samples`` widths (>= 2).
        trial_timeout_s: A trial's most wall time (s; None: none): past it the trial fails.
        skip_checks: Names of :data:`~bistable_robot.studies.design_checks.CHECKS` that do not
            decide feasibility (``("snaps",)`` for gaits that walk on the half-stroke).
        progress: optuna's progress bar (one worker).
        report: Write the outputs (:func:`~bistable_robot.studies.optimize_report.write_outputs`);
            without, only the storage holds the study.

    Raises:
        ValueError: Bad input (one line, before any trial runs), or a stored study of that name
            made by other inputs or code.
        KeyboardInterrupt: Ctrl-C; every finished trial is in the storage (rerun to continue).
    """
    import optuna

    started = time.perf_counter()
    spec, sampler = _checked_spec(locals())
    optuna.logging.set_verbosity(optuna.logging.WARNING)  # not a line per study made or trial run
    output = Path(output)
    check_writable(output, "-o", make_folders=True, folder=True)
    if storage is not None:
        open_storage(storage)  # a storage optuna cannot open is bad input: nothing written yet
    output.mkdir(parents=True, exist_ok=True)
    url = storage or f"sqlite:///{(output / STORAGE_FILE).resolve()}"
    name = study or f"{scenario}-{'-'.join(spec.objectives)}"
    before = _continue(spec, url, name, sampler, seed, trials, workers, progress)
    return _finished(spec, url, name, output if report else None, before, started)


def _finished(spec: TrialSpec, url: str, name: str, output: Path | None, before: int, started: float):
    """The :class:`OptimizeResult` of the study ``name`` at ``url``, its outputs written into
    ``output`` (None: none)."""
    from bistable_robot.studies.optimize_report import best_and_front, trial_rows, write_outputs

    stored = open_study(spec, open_storage(url), name, None)
    rows = trial_rows(stored, spec)
    best, front = best_and_front(rows, spec)
    paths = {}
    if output is not None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NoSwitchWarning)
            paths = write_outputs(stored, spec, rows, output, wall_s=time.perf_counter() - started)
    return OptimizeResult(
        study=name,
        storage=url,
        ran=counted(stored) - before,
        total=counted(stored),
        failed=sum(1 for r in rows if r["state"] == "FAIL" and r["failure"] != INTERRUPTED),
        best=best,
        front=front,
        rows=rows,
        wall_s=time.perf_counter() - started,
        paths=paths,
        spec=spec,
    )


def _continue(spec: TrialSpec, url: str, name: str, sampler: str, seed, trials: int, workers: int,
              progress: bool) -> int:  # fmt: skip
    """Run the study ``name`` at ``url`` until it holds ``trials`` (:func:`counted`), on
    ``workers`` processes; returns how many it held before."""
    stored = open_study(spec, open_storage(url), name, None)
    before = counted(stored)
    remaining = max(0, trials - before)
    # A continued study seeds its samplers afresh, or they would draw the trials it has again.
    seed = None if seed is None else seed + RESUME_SEED_STEP * len(stored.get_trials(deepcopy=False))
    if remaining and workers == 1:
        run_worker(spec, url, name, sampler, seed, remaining, trials, progress)
    elif remaining:
        shares = [remaining // workers + (1 if i < remaining % workers else 0) for i in range(workers)]
        run_workers(spec, url, name, sampler, seed, [s for s in shares if s], trials)
    return before


def _dotted(name: str) -> str:
    """An override's name with a design field's leaf name as its dotted path (others as given)."""
    if name in GAIT_NAMES or name in SETTING_NAMES:
        return name
    return RobotDesign.resolve(name)


def _checked_spec(given: dict) -> tuple[TrialSpec, str]:
    """The study's :class:`TrialSpec` and sampler from :func:`optimize`'s arguments, every one checked."""
    scenario = given["scenario"]
    if scenario not in SCENARIOS:
        raise unknown_name("scenario", scenario, SCENARIOS)
    objectives = checked_objectives(given["objectives"], scenario)
    sampler = given["sampler"] or DEFAULT_SAMPLER
    if sampler not in SAMPLERS:
        raise unknown_name("sampler", sampler, SAMPLERS)
    if sampler == "cmaes" and len(objectives) > 1:
        raise ValueError("sampler='cmaes' optimises one objective; use tpe or nsga2 for two")
    for name, low in (("trials", 1), ("workers", 1), ("robust_samples", 2)):
        value = given[name]
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{name}={value!r} must be an integer >= {low}")
    if given["robust"] is not None and given["robust"] not in ROBUST_MODES:
        raise unknown_name("robust", given["robust"], ROBUST_MODES)
    timeout = given["trial_timeout_s"]
    if timeout is not None and not (isinstance(timeout, int | float) and timeout > 0):
        raise ValueError(f"trial_timeout_s={timeout!r} must be a number of seconds > 0, or None")
    cycles = given["cycles"]
    if cycles != "auto" and (isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 2):
        raise ValueError(f"cycles={cycles!r} must be an integer >= 2 or 'auto'")
    skip = given["skip_checks"]
    skip = (skip,) if isinstance(skip, str) else tuple(skip or ())
    for name in skip:
        if name not in CHECKS:
            raise unknown_name("skip_checks", name, CHECKS)
    design = calibrated_design() if given["design"] is None else given["design"]
    fixed = {_dotted(name): value for name, value in (given["fixed"] or {}).items()}
    space = checked_space(
        scenario, given["vary"], design=design, fixed=fixed, frequency_hz=given["frequency_hz"]
    )
    spec = TrialSpec(
        scenario=scenario,
        objectives=tuple(o.name for o in objectives),
        space=space,
        fixed=fixed,
        design=design,
        frequency_hz=float(given["frequency_hz"]),
        cycles=cycles,
        robust=given["robust"],
        robust_samples=given["robust_samples"],
        timeout_s=None if timeout is None else float(timeout),
        skip_checks=tuple(sorted(set(skip))),
    )
    return spec, sampler
