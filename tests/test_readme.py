"""The README's python snippets run as written, headless, in a fresh interpreter.

Each ```` ```python ```` block of README.md is run verbatim by a new Python process in an empty
folder, with ``MUJOCO_GL``, ``DISPLAY`` and ``WAYLAND_DISPLAY`` unset: what a user on a server
who pastes it gets. ``import bistable_robot`` must pick the GL backend itself (gl_backend.py);
a test that called ``choose_gl_backend()`` first would hide its absence.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"

SLOW = {
    "run_sweep(": "16 crawl runs (4 link widths x 2 release times x 2 frequencies) on every core: about "
    "15 s on 2 idle cores, minutes on a shared machine",
}
"""Snippets marked slow, by a piece of their text, and why."""


def _snippets() -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", README.read_text(), flags=re.MULTILINE | re.DOTALL)


def _params():
    params = []
    for k, code in enumerate(_snippets()):
        reasons = [why for text, why in SLOW.items() if text in code]
        marks = [pytest.mark.slow] if reasons else []
        params.append(pytest.param(code, id=f"snippet{k}", marks=marks))
    return params


def test_the_readme_has_python_snippets():
    assert len(_snippets()) >= 2


@pytest.mark.parametrize("code", _params())
def test_snippet_runs_headless_as_written(code, tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert "Traceback" not in result.stderr, result.stderr[-3000:]
