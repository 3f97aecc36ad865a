"""The built wheel carries what the package needs at run time, under collision-free names."""

import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_wheel_carries_models_envs_and_calibration(tmp_path):
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(tmp_path),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("bistable_robot-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "bistable_robot/envs/__init__.py" in names
    assert "bistable_robot/models/__init__.py" in names
    assert "bistable_robot/models/README.md" in names
    assert "bistable_robot/data/calibration.json" in names
    assert "bistable_robot/sim/law.c" in names  # the compiled law's source, built on first use
    # Every MJCF file of models/ is in the wheel.
    for xml in (ROOT / "models").rglob("*.xml"):
        assert f"bistable_robot/models/{xml.relative_to(ROOT / 'models').as_posix()}" in names
    # Nothing installs as a bare top-level "envs" or "models" package.
    assert not any(n.startswith(("envs/", "models/")) for n in names)
