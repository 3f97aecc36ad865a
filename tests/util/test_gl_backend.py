"""The GL backend chosen at ``import bistable_robot``, and the viewer's refusal where no window opens.

Each case runs a fresh interpreter (MuJoCo reads ``MUJOCO_GL`` once, at its import, so one
process can test one choice). This machine has no display; the viewer's own window is not
tested here, only every path that must refuse it in one line.
"""

import os
import subprocess
import sys

import pytest

from bistable_robot import cli
from bistable_robot.util import gl_backend

HEADLESS = ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")


def _run(code: str, **env_vars) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in HEADLESS}
    env.update(env_vars)
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)


PROBE = (
    "import os, sys\n"
    "import bistable_robot\n"
    "print(os.environ.get('MUJOCO_GL'), 'mujoco' in sys.modules, 'matplotlib' in sys.modules)\n"
)


def test_import_picks_osmesa_or_egl_headless_without_importing_mujoco():
    backend, mujoco_imported, matplotlib_imported = _run(PROBE).stdout.split()
    assert backend == ("osmesa" if gl_backend._osmesa_present() else "egl")
    assert mujoco_imported == matplotlib_imported == "False"


@pytest.mark.parametrize(
    ("env_vars", "expected"),
    [({"MUJOCO_GL": "egl"}, "egl"), ({"DISPLAY": ":0"}, "None"), ({"WAYLAND_DISPLAY": "wayland-0"}, "None")],
)
def test_import_respects_a_users_choice_and_a_display(env_vars, expected):
    assert _run(PROBE, **env_vars).stdout.split()[0] == expected


def test_import_then_render_headless_needs_no_call():
    # What the README's gym snippet needs: a frame with no choose_gl_backend() anywhere.
    code = (
        "import gymnasium as gym\n"
        "import bistable_robot\n"
        "env = gym.make('BistableRobot/HorizontalPaper-v0', render_mode='rgb_array', width=64, height=48)\n"
        "env.reset()\n"
        "print(env.render().shape)\n"
        "env.close()\n"
    )
    result = _run(code)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "(48, 64, 3)"


def test_the_selection_is_cheap():
    # No library loaded, no subprocess: the known file names, looked up on disk.
    code = (
        "import time\n"
        "from bistable_robot import gl_backend\n"
        "start = time.perf_counter()\n"
        "for _ in range(100):\n"
        "    gl_backend._osmesa_present()\n"
        "print((time.perf_counter() - start) / 100)\n"
    )
    assert float(_run(code).stdout) < 5e-3


@pytest.mark.parametrize(
    ("env_vars", "needle"),
    [
        ({}, "no display: DISPLAY and WAYLAND_DISPLAY are unset"),
        ({"DISPLAY": ":0", "MUJOCO_GL": "osmesa"}, "MUJOCO_GL=osmesa, an offscreen backend"),
        ({"DISPLAY": ":0", "MUJOCO_GL": "egl"}, "MUJOCO_GL=egl, an offscreen backend"),
    ],
)
def test_human_render_mode_refuses_in_one_line_where_no_window_opens(env_vars, needle):
    code = (
        "import gymnasium as gym\n"
        "import bistable_robot\n"
        "from bistable_robot.util.errors import NoDisplayError\n"
        "try:\n"
        "    gym.make('BistableRobot/HorizontalPaper-v0', render_mode='human')\n"
        "except NoDisplayError as error:\n"
        "    print(error)\n"
    )
    result = _run(code, **env_vars)
    assert result.returncode == 0, result.stderr
    message = result.stdout.strip()
    assert message.count("\n") == 0 and message.startswith("render_mode='human': ") and needle in message


@pytest.mark.parametrize(
    ("env_vars", "needle"),
    [({}, "no display"), ({"DISPLAY": ":0", "MUJOCO_GL": "egl"}, "MUJOCO_GL=egl")],
)
def test_view_command_prints_one_line_and_exits_2_without_a_window(env_vars, needle):
    code = (
        "import sys\n"
        "from bistable_robot import cli\n"
        "sys.exit(cli.main(['view', '--scenario', 'horizontal-paper', '--frequency', '1', '--bias', '4']))\n"
    )
    result = _run(code, **env_vars)
    assert result.returncode == cli.EXIT_BAD_INPUT
    err = result.stderr.strip()
    assert err.count("\n") == 0 and err.startswith("error: the viewer: ") and needle in err
    assert result.stdout == ""


def test_view_command_names_bad_input_first(capsys):
    # The run options are checked as crawl's are, before the display.
    assert cli.main(["view", "--scenario", "horizontal-paper", "--frequency", "-1"]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "frequency_hz=-1.0" in err


def test_view_has_crawls_run_options(capsys):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["view", "--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    for option in ("--frequency", "--reverse", "--bias", "--timestep", "--integrator", "--fast", "--set"):
        assert option in out


class _FakeViewer:
    """Stands in for ``mujoco.viewer.launch_passive``'s handle: open for ``frames`` updates."""

    def __init__(self, frames: int):
        self.frames, self.syncs, self.closed = frames, 0, False

    def __call__(self, model, data):
        self.data = data
        return self

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def is_running(self) -> bool:
        return self.syncs < self.frames

    def lock(self):
        import contextlib

        return contextlib.nullcontext()

    def sync(self) -> None:
        self.syncs += 1

    def close(self) -> None:
        self.closed = True


def _pretend_a_window_opens(monkeypatch, frames: int) -> _FakeViewer:
    import mujoco.viewer

    from bistable_robot.show import viewer

    fake = _FakeViewer(frames)
    monkeypatch.setattr(mujoco.viewer, "launch_passive", fake)
    monkeypatch.setattr(viewer, "viewer_unavailable_reason", lambda: None)
    return fake


def test_view_runs_the_gait_in_real_time_until_the_window_closes(monkeypatch):
    import time

    from bistable_robot.show.viewer import view_gait

    fake = _pretend_a_window_opens(monkeypatch, frames=20)
    start = time.perf_counter()
    result = view_gait("horizontal-paper", frequency=2.0, seconds=0.1)
    wall = time.perf_counter() - start
    assert result == {"time_s": pytest.approx(0.1, abs=1e-4), "fell": False, "fell_reason": None}
    assert fake.syncs == 20 and fake.closed
    assert wall > 0.1  # real time: never faster than the simulated 0.1 s (20 frames take 1/3 s)


def test_human_mode_syncs_the_viewer_every_step(monkeypatch):
    import gymnasium as gym
    from bistable_robot.envs import crawler_env

    fake = _pretend_a_window_opens(monkeypatch, frames=10**6)
    monkeypatch.setattr(crawler_env, "require_viewer", lambda what: None)
    monkeypatch.setattr(crawler_env, "viewer_unavailable_reason", lambda: None)
    env = gym.make("BistableRobot/HorizontalPaper-v0", render_mode="human")
    try:
        env.reset()
        for _ in range(3):
            env.step(env.action_space.sample())
        assert fake.syncs == 4 and fake.data is env.unwrapped.data  # reset and 3 steps
    finally:
        env.close()
    assert fake.closed
