"""CLI reliability: resume keyed by every input, failures that exit non-zero, JSON alone on
stdout, output paths checked before any work, no silently dropped list elements, and Ctrl-C
that ends in one line, exit 130, no lost rows and no leftover processes.

Where a test needs results rather than physics, :func:`bistable_robot.sim.rollout.simulate` or
:func:`bistable_robot.studies.validation.validate` is replaced by a canned answer (it tests the
plumbing); the sweep points that do run are 1-2 Hz with 2 cycles (about 1 s of wall time).
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from bistable_robot.cli import EXIT_FAILED, main
from bistable_robot.model.design import calibrated_design
from bistable_robot.studies import sweep as sw
from bistable_robot.studies import sweep_store as store
from bistable_robot.studies import validation
from bistable_robot.studies.sweep_plot import plot_data
from bistable_robot.util import atomic
from bistable_robot.util.atomic import atomic_write

HP = "horizontal-paper"
CLI = [sys.executable, "-m", "bistable_robot.cli"]


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    """``main(argv)``'s exit code (argparse's SystemExit included), stdout and stderr."""
    try:
        code = main(argv)
    except SystemExit as exit_:
        code = exit_.code
    out, err = capsys.readouterr()
    return code, out, err


def _snapshot(root: Path) -> dict[str, tuple]:
    """Every path under ``root`` with its mtime (ns) and content: to show nothing was written."""
    return {
        str(p.relative_to(root)): (p.stat().st_mtime_ns, p.read_bytes() if p.is_file() else None)
        for p in sorted(root.rglob("*"))
    }


def _read(path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _no_work(*args, **kwargs):
    raise AssertionError("work started before the output path was checked")


@pytest.fixture
def serial(monkeypatch):
    """The CLI's sweep runs its points in this process (no pool start-up: faster, same rows)."""
    monkeypatch.setattr(sw, "default_executor", lambda workers=None: sw.SerialExecutor())


@pytest.fixture
def fake_simulate(monkeypatch):
    """simulate() answers from ``answers[frequency]`` (a summary dict) without running anything."""
    import bistable_robot.sim.rollout as rollout

    answers: dict[float, dict] = {}

    def simulate(scenario, *, frequency, cycles, **overrides):
        base = {"speed_mm_s": 1.0, "stride_mm": 1.0 / frequency, "shuttle_stroke_mm": 3.0, "cycles": cycles}
        base |= {"timestep": 0.00025, "integrator": "implicitfast"}
        return SimpleNamespace(summary=base | answers.get(frequency, {}))

    monkeypatch.setattr(rollout, "simulate", simulate)
    return answers


# --- 1. resume keyed by every input ---------------------------------------------------------


def test_run_key_changes_with_every_input_and_only_with_them(monkeypatch):
    key = store.run_key(HP, 1.0, {"bias_m": 0.004}, 2)
    # Same inputs, other spellings: one key.
    assert store.run_key(HP, "1", {"bias_m": "0.004"}, 2) == key
    assert store.run_key(HP, np.float64(1.0), {"bias_m": np.float64(0.004)}, 2) == key
    assert re.fullmatch(r"[0-9a-f]{16}", key)
    changed = [
        store.run_key("horizontal-acrylic", 1.0, {"bias_m": 0.004}, 2),
        store.run_key(HP, 1.5, {"bias_m": 0.004}, 2),
        store.run_key(HP, 1.0, {"bias_m": 0.0045}, 2),
        store.run_key(HP, 1.0, {"bias_m": 0.004, "reverse": True}, 2),
        store.run_key(HP, 1.0, {"bias_m": 0.004}, 3),
    ]
    monkeypatch.setattr("bistable_robot.util.provenance.package_version", lambda: "99.0")
    changed.append(store.run_key(HP, 1.0, {"bias_m": 0.004}, 2))
    monkeypatch.undo()
    # Other code of the same version (a row made before a fix is not reused).
    monkeypatch.setattr("bistable_robot.util.provenance.package_digest", lambda: "0" * 64)
    changed.append(store.run_key(HP, 1.0, {"bias_m": 0.004}, 2))
    monkeypatch.undo()
    other_design = calibrated_design().replace({"pads.release_time_s": 0.1})
    changed.append(store.run_key(HP, 1.0, {"bias_m": 0.004}, 2, other_design))
    assert store.run_key(HP, 1.0, {"bias_m": 0.004}, 2, calibrated_design()) == key
    assert len({key, *changed}) == 1 + len(changed)


