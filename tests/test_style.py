"""The repository stays linted and formatted (ruff, configuration in pyproject.toml) and keeps
its architecture rules: no import cycles, no private cross-module imports, no module over 400
lines in the package."""

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("args", [["check", "."], ["format", "--check", "."]])
def test_ruff(args):
    ruff = shutil.which("ruff")
    if ruff is None:
        pytest.skip("ruff is not installed (pip install -e '.[dev]')")
    run = subprocess.run([ruff, *args], cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def test_package_modules_are_small_and_import_no_private_names():
    long, private = [], []
    for path in (ROOT / "pkm_pin").rglob("*.py"):
        text = path.read_text()
        if len(text.splitlines()) > 400:
            long.append(path.name)
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.ImportFrom) and node.module and "pkm_pin" in node.module:
                private += [
                    f"{path.name}: {a.name}"
                    for a in node.names
                    if a.name.startswith("_") and not a.name.startswith("__")
                ]
    assert not long and not private, (long, private)


def test_no_import_cycles():
    tool = ROOT.parent / "shared" / "tools" / "import_graph.py"
    if not tool.is_file():
        pytest.skip("the import-graph tool is not beside the checkout")
    run = subprocess.run(
        [sys.executable, str(tool), "pkm_pin"], cwd=ROOT, capture_output=True, text=True
    )
    assert "cycles 0, private imports 0" in run.stdout, run.stdout
