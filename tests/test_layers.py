"""The import rule of the sub-packages (bistable_robot/__init__.py): import-linter's contracts
hold, and the gymnasium envs, which import-linter cannot see (they live in envs/, installed as
bistable_robot.envs), are imported by no layer."""

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import bistable_robot

PACKAGE = Path(bistable_robot.__file__).parent
LAYERS = ("util", "physics", "model", "sim", "studies", "show")


def test_the_import_contracts_hold():
    lint = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    if lint is None:
        pytest.skip("import-linter is not installed (the dev extra); CI runs it")
    done = subprocess.run([lint], cwd=PACKAGE.parent, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-3000:]
    assert "3 kept, 0 broken" in done.stdout


def _imported(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
    return names


@pytest.mark.parametrize("layer", LAYERS)
def test_no_layer_imports_the_envs(layer):
    for path in sorted((PACKAGE / layer).rglob("*.py")):
        assert not any(n.startswith("bistable_robot.envs") for n in _imported(path)), path


def test_every_module_sits_in_a_layer():
    # The package's top holds only its front (the public names), the forwarder of old paths and
    # the CLI; everything else lives in a layer, so that the rule covers it.
    top = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert top == ["__init__.py", "_moved.py"] and (PACKAGE / "cli" / "__init__.py").is_file()