def test_rerun_with_other_cycles_recomputes_and_drops_the_stale_row(tmp_path, capsys, serial):
    """The issue's example: a rerun with --cycles 2 reused the 4-cycle rows ("0 points run")."""
    path = tmp_path / "s.csv"
    argv = ["sweep", "--scenario", HP, "--frequencies", "2", "--no-progress", "-o", str(path)]
    assert _run([*argv, "--cycles", "3"], capsys)[0] == 0
    (first,) = _read(path)
    code, out, _ = _run([*argv, "--cycles", "2"], capsys)
    assert code == 0 and "1 points run, 0 skipped" in out
    (second,) = _read(path)  # the 3-cycle row is gone, replaced in one atomic rewrite
    assert (first["cycles"], second["cycles"]) == ("3", "2") and first["run_key"] != second["run_key"]
    assert second["run_key"] == store.run_key(HP, 2.0, {}, 2)
    code, out, _ = _run([*argv, "--cycles", "2"], capsys)
    assert code == 0 and "0 points run, 1 skipped" in out


def test_stale_rows_stay_until_their_replacement_is_written(tmp_path, fake_simulate):
    """An interrupted rerun loses nothing: the stale row of a point not yet rerun stays."""
    path = tmp_path / "s.csv"
    sw.sweep(HP, [1.0, 2.0], output=path, executor=sw.SerialExecutor(), cycles=3, progress=False, plot=False)

    class StopsAtSecondPoint(sw.SerialExecutor):
        calls = 0

        def submit(self, fn, /, *args, **kwargs):
            self.calls += 1
            if self.calls == 2:
                raise KeyboardInterrupt
            return super().submit(fn, *args, **kwargs)

    with pytest.raises(KeyboardInterrupt):
        sw.sweep(HP, [1.0, 2.0], output=path, executor=StopsAtSecondPoint(), cycles=2, progress=False)
    # Longest first: 1 Hz was rerun with 2 cycles; the 2 Hz row of 3 cycles is still there.
    assert sorted((r["frequency_hz"], r["cycles"]) for r in _read(path)) == [("1.0", "2"), ("2.0", "3")]


OLD_HEADER = (
    "scenario,frequency_hz,speed_mm_s,stride_mm,shuttle_stroke_mm,crossed,touched_ceiling,slid_back,"
    "max_slip_mm,cycles,timestep,integrator,error,version,wall_s"
)


def test_old_csv_without_run_key_is_recomputed_not_refused(tmp_path, fake_simulate):
    path = tmp_path / "old.csv"
    path.write_text(f"{OLD_HEADER}\n{HP},1.0,999.0,1.0,3.0,,,,,4,0.00025,implicitfast,,0.0.1,1.0\n")
    result = sw.sweep(
        HP, [1.0], output=path, executor=sw.SerialExecutor(), cycles=2, progress=False, plot=False
    )
    assert (result.ran, result.skipped) == (1, 0)
    assert path.read_text().splitlines()[0].split(",") == [*store.BASE_COLUMNS, *store.RESULT_COLUMNS]
    (row,) = _read(path)
    assert float(row["speed_mm_s"]) == 1.0 and row["cycles"] == "2" and row["run_key"]


# --- 2. failures exit 3 ---------------------------------------------------------------------


def test_sweep_with_a_diverging_point_writes_everything_then_exits_3(tmp_path, capsys, serial):
    path = tmp_path / "s.csv"
    argv = ["sweep", "--scenario", HP, "--frequencies", "1", "--param", "timestep=0.005,0.00025"]
    argv += ["--cycles", "2", "--no-progress", "-o", str(path)]
    code, out, err = _run(argv, capsys)
    assert code == EXIT_FAILED
    assert "2 points run, 0 skipped (already in the CSV), 1 failed" in out
    where = f"(see the error and fell columns of {path})"
    assert err == f"1 of 2 sweep points failed {where}: 1 Hz timestep=0.005 (error)\n"
    assert len(_read(path)) == 2 and path.with_suffix(".png").exists()
    code, out, err = _run([*argv, "--allow-failures"], capsys)
    assert code == 0 and "0 points run, 2 skipped" in out and err.startswith("1 of 2 sweep points failed")


def test_fallen_point_is_a_failure_with_empty_speed(tmp_path, capsys, serial, fake_simulate):
    """A summary with ``fell`` (the simulator's coming fall detection) fills the new columns."""
    fake_simulate[0.5] = {"fell": True, "fell_at_s": 1.5, "speed_mm_s": None, "stride_mm": None}
    fake_simulate[1.0] = {"fell": False, "fell_at_s": None}
    path = tmp_path / "s.csv"
    argv = ["sweep", "--scenario", HP, "--frequencies", "0.5,1", "--no-progress", "-o", str(path)]
    code, _, err = _run(argv, capsys)
    assert code == EXIT_FAILED
    assert (
        err
        == f"1 of 2 sweep points failed (see the error and fell columns of {path}): 0.5 Hz (fell at 1.5 s)\n"
    )
    rows = {r["frequency_hz"]: r for r in _read(path)}
    assert (rows["0.5"]["fell"], rows["0.5"]["fell_at_s"], rows["0.5"]["speed_mm_s"]) == ("true", "1.5", "")
    assert (rows["1.0"]["fell"], rows["1.0"]["fell_at_s"], rows["1.0"]["speed_mm_s"]) == ("false", "", "1.0")


def test_plot_data_breaks_lines_at_failed_points_and_lists_them():
    def row(f, bias, speed="", error="", fell=""):
        return {
            "scenario": HP,
            "frequency_hz": f,
            "bias_m": bias,
            "speed_mm_s": speed,
            "error": error,
            "fell": fell,
        }

    rows = [
        row("2.0", "0.004", "0.5"),
        row("0.5", "0.004", "1.25"),
        row("1.0", "0.004", error="diverged"),
        row("1.0", "0.0045", "2.0"),
        row("0.5", "0.0045", fell="true"),
    ]
    lines, failed_hz = plot_data(rows, ["bias_m"])
    assert failed_hz == [0.5, 1.0]
    x, y = lines[(("bias_m", "0.004"),)]
    assert x == [0.5, 1.0, 2.0] and y[0] == 1.25 and math.isnan(y[1]) and y[2] == 0.5
    x, y = lines[(("bias_m", "0.0045"),)]
    assert x == [0.5, 1.0] and math.isnan(y[0]) and y[1] == 2.0


def test_plot_of_a_sweep_whose_every_point_failed_is_still_written(tmp_path, fake_simulate):
    fake_simulate[1.0] = {"fell": True, "fell_at_s": 0.2, "speed_mm_s": None}
    path = tmp_path / "s.csv"
    result = sw.sweep(HP, [1.0], output=path, executor=sw.SerialExecutor(), cycles=2, progress=False)
    assert result.failed == 1 and result.png_path.read_bytes()[:4] == b"\x89PNG"


CANNED = [
    {"id": "a_ok", "quantity": "q", "unit": "mm", "paper": 1.0, "sim": 1.0, "kind": "prediction",
     "rel_error": 0.0, "passed": True, "tolerance": 0.25},
    {"id": "b_off", "quantity": "q", "unit": "mm", "paper": 1.0, "sim": 2.0, "kind": "prediction",
     "rel_error": 1.0, "passed": False, "tolerance": 0.25},
    {"id": "c_trend", "quantity": "q", "unit": "", "paper": None, "sim": False, "kind": "trend",
     "rel_error": None, "passed": False},
]  # fmt: skip


@pytest.fixture
def canned_validate(monkeypatch):
    """validate() returns :data:`CANNED` at once: these tests are of the CLI's plumbing, not physics."""
    monkeypatch.setattr(
        validation, "validate", lambda ids, executor=None, progress=None, design=None, settings=None: CANNED
    )


def test_validate_with_failing_rows_exits_3_after_writing_the_json(tmp_path, capsys, canned_validate):
    path = tmp_path / "v.json"
    code, out, err = _run(["validate", "--json", str(path)], capsys)
    assert code == EXIT_FAILED and "b_off" in out
    assert err.splitlines()[-1] == "2 of 3 validation rows failed: b_off, c_trend"
    assert json.loads(path.read_text()) == CANNED
    code, _, err = _run(["validate", "--allow-failures"], capsys)
    assert code == 0 and err.splitlines()[-1] == "2 of 3 validation rows failed: b_off, c_trend"


# --- 3. validate --json - -------------------------------------------------------------------


def test_validate_json_to_stdout_is_json_alone_and_the_table_goes_to_stderr(capsys, canned_validate):
    """The CLI's plumbing (validate() is canned): stdout parses with json.loads alone."""
    code, out, err = _run(["validate", "--json", "-", "--allow-failures"], capsys)
    assert code == 0
    assert json.loads(out) == CANNED
    assert validation.format_table(CANNED) in err


def test_validate_draws_no_progress_bar_off_a_terminal(capsys, canned_validate):
    # tqdm's disable=None: stderr here is no terminal, so it carries the failures' line alone.
    code, _, err = _run(["validate", "--allow-failures"], capsys)
    assert (code, err) == (0, "2 of 3 validation rows failed: b_off, c_trend\n")


@pytest.mark.parametrize(
    ("tty", "flags", "shown"), [(False, [], False), (True, [], True), (True, ["--no-progress"], False)]
)
def test_the_sweep_bar_is_shown_on_a_terminal_only(tty, flags, shown, tmp_path, capsys, monkeypatch):
    asked = []

    def sweep(*args, progress, **kwargs):
        asked.append(progress)
        return SimpleNamespace(
            ran=0, skipped=0, failed=0, wall_s=0.0, csv_path="s.csv", png_path="s.png", rows=[]
        )

    monkeypatch.setattr(sw, "sweep", sweep)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: tty)
    code, _, _ = _run(
        ["sweep", "--scenario", HP, "--frequencies", "1", *flags, "-o", str(tmp_path / "s.csv")], capsys
    )
    assert (code, asked) == (0, [shown])


# --- 4, 5. bad output paths and lists: one line, exit 2, nothing written --------------------

BAD_INPUT = [
    # (id, argv with {tmp} for the test's folder, the exact stderr line)
    ("validate --json into a missing folder", ["validate", "--json", "{tmp}/missing/x.json"],
     "error: --json '{tmp}/missing/x.json': the folder {tmp}/missing does not exist"),
    ("validate --json through a file", ["validate", "--json", "{tmp}/afile/x.json"],
     "error: --json '{tmp}/afile/x.json': {tmp}/afile is not a folder"),
    ("validate --json a folder", ["validate", "--json", "{tmp}"],
     "error: --json '{tmp}': is a folder; give a file name"),
    ("sweep -o into a missing folder", ["sweep", "--scenario", HP, "--frequencies", "1",
                                        "-o", "{tmp}/missing/s.csv"],
     "error: -o '{tmp}/missing/s.csv': the folder {tmp}/missing does not exist"),
    ("sweep -o through a file", ["sweep", "--scenario", HP, "--frequencies", "1", "-o", "{tmp}/afile/s.csv"],
     "error: -o '{tmp}/afile/s.csv': {tmp}/afile is not a folder"),
    ("render -o through a file", ["render", "--scenario", HP, "--frequency", "1", "--seconds", "1",
                                  "-o", "{tmp}/afile/sub/v.mp4"],
     "error: -o '{tmp}/afile/sub/v.mp4': {tmp}/afile is not a folder"),
    ("forces -o through a file", ["forces", "-o", "{tmp}/afile/out"],
     "bistable-robot forces: error: argument -o/--output: -o '{tmp}/afile/out': {tmp}/afile is not a folder"),
    ("sweep --frequencies 1,,2", ["sweep", "--scenario", HP, "--frequencies", "1,,2", "-o", "{tmp}/s.csv"],
     "bistable-robot sweep: error: argument --frequencies: '1,,2': element 2 of 3 is empty; "
     "separate the values by single commas"),
    ("sweep --frequencies 1,2,", ["sweep", "--scenario", HP, "--frequencies", "1,2,", "-o", "{tmp}/s.csv"],
     "bistable-robot sweep: error: argument --frequencies: '1,2,': element 3 of 3 is empty; "
     "separate the values by single commas"),
    ("sweep --param bias_m=0.004,,0.0045", ["sweep", "--scenario", HP, "--frequencies", "1",
                                            "--param", "bias_m=0.004,,0.0045", "-o", "{tmp}/s.csv"],
     "bistable-robot sweep: error: argument --param: 'bias_m=0.004,,0.0045': element 2 of 3 is empty; "
     "separate the values by single commas"),
    ("sweep --param bias_m=,0.004", ["sweep", "--scenario", HP, "--frequencies", "1",
                                     "--param", "bias_m=,0.004", "-o", "{tmp}/s.csv"],
     "bistable-robot sweep: error: argument --param: 'bias_m=,0.004': element 1 of 2 is empty; "
     "separate the values by single commas"),
]  # fmt: skip


@pytest.fixture
def no_work(monkeypatch):
    """Any simulation, validation run or render fails the test: refusals come before work."""
    import bistable_robot.sim.rollout as rollout

    monkeypatch.setattr(validation, "validate", _no_work)
    monkeypatch.setattr(rollout, "simulate", _no_work)
    monkeypatch.setattr(sw, "default_executor", _no_work)
    monkeypatch.setattr("bistable_robot.show.render.choose_gl_backend", _no_work)
    monkeypatch.setattr("bistable_robot.studies.force_laws.force_laws_report", _no_work)


@pytest.mark.parametrize(("argv", "line"), [c[1:] for c in BAD_INPUT], ids=[c[0] for c in BAD_INPUT])
def test_bad_output_path_or_list_is_one_line_exit_2_nothing_written(argv, line, tmp_path, capsys, no_work):
    (tmp_path / "afile").write_text("a file where a folder is needed")
    before = _snapshot(tmp_path)
    code, out, err = _run([a.format(tmp=tmp_path) for a in argv], capsys)
    assert (code, out, err) == (2, "", line.format(tmp=tmp_path) + "\n")
    assert _snapshot(tmp_path) == before


READ_ONLY = [
    ("validate --json", ["validate", "--json", "{ro}/x.json"], "error: --json '{ro}/x.json'"),
    ("sweep -o", ["sweep", "--scenario", HP, "--frequencies", "1", "-o", "{ro}/s.csv"],
     "error: -o '{ro}/s.csv'"),
    ("render -o", ["render", "--scenario", HP, "--frequency", "1", "--seconds", "1", "-o", "{ro}/sub/v.mp4"],
     "error: -o '{ro}/sub/v.mp4'"),
    ("forces -o", ["forces", "-o", "{ro}/out"],
     "bistable-robot forces: error: argument -o/--output: -o '{ro}/out'"),
]  # fmt: skip


@pytest.mark.parametrize(("argv", "start"), [c[1:] for c in READ_ONLY], ids=[c[0] for c in READ_ONLY])
def test_read_only_output_folder_is_one_line_exit_2_nothing_written(
    argv, start, tmp_path, capsys, monkeypatch, no_work
):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        if os.access(ro, os.W_OK):
            # Root writes whatever the mode bits say (so would the command): there, the check's
            # answer is simulated, to test the refusal's plumbing; as any other user it is real.
            real = os.access
            monkeypatch.setattr(atomic.os, "access", lambda p, mode: Path(p) != ro and real(p, mode))
        before = _snapshot(tmp_path)
        code, out, err = _run([a.format(ro=ro) for a in argv], capsys)
        assert (code, out) == (2, "")
        assert err == f"{start.format(ro=ro)}: the folder {ro} is not writable\n"
        assert _snapshot(tmp_path) == before
    finally:
        ro.chmod(0o700)


def test_atomic_write_errors_name_the_destination_not_the_temporary(tmp_path):
    missing = tmp_path / "missing" / "x.json"
    with pytest.raises(FileNotFoundError) as error:
        atomic_write(missing, "{}")
    assert str(error.value) == f"[Errno 2] No such file or directory: '{missing}'"
    folder = tmp_path / "afolder"
    (folder / "inside").mkdir(parents=True)  # os.replace cannot put a file over a folder
    with pytest.raises(IsADirectoryError) as error:
        atomic_write(folder, "{}")
    assert str(error.value) == f"[Errno 21] Is a directory: '{folder}'"
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["afolder", "inside"]  # no temporary left


# --- 6. Ctrl-C ------------------------------------------------------------------------------


def _parents() -> dict[int, int]:
    """pid -> parent pid of every process that has not exited (zombies left out), from /proc."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":
                parents[int(entry.name)] = int(fields[1])
    return parents


def _children(pid: int) -> list[int]:
    """Pids of the live descendants of ``pid`` (psutil is not a dependency)."""
    parents = _parents()
    found, frontier = [], {pid}
    while frontier:
        frontier = {p for p, parent in parents.items() if parent in frontier}
        found += frontier
    return sorted(found)


def _alive(pids: list[int]) -> list[int]:
    return sorted(set(pids) & set(_parents()))


def _ctrl_c(process: subprocess.Popen, ready, timeout_s: float = 60) -> tuple[list[int], str]:
    """Wait until ``ready()``, then Ctrl-C: SIGINT to the process group, as a terminal sends it.
    Returns the descendants alive just before and the process's stderr."""
    try:
        deadline = time.monotonic() + timeout_s
        while not ready():
            assert process.poll() is None, process.communicate()[1]
            assert time.monotonic() < deadline, f"not ready within {timeout_s} s"
            time.sleep(0.02)
        assert process.poll() is None  # still working: a real interruption
        children = _children(process.pid)
        os.killpg(process.pid, signal.SIGINT)
        _, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    return children, err


def test_ctrl_c_during_a_sweep_keeps_its_rows_and_leaves_no_worker(tmp_path):
    path = tmp_path / "s.csv"
    argv = ["sweep", "--scenario", HP, "--frequencies", "0.5,0.51,0.52,0.53,0.54,0.55", "--cycles", "2"]
    argv += ["--workers", "1", "--no-progress", "-o", str(path)]
    process = subprocess.Popen([*CLI, *argv], stderr=subprocess.PIPE, text=True, start_new_session=True)
    children, err = _ctrl_c(process, lambda: path.exists() and len(_read(path)) >= 1)
    assert process.returncode == 130
    assert err == "interrupted; rerun the same command to resume\n"
    assert children  # the pool's worker (and resource tracker) were running...
    time.sleep(0.2)
    assert _alive(children) == []  # ...and are gone
    rows = _read(path)
    assert 1 <= len(rows) < 6 and all(r["speed_mm_s"] and r["run_key"] for r in rows)


def test_ctrl_c_during_a_render_leaves_no_video_and_no_ffmpeg(tmp_path):
    path = tmp_path / "v.mp4"
    argv = ["render", "--scenario", HP, "--frequency", "1", "--seconds", "60", "--width", "64"]
    argv += ["--height", "48", "--fps", "10", "--plain", "--no-progress", "-o", str(path)]
    process = subprocess.Popen([*CLI, *argv], stderr=subprocess.PIPE, text=True, start_new_session=True)
    # The temporary video exists once frames are being encoded.
    children, err = _ctrl_c(process, lambda: any(tmp_path.glob(".v.mp4.*")))
    assert process.returncode == 130
    assert err == "interrupted; no video written\n"
    time.sleep(0.2)
    assert _alive(children) == []  # ffmpeg too
    assert list(tmp_path.iterdir()) == []  # neither v.mp4 nor its temporary


def test_render_takes_the_same_run_options_as_crawl():
    # One set of options, one meaning: --fast is the reduced model in both (render's shading
    # switch is --plain), and --bias, --reverse, --timestep, --integrator, --set reach the run.
    from bistable_robot.cli import build_parser
    from bistable_robot.cli._options import _run_overrides

    run = ["--scenario", HP, "--frequency", "1", "--bias", "4.5", "--reverse", "--fast", "--timestep", "2e-4",
           "--integrator", "rk4", "--set", "release_time_s=0.1"]  # fmt: skip
    crawl = build_parser().parse_args(["crawl", *run])
    render = build_parser().parse_args(["render", *run, "--seconds", "1", "-o", "x.mp4", "--plain"])
    expected = {
        "release_time_s": 0.1,
        "timestep": 2e-4,
        "integrator": "rk4",
        "reverse": True,
        "fidelity": "axis",
    }
    got = _run_overrides(crawl)
    assert got == _run_overrides(render)
    assert got.pop("bias_m") == pytest.approx(4.5e-3, rel=1e-12) and got == expected
    assert (
        render.plain
        and not build_parser().parse_args(["render", *run, "--seconds", "1", "-o", "x.mp4"]).plain
    )
